"""Simulator states recovered from recorded observations, for datasets that store no state.

The hand_dapg human door demos record the 39-d observation at every step but only the
initial simulator state; replaying their actions open loop in MuJoCo 3 drifts (6 of 25
still succeed). The observations, though, are the demonstration: they hold every joint
position but one. An `ObservationLayout` says which observation entries are which qpos
addresses; the qpos entries it does not list are solved for, per step, by least squares
on the whole observation through forward kinematics (for door: the first arm slide `ARTz`,
which the recorded palm position fixes).

Velocities are not recorded. They are the finite difference of consecutive restored
positions (`mj_differentiatePos` over the control step; the last step repeats the one
before): a restored state then moves the way the human's did during the next step, which
zero velocities would not (the arm would start each step at rest).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import least_squares


@dataclass(frozen=True)
class ObservationLayout:
    direct: tuple[tuple[int, int], ...]  # (observation index, qpos address) pairs read straight off
    ignore: tuple[int, ...] = ()  # observation entries the fit leaves out (thresholded flags)


# gymnasium-robotics AdroitHandDoor _get_obs: qpos[1:-2], latch (qpos[-1]), hinge (qpos[-2]),
# palm xyz, handle xyz, palm - handle, door_open flag
LAYOUTS: dict[str, ObservationLayout] = {
    "adroit/door": ObservationLayout(tuple((i, i + 1) for i in range(27)) + ((27, 29), (28, 28)), ignore=(38,)),
}


def has_layout(task_id: str) -> bool:
    return task_id in LAYOUTS


def states_from_observations(env, observations: np.ndarray, constants: dict[str, np.ndarray]) -> dict:
    """Per-step qpos and qvel (T rows each) that reproduce `observations` in `env`'s simulator.

    constants: the state keys that do not change within the episode (e.g. door_body_pos),
    set before solving. Returns {"qpos", "qvel", "fit_error"}: fit_error[t] is the largest
    absolute gap between our observation at the solved state and the recorded one.
    """
    layout = LAYOUTS[env.task.id]
    sim = env.sim
    model, data = sim.model, sim.data
    obs = np.asarray(observations, np.float64)
    known = np.array([q for _, q in layout.direct])
    unknown = np.setdiff1d(np.arange(model.nq), known)
    fit = np.setdiff1d(np.arange(obs.shape[1]), layout.ignore)
    sim.set_sim_state({**sim.get_sim_state(), **constants})
    qpos = np.tile(data.qpos, (len(obs), 1))
    guess = data.qpos[unknown].copy()
    low, high = _bounds(model, unknown)
    errors = np.zeros(len(obs))
    for t, o in enumerate(obs):
        qpos[t, known] = o[[i for i, _ in layout.direct]]

        def residual(x, t=t):
            qpos[t, unknown] = x
            return _observe(sim, qpos[t])[fit] - obs[t, fit]

        sol = least_squares(residual, np.clip(guess, low, high), bounds=(low, high), xtol=1e-12, ftol=1e-12)
        qpos[t, unknown] = guess = sol.x
        errors[t] = np.abs(_observe(sim, qpos[t]) - obs[t])[fit].max()
    return {"qpos": qpos, "qvel": _velocities(model, qpos, sim.env.dt), "fit_error": errors}


def _observe(sim, qpos: np.ndarray) -> np.ndarray:
    """The env's observation at `qpos` (gymnasium-robotics' `_get_obs`, positions only)."""
    sim.data.qpos[:] = qpos
    sim.data.qvel[:] = 0.0
    mujoco.mj_kinematics(sim.model, sim.data)
    return np.asarray(sim.env._get_obs(), np.float64)


def _bounds(model, addrs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint ranges of the qpos addresses (1-dof joints; unlimited ones unbounded)."""
    low, high = np.full(len(addrs), -np.inf), np.full(len(addrs), np.inf)
    for k, a in enumerate(addrs):
        j = int(np.flatnonzero(model.jnt_qposadr == a)[0])
        if model.jnt_limited[j]:
            low[k], high[k] = model.jnt_range[j]
    return low, high


def _velocities(model, qpos: np.ndarray, dt: float) -> np.ndarray:
    qvel = np.zeros((len(qpos), model.nv))
    for t in range(len(qpos) - 1):
        mujoco.mj_differentiatePos(model, qvel[t], dt, qpos[t], qpos[t + 1])
    if len(qpos) > 1:
        qvel[-1] = qvel[-2]
    return qvel


__all__ = ["ObservationLayout", "LAYOUTS", "has_layout", "states_from_observations"]
