"""Scripted relocate expert: grasp the ball from above, lift it and carry it to the target.

Stages (each ends on a state condition or a short count):
  reach   -> grasp point hovering above the ball, hand open
  descend -> grasp point down to the ball
  grasp   -> close fingers and thumb round it
  lift    -> straight up, so the ball clears the table before moving sideways
  carry   -> ball (not palm) onto the target; the palm keeps the ball offset seen at lift

The palm faces down throughout; x, y and z come from the arm's three slides, and the arm
pitch (ARRx) only lowers the hand below the vertical slide's bottom stop (z ~ 0.15 m), so
the IK makes the pitch expensive. The Cartesian set-point moves at a bounded speed: the
soft arm servos overshoot a jump and fling the ball.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.demos.experts.adroit_control import JointServo, SiteIK, servo_target


@dataclass(frozen=True)
class RelocateConfig:
    grasp_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # S_grasp minus ball centre
    hover: float = 0.08  # approach height above the grasp point (m)
    speed: float = 0.01  # set-point speed (m per env step)
    reach_tol: float = 0.02
    reach_max_steps: int = 60
    descend_tol: float = 0.015
    descend_max_steps: int = 40
    grasp_steps: int = 14
    finger_close: float = 1.2
    thumb_close: tuple[float, ...] = (0.6, 1.0, 0.0, 0.0, -0.5)  # THJ4..THJ0
    lift_height: float = 0.15  # ball height before the sideways move (m)
    lift_max_steps: int = 40
    pitch_cost: float = 3.0
    wrist_level: float = 1.0  # wrist flexion cancels this fraction of the arm pitch
    servo_gain: float = 2.0
    servo_damping: float = 0.05


class RelocateExpert:
    def __init__(self, seed: int, config: RelocateConfig = RelocateConfig()):
        self.seed, self.cfg = int(seed), config  # deterministic: the seed is not needed

    def reset(self, env) -> None:
        m, d, cfg = env.sim.model, env.sim.data, self.cfg
        self.model = m
        self.servo = JointServo(env)
        self.ik = SiteIK(m, "S_grasp", self.servo, ["ARTx", "ARTy", "ARTz", "ARRx"],
                         cost=[1.0, 1.0, 1.0, cfg.pitch_cost],
                         follow=[("WRJ0", "ARRx", -cfg.wrist_level)])
        self.wrist = self.servo.idx(["WRJ0"])
        self.joints = np.concatenate([self.ik.act, self.wrist])
        self.q = self.servo.current(d)
        names = self.servo.names
        self.fingers = self.servo.idx([n for n in names if n[:2] in ("FF", "MF", "RF", "LF") and n[-1] in "012"])
        self.thumb = self.servo.idx(["THJ4", "THJ3", "THJ2", "THJ1", "THJ0"])
        self.obj = m.body("Object").id
        self.goal = m.site("target").id
        self.palm_site = self.ik.site
        self.setpoint = d.site_xpos[self.palm_site].copy()
        self.offset = np.asarray(cfg.grasp_offset)
        self.held = None
        self.q_prev = None
        self.stage, self.t, self.t0 = "reach", 0, 0

    def _go(self, stage: str) -> None:
        self.stage, self.t0 = stage, self.t

    def _target(self, d, palm, ball, goal) -> tuple[np.ndarray, float]:
        cfg, dt = self.cfg, self.t - self.t0
        if self.stage == "reach":
            target = ball + self.offset + [0.0, 0.0, cfg.hover]
            if np.linalg.norm(target - palm) < cfg.reach_tol or dt >= cfg.reach_max_steps:
                self._go("descend")
            return target, 0.0
        if self.stage == "descend":
            target = ball + self.offset
            if np.linalg.norm(target - palm) < cfg.descend_tol or dt >= cfg.descend_max_steps:
                self._go("grasp")
            return target, 0.0
        if self.stage == "grasp":
            if dt >= cfg.grasp_steps:
                self.held = palm - ball
                self._go("lift")
            return ball + self.offset, min(1.0, dt / max(cfg.grasp_steps - 4, 1))
        if self.stage == "lift":
            target = np.array([palm[0], palm[1], cfg.lift_height + self.held[2]])
            if ball[2] >= cfg.lift_height - 0.01 or dt >= cfg.lift_max_steps:
                self._go("carry")
            return target, 1.0
        return goal + self.held, 1.0

    def act(self, env) -> np.ndarray:
        d, cfg = env.sim.data, self.cfg
        palm = d.site_xpos[self.palm_site].copy()
        target, grip = self._target(d, palm, d.xpos[self.obj].copy(), d.site_xpos[self.goal].copy())
        step = target - self.setpoint
        norm = np.linalg.norm(step)
        self.setpoint = self.setpoint + (step if norm <= cfg.speed else step * cfg.speed / norm)
        q_des = self.ik.solve(d, self.setpoint)
        q_des = np.append(q_des, -cfg.wrist_level * q_des[3])
        qdot_des = (q_des - self.q_prev) / env.sim.env.dt if self.q_prev is not None else None
        self.q_prev = q_des
        self.q[self.joints] = servo_target(self.model, d, self.servo, self.joints, q_des,
                                           cfg.servo_gain, cfg.servo_damping, qdot_des)
        self.q[self.fingers] = cfg.finger_close * grip
        self.q[self.thumb] = np.asarray(cfg.thumb_close) * grip
        self.t += 1
        return self.servo.action(self.q)
