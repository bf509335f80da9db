"""Scripted door expert: press the lever down, hook it, pull the door and let it swing.

Stages (each ends on a state condition, not a clock, so door randomisation is absorbed):
  reach   -> palm above the lever, hand on its side (palm facing -x, thumb up)
  descend -> onto the lever
  push    -> follow the lever's arc downwards until the latch is free (latch >= 1.35;
             the door stays locked below ~1.1)
  grasp   -> close the fingers round the now hanging lever
  pull    -> drag the handle along the door's opening arc
  release -> open the hand and pull the arm back out of the door's sweep

Why the release: holding the handle to the goal angle (hinge >= 1.35) needs the palm
at x ~ 0.45 m, beyond what the arm can reach (its yaw saturates near x = 0.3 m at the
handle height), so the expert pulls fast and lets the door coast the rest of the way.
Targets on the lever are written in the latch body's frame and mapped to the world by
kinematics at the wanted (latch, hinge) angles, so they follow the handle exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.demos.experts.adroit_control import ArmTracker, JointServo


@dataclass(frozen=True)
class DoorConfig:
    hand_roll: float = 1.57  # ARRz: palm faces -x, so the hand's edge presses the lever
    lever_radius: float = 0.14  # contact point along the lever from its hub (m)
    offset: tuple[float, float, float] = (0.0, -0.05, 0.02)  # palm vs contact, world, door shut
    lift: float = 0.05  # approach height above the lever (m)
    push_lead: float = 1.2  # latch angle the target runs ahead of the latch (rad)
    push_goal: float = 1.8
    unlatched: float = 1.35
    grasp_shift: tuple[float, float] = (-0.01, 0.02)  # palm moves into the lever to grasp
    grasp_steps: int = 10
    finger_close: float = 1.3
    thumb_close: tuple[float, ...] = (0.6, 1.0, 0.0, 0.0, -0.5)  # THJ4..THJ0
    pull_lead: float = 0.12  # hinge angle the target runs ahead (faster loses the grip)
    release_hinge: float = 0.9
    retreat: tuple[float, float, float] = (0.0, -0.25, 0.0)
    reach_tol: float = 0.02
    reach_max_steps: int = 60
    descend_steps: int = 8


class DoorExpert:
    def __init__(self, seed: int, config: DoorConfig = DoorConfig()):
        self.seed, self.cfg = int(seed), config  # deterministic: the seed is not needed

    def reset(self, env) -> None:
        m, d, cfg = env.sim.model, env.sim.data, self.cfg
        self.model = m
        self.servo = JointServo(env)
        self.arm = ArmTracker(m, self.servo, ["ARTz", "ARRx", "ARRy"])
        self.q = self.servo.current(d)
        self.q[self.servo.idx(["ARRz"])] = cfg.hand_roll
        names = self.servo.names
        self.fingers = self.servo.idx([n for n in names if n[:2] in ("FF", "MF", "RF", "LF") and n[-1] in "012"])
        self.thumb = self.servo.idx(["THJ4", "THJ3", "THJ2", "THJ1", "THJ0"])
        self.latch_body = m.body("latch").id
        self.latch_q = m.joint("latch").qposadr[0]
        self.hinge_q = m.joint("door_hinge").qposadr[0]
        self.scratch = mujoco.MjData(m)
        rot0 = d.xmat[self.latch_body].reshape(3, 3).copy()
        contact = m.site_pos[m.site("S_handle").id].copy()
        contact[0] = cfg.lever_radius
        self.on_lever = contact + rot0.T @ np.asarray(cfg.offset)
        self.above_lever = self.on_lever + rot0.T @ np.array([0.0, 0.0, cfg.lift])
        self.stage, self.t, self.t0 = "reach", 0, 0
        self.held = None
        self.release_palm = None

    def _point(self, data, local: np.ndarray, latch: float, hinge: float) -> np.ndarray:
        """World position of a latch-frame point with the door at (latch, hinge)."""
        s = self.scratch
        s.qpos[:] = data.qpos
        s.qpos[self.latch_q], s.qpos[self.hinge_q] = latch, hinge
        mujoco.mj_kinematics(self.model, s)
        return s.xpos[self.latch_body] + s.xmat[self.latch_body].reshape(3, 3) @ local

    def _go(self, stage: str) -> None:
        self.stage, self.t0 = stage, self.t

    def act(self, env) -> np.ndarray:
        d, cfg = env.sim.data, self.cfg
        palm = self.arm.pos(d)
        latch, hinge = float(d.qpos[self.latch_q]), float(d.qpos[self.hinge_q])
        grip = 0.0
        if self.stage == "reach":
            target = self._point(d, self.above_lever, 0.0, 0.0)
            if np.linalg.norm(target - palm) < cfg.reach_tol or self.t >= cfg.reach_max_steps:
                self._go("descend")
        if self.stage == "descend":
            target = self._point(d, self.on_lever, 0.0, 0.0)
            if self.t - self.t0 >= cfg.descend_steps:
                self._go("push")
        if self.stage == "push":
            target = self._point(d, self.on_lever, min(latch + cfg.push_lead, cfg.push_goal), 0.0)
            if latch >= cfg.unlatched:
                self._go("grasp")
        if self.stage == "grasp":
            dt = self.t - self.t0
            target = self._point(d, self.on_lever, latch, 0.0) + np.array([*cfg.grasp_shift, 0.0])
            grip = min(1.0, dt / max(cfg.grasp_steps - 2, 1))
            if dt >= cfg.grasp_steps:
                rot = d.xmat[self.latch_body].reshape(3, 3)
                self.held = rot.T @ (palm - d.xpos[self.latch_body])  # keep this grip while pulling
                self._go("pull")
        if self.stage == "pull":
            target = self._point(d, self.held, latch, min(hinge + cfg.pull_lead, 1.57))
            grip = 1.0
            if hinge >= cfg.release_hinge:
                self.release_palm = palm.copy()
                self._go("release")
        if self.stage == "release":
            target, grip = self.release_palm + np.asarray(cfg.retreat), 0.0
        self.arm.command(d, self.q, target)
        self.q[self.fingers] = cfg.finger_close * grip
        self.q[self.thumb] = np.asarray(cfg.thumb_close) * grip
        self.t += 1
        return self.servo.action(self.q)
