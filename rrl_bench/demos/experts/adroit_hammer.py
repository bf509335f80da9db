"""Scripted hammer expert: pick the hammer up by its handle, then drive the nail with its face.

Stages (each ends on a state condition or a short count):
  reach   -> grasp point above the handle, hand open
  descend -> onto the handle, with the hand pitched down at the wrist: the arm has only
             a pitch and a yaw (no slides), so the wrist flexion is what lets the grasp
             point move back over the handle's far side and the fingers wrap it
  grasp   -> close the fingers and thumb round the handle
  lift    -> raise it on the arm pitch, wrist held
  aim     -> hammer face (site "tool", taken as rigidly held from here on) behind the nail
             head on the nail's axis
  strike  -> drive the face along the axis past the nail head; back to aim and repeat
             until the nail is home, then keep pressing

The nail board's height is randomised and the nail's axis points roughly along +x, so the
strike is a sideways swing of the arm yaw and the wrist's radial deviation (WRJ1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.demos.experts.adroit_control import JointServo, SiteIK, servo_target


@dataclass(frozen=True)
class HammerConfig:
    grasp_offset: tuple[float, float, float] = (0.0, -0.06, 0.0)  # S_grasp minus handle centre
    hover: float = 0.04
    speed: float = 0.01  # set-point speed while handling the hammer (m per env step)
    strike_speed: float = 0.04  # a blow, not a push: pushing slowly only twists the hammer in the grip
    reach_tol: float = 0.02
    reach_max_steps: int = 40
    descend_steps: int = 20
    grasp_steps: int = 15
    finger_close: float = 1.6
    thumb_close: tuple[float, ...] = (1.0, 1.2, 0.2, 0.3, -0.3)  # THJ4..THJ0
    lift: float = 0.12  # handle rise before aiming (m)
    lift_max_steps: int = 30
    back_off: float = 0.06  # aim point behind the nail head, along the nail's axis (m)
    push: float = 0.1  # strike target past the nail head (m)
    aim_tol: float = 0.02
    aim_max_steps: int = 30
    strike_steps: int = 10
    home: float = 0.008  # nail-to-goal distance at which the nail counts as driven
    track_droop: bool = True
    servo_gain: float = 2.0
    servo_damping: float = 0.05


class HammerExpert:
    def __init__(self, seed: int, config: HammerConfig = HammerConfig()):
        self.seed, self.cfg = int(seed), config  # deterministic: the seed is not needed

    def reset(self, env) -> None:
        m, d, cfg = env.sim.model, env.sim.data, self.cfg
        self.model, self.dt = m, env.sim.env.dt
        self.servo = servo = JointServo(env)
        self.grasp_ik = SiteIK(m, "S_grasp", servo, ["ARRx", "ARRy", "WRJ0"])
        self.lift_ik = SiteIK(m, "S_grasp", servo, ["ARRx", "ARRy"])
        self.tool_ik = SiteIK(m, "S_grasp", servo, ["ARRx", "ARRy", "WRJ1", "WRJ0"])
        self.joints = self.tool_ik.act  # every joint the expert moves besides the fingers
        self.q = servo.current(d)
        names = servo.names
        self.fingers = servo.idx([n for n in names if n[:2] in ("FF", "MF", "RF", "LF") and n[-1] in "012"])
        self.thumb = servo.idx(["THJ4", "THJ3", "THJ2", "THJ1", "THJ0"])
        self.obj = m.body("Object").id
        self.palm = m.body("palm").id
        self.tool = m.site("tool").id
        self.nail = m.site("S_target").id
        self.goal = m.site("nail_goal").id
        self.axis = d.xaxis[m.joint("nail_dir").id].copy()  # the board does not move
        self.handle = d.xpos[self.obj].copy()
        self.grasp_point = self.handle + np.asarray(cfg.grasp_offset)
        self.site = self.grasp_ik.site
        self.setpoint = d.site_xpos[self.site].copy()
        self.q_prev = None
        self.wrist = None
        self.stage, self.t, self.t0 = "reach", 0, 0

    def _go(self, stage: str) -> None:
        self.stage, self.t0 = stage, self.t

    def _plan(self, d) -> tuple[str, np.ndarray, float, float]:
        """(which IK, its target, grip in [0, 1], set-point speed) for this step."""
        cfg, dt = self.cfg, self.t - self.t0
        palm = d.site_xpos[self.site]
        if self.stage == "reach":
            target = self.grasp_point + [0.0, 0.0, cfg.hover]
            if np.linalg.norm(target - palm) < cfg.reach_tol or dt >= cfg.reach_max_steps:
                self._go("descend")
            return "grasp", target, 0.0, cfg.speed
        if self.stage == "descend":
            if dt >= cfg.descend_steps:
                self._go("grasp")
            return "grasp", self.grasp_point, 0.0, cfg.speed
        if self.stage == "grasp":
            if dt >= cfg.grasp_steps:
                self.wrist = d.qpos[self.servo.qpos_adr[self.joints[3]]]
                self._go("lift")
            return "grasp", self.grasp_point, min(1.0, dt / max(cfg.grasp_steps - 5, 1)), cfg.speed
        if self.stage == "lift":
            target = self.grasp_point + [0.0, 0.0, cfg.lift]
            if np.linalg.norm(target - palm) < cfg.reach_tol or dt >= cfg.lift_max_steps:
                # From here on the face is steered as a point fixed in the palm.
                rot = d.xmat[self.palm].reshape(3, 3)
                self.tool_ik.attach("palm", rot.T @ (d.site_xpos[self.tool] - d.xpos[self.palm]))
                self.setpoint = self.tool_ik.point(d)
                self._go("aim")
            return "lift", target, 1.0, cfg.speed
        nail = d.site_xpos[self.nail]
        driven = np.linalg.norm(nail - d.site_xpos[self.goal]) < cfg.home
        if self.stage == "aim":
            target = nail - cfg.back_off * self.axis
            if np.linalg.norm(target - self.tool_ik.point(d)) < cfg.aim_tol or dt >= cfg.aim_max_steps:
                self._go("strike")
            return "tool", target, 1.0, cfg.speed
        if dt >= cfg.strike_steps and not driven:
            self._go("aim")
        return "tool", nail + cfg.push * self.axis, 1.0, cfg.strike_speed

    def act(self, env) -> np.ndarray:
        d, cfg = env.sim.data, self.cfg
        which, target, grip, speed = self._plan(d)
        step = target - self.setpoint
        norm = np.linalg.norm(step)
        self.setpoint = self.setpoint + (step if norm <= speed else step * speed / norm)
        q_des = np.zeros(len(self.joints))  # WRJ1 (radial deviation) stays at 0 until aiming
        if which == "grasp":
            q_des[[0, 1, 3]] = self.grasp_ik.solve(d, self.setpoint)
        elif which == "lift":
            q_des[[0, 1]] = self.lift_ik.solve(d, self.setpoint)
            q_des[3] = self.wrist
        else:
            if cfg.track_droop:  # the hammer sags in the grip: re-measure where the face is
                rot = d.xmat[self.palm].reshape(3, 3)
                self.tool_ik.attach("palm", rot.T @ (d.site_xpos[self.tool] - d.xpos[self.palm]))
            q_des[:] = self.tool_ik.solve(d, self.setpoint)
        qdot_des = None if self.q_prev is None else (q_des - self.q_prev) / self.dt
        self.q_prev = q_des
        self.q[self.joints] = servo_target(self.model, d, self.servo, self.joints, q_des,
                                           cfg.servo_gain, cfg.servo_damping, qdot_des)
        self.q[self.fingers] = cfg.finger_close * grip
        self.q[self.thumb] = np.asarray(cfg.thumb_close) * grip
        self.t += 1
        return self.servo.action(self.q)
