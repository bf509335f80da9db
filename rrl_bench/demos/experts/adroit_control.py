"""Low-level control for the Adroit hand: joint targets to actions, and palm inverse kinematics.

Every Adroit actuator is a position servo, force = gain * ctrl + bias1 * q, so the joint
settles where q = -gain / bias1 * ctrl (the arm's slides/hinges have gain 500, bias -200,
i.e. q = 2.5 * ctrl; the hand joints have q = ctrl). Experts therefore think in joint
targets and convert them to the env's normalised action only at the end.
"""
from __future__ import annotations

import mujoco
import numpy as np


class JointServo:
    """Joint-space targets for every actuated joint, and their normalised action."""

    def __init__(self, env):
        model = env.sim.model
        upstream = env.sim.env
        self.model = model
        self.act_mean = np.asarray(upstream.act_mean, dtype=np.float64)
        self.act_rng = np.asarray(upstream.act_rng, dtype=np.float64)
        self.joint_ids = model.actuator_trnid[:, 0].copy()
        self.qpos_adr = model.jnt_qposadr[self.joint_ids]
        self.dof_adr = model.jnt_dofadr[self.joint_ids]
        self.ctrl_per_q = -model.actuator_biasprm[:, 1] / model.actuator_gainprm[:, 0]
        self.names = [model.joint(j).name for j in self.joint_ids]
        self.index = {name: i for i, name in enumerate(self.names)}
        self.q_range = model.jnt_range[self.joint_ids].copy()

    def idx(self, names) -> np.ndarray:
        """Actuator indices of the named joints; names missing from this model are skipped."""
        return np.array([self.index[n] for n in names if n in self.index], dtype=int)

    def current(self, data) -> np.ndarray:
        return data.qpos[self.qpos_adr].copy()

    def action(self, q_target: np.ndarray) -> np.ndarray:
        q = np.clip(q_target, self.q_range[:, 0], self.q_range[:, 1])
        return np.clip((q * self.ctrl_per_q - self.act_mean) / self.act_rng, -1.0, 1.0)


class PalmIK:
    """Damped least-squares steps that move a site with a subset of the arm's joints."""

    def __init__(self, model, site: str, servo: JointServo, joints, damping: float = 1e-2):
        self.model = model
        self.site = model.site(site).id
        self.act = servo.idx(joints)
        self.dofs = servo.dof_adr[self.act]
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self.damping = damping
        self.lo, self.hi = servo.q_range[self.act, 0], servo.q_range[self.act, 1]
        self.qadr = servo.qpos_adr[self.act]

    def pos(self, data) -> np.ndarray:
        return data.site_xpos[self.site].copy()

    def step(self, data, err: np.ndarray, rot_err: np.ndarray | None = None,
             rot_weight: float = 0.3) -> np.ndarray:
        """Joint increments (for `self.act`) that reduce a position (and rotation) error.

        A joint at its limit that the solution would push further out is frozen and the
        step re-solved, so the remaining joints take over (e.g. the slide extends when a
        shoulder rotation saturates).
        """
        mujoco.mj_jacSite(self.model, data, self._jacp, self._jacr, self.site)
        jac, e = self._jacp[:, self.dofs], err
        if rot_err is not None:
            jac = np.vstack([jac, rot_weight * self._jacr[:, self.dofs]])
            e = np.concatenate([err, rot_weight * rot_err])
        q = data.qpos[self.qadr]
        free = np.ones(len(self.dofs), dtype=bool)
        for _ in range(2):
            j = jac * free
            dq = j.T @ np.linalg.solve(j @ j.T + self.damping * np.eye(j.shape[0]), e)
            stuck = ((q <= self.lo + 0.05) & (dq < 0)) | ((q >= self.hi - 0.05) & (dq > 0))
            if not (stuck & free).any():
                break
            free &= ~stuck
        return dq * free


def rotation_error(current: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """World-frame rotation vector taking 3x3 `current` to `desired`."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (desired @ current.T).ravel())
    vel = np.zeros(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


class ArmTracker:
    """Drives a site toward a Cartesian target through the arm's position servos.

    The servo target is q + kp * dq_ik + gravity / stiffness - kd * qdot: the IK step gives
    the direction, the gravity term removes the servo's steady-state sag (arm servos are
    only 200 N/m or Nm/rad stiff) and the velocity term damps the otherwise underdamped
    arm. An integrating target wound up and overshot in trials; this one does not.
    """

    def __init__(self, model, servo: JointServo, joints, site: str = "S_grasp",
                 kp: float = 8.0, kd: float = 0.3, clamp: float = 0.12):
        self.ik = PalmIK(model, site, servo, joints)
        self.servo = servo
        self.stiffness = -model.actuator_biasprm[self.ik.act, 1]
        self.kp, self.kd, self.clamp = kp, kd, clamp

    def pos(self, data) -> np.ndarray:
        return self.ik.pos(data)

    def command(self, data, q_target: np.ndarray, target: np.ndarray) -> None:
        """Write the arm joints' servo targets into `q_target` (in place)."""
        err = target - self.ik.pos(data)
        norm = np.linalg.norm(err)
        if norm > self.clamp:
            err *= self.clamp / norm
        dq = self.ik.step(data, err)
        dofs = self.ik.dofs
        q_target[self.ik.act] = (data.qpos[self.ik.qadr] + self.kp * dq
                                 + data.qfrc_bias[dofs] / self.stiffness - self.kd * data.qvel[dofs])
