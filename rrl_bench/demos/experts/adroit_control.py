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
        # Targets a servo can hold: its ctrlrange mapped to q. For the arm this is wider than
        # the joint range, and the excess is what holds a joint against gravity (ARTy, the
        # vertical slide, cannot lift the arm off its bottom stop with targets inside its
        # range: it needs ~48 N, i.e. 0.24 m of servo error).
        self.servo_range = model.actuator_ctrlrange / self.ctrl_per_q[:, None]

    def idx(self, names) -> np.ndarray:
        """Actuator indices of the named joints; names missing from this model are skipped."""
        return np.array([self.index[n] for n in names if n in self.index], dtype=int)

    def current(self, data) -> np.ndarray:
        return data.qpos[self.qpos_adr].copy()

    def action(self, q_target: np.ndarray) -> np.ndarray:
        q = np.clip(q_target, self.servo_range[:, 0], self.servo_range[:, 1])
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


class SiteIK:
    """Joint positions that put a site at a world point, solved to convergence on a scratch copy.

    Unlike `PalmIK` (one damped step per control step, fed back through the servos), this
    solves the kinematics offline each step, so the servo loop only has to track a joint
    target: stepping the IK through the live arm made joints at a limit (the vertical slide
    rests on its bottom stop) toggle between frozen and free every step and the arm
    chattered. `cost` makes some joints dearer than others (a pitch of the whole arm tilts
    the hand; the slides do not).
    """

    def __init__(self, model, site: str, servo: JointServo, joints, cost=None,
                 follow=(), iters: int = 20, damping: float = 1e-4):
        """`follow`: (joint, leader, factor) triples; joint = factor * leader, e.g. a wrist
        that cancels an arm pitch so the palm keeps its attitude."""
        self.model, self.servo = model, servo
        self.site = model.site(site).id
        self.body, self.local = None, None
        self.act = servo.idx(joints)
        self.dofs, self.qadr = servo.dof_adr[self.act], servo.qpos_adr[self.act]
        self.lo, self.hi = servo.q_range[self.act, 0], servo.q_range[self.act, 1]
        self.cost = np.ones(len(self.act)) if cost is None else np.asarray(cost, dtype=np.float64)
        self.iters, self.damping = iters, damping
        leader = {n: i for i, n in enumerate(joints)}
        self.follow = [(servo.idx([j])[0], leader[lead], float(k)) for j, lead, k in follow]
        self.scratch = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))

    def attach(self, body: str, local: np.ndarray) -> None:
        """Solve for a point fixed in `body` instead of the site (e.g. a held tool's tip)."""
        self.body, self.local = self.model.body(body).id, np.asarray(local, dtype=np.float64)

    def point(self, data) -> np.ndarray:
        if self.body is None:
            return data.site_xpos[self.site].copy()
        return data.xpos[self.body] + data.xmat[self.body].reshape(3, 3) @ self.local

    def solve(self, data, target: np.ndarray, q0: np.ndarray | None = None) -> np.ndarray:
        m, s = self.model, self.scratch
        s.qpos[:] = data.qpos
        q = (data.qpos[self.qadr] if q0 is None else q0).copy()
        for _ in range(self.iters):
            s.qpos[self.qadr] = q
            for j, lead, k in self.follow:
                s.qpos[self.servo.qpos_adr[j]] = k * q[lead]
            mujoco.mj_kinematics(m, s)
            mujoco.mj_comPos(m, s)
            p = self.point(s)
            err = target - p
            if err @ err < 1e-8:
                break
            if self.body is None:
                mujoco.mj_jacSite(m, s, self._jacp, None, self.site)
            else:
                mujoco.mj_jac(m, s, self._jacp, None, p, self.body)
            jac0 = self._jacp[:, self.dofs].copy()
            for j, lead, k in self.follow:
                jac0[:, lead] += k * self._jacp[:, self.servo.dof_adr[j]]
            free = np.ones(len(q), dtype=bool)
            for _ in range(3):  # joints on a stop that the step would push further drop out
                jac = jac0 / self.cost * free
                dq = jac.T @ np.linalg.solve(jac @ jac.T + self.damping * np.eye(3), err) / self.cost
                stuck = ((q <= self.lo + 1e-6) & (dq < 0)) | ((q >= self.hi - 1e-6) & (dq > 0))
                if not (stuck & free).any():
                    break
                free &= ~stuck
            q = np.clip(q + dq * free, self.lo, self.hi)
        return q


def servo_target(model, data, servo: JointServo, act: np.ndarray, q_des: np.ndarray,
                 gain: float = 2.0, damping: float = 0.05,
                 qdot_des: np.ndarray | None = None) -> np.ndarray:
    """Servo set-points that make joints `act` track `q_des` (moving at `qdot_des`).

    The arm servos are soft (200 N/m against 20 N s/m of joint damping), so the set-point
    leads the wanted position by `gain` times the error, by the gravity load over the
    stiffness and by the force the joint damping takes at the wanted speed; `damping`
    (times the velocity error) keeps the lead from ringing.
    """
    dofs, qadr = servo.dof_adr[act], servo.qpos_adr[act]
    stiffness = -model.actuator_biasprm[act, 1]
    v_des = np.zeros(len(act)) if qdot_des is None else qdot_des
    return (q_des + gain * (q_des - data.qpos[qadr]) + data.qfrc_bias[dofs] / stiffness
            + model.dof_damping[dofs] * v_des / stiffness + damping * (v_des - data.qvel[dofs]))
