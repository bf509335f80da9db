"""sensor-noise and sensor-dropout: corrupt the joint readings (never pixels, never object state).

Both read the joints behind each proprio entry (the simulator's proprio qpos addresses).
Where the task's `state` holds the same joint positions (simulator.state_proprio_index:
Adroit's hand, robosuite's arm and gripper, DMC's "position" joints; Meta-World's Sawyer
state holds none), TaskEnv writes the corrupted readings there too, so a state policy sees
the same sensor as a proprio one (docs/conditions.md lists the entries per task).
Joint range: limited joints use model.jnt_range; an unlimited hinge counts a full turn
(2 pi); an unlimited slide (DMC cup-catch's cup) counts the model's extent
(model.stat.extent, MuJoCo's own size of the scene).

sensor-noise: proprio + N(0, (std * range_j)^2), a fresh draw every observation from the
env's sensor stream. The paper's 2 % is std = 0.02.
sensor-dropout: per episode, `joints` readings fail, each for a span of `span` x the
task's horizon starting at a uniform step, either stuck at the last good reading
("hold"; a span starting at reset freezes the first reading) or reading zero ("zero").
Strength s scales the span range by s: at 0 no reading fails.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.params import Choices, Count, Interval, Number, Params

DROPOUT_MODES = ("hold", "zero")
SENSOR_KINDS = ("sensor_noise", "sensor_dropout")  # the kinds below: they corrupt readings, not pixels
# where each simulator family keeps the qpos addresses behind proprio (public name first)
_PROPRIO_ATTRS = ("proprio_qposadr",)


def proprio_joints(sim) -> np.ndarray:
    """Joint ids behind each proprio entry, in order."""
    m = sim.model
    adr = next((getattr(sim, a) for a in _PROPRIO_ATTRS if hasattr(sim, a)), None)
    if adr is None:
        raise TypeError(f"{type(sim).__name__} does not expose its proprio qpos addresses ({_PROPRIO_ATTRS[0]})")
    one_dof = (m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE) | (m.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE)
    by_adr = {int(m.jnt_qposadr[j]): j for j in range(m.njnt) if one_dof[j]}
    return np.array([by_adr[int(a)] for a in np.asarray(adr).ravel()], int)


def joint_ranges(model, joints: np.ndarray) -> np.ndarray:
    out = np.empty(len(joints))
    for i, j in enumerate(joints):
        if model.jnt_limited[j]:
            out[i] = model.jnt_range[j, 1] - model.jnt_range[j, 0]
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            out[i] = 2 * np.pi
        else:
            out[i] = model.stat.extent
    return out


@dataclass(frozen=True)
class SensorNoiseParams(Params):
    KIND = "sensor_noise"
    FIELDS = {"std": Number(0.02, lo=0.0, hi=1.0, doc="noise std as a fraction of each joint's range")}
    NEUTRAL = {"std": 0.0}
    std: float = FIELDS["std"].default


@dataclass(frozen=True)
class SensorDropoutParams(Params):
    KIND = "sensor_dropout"
    FIELDS = {
        "joints": Count((1, 1), lo=1, doc="readings that fail per episode"),
        "span": Interval((0.1, 0.3), lo=0.0, hi=1.0, doc="failure length, fraction of the horizon"),
        "modes": Choices(DROPOUT_MODES, allowed=DROPOUT_MODES),
    }
    NEUTRAL = {"span": (0.0, 0.0)}  # strength 0 (sweeps): failures of no length; in between, shorter ones
    joints: tuple = FIELDS["joints"].default
    span: tuple = FIELDS["span"].default
    modes: tuple = FIELDS["modes"].default


class SensorNoise:
    def __init__(self, params: SensorNoiseParams, scene):
        self.p = params
        self.joints = proprio_joints(scene.sim)
        self.std = params.std * joint_ranges(scene.model, self.joints)

    def apply(self, rng) -> dict:
        return {"std_fraction": self.p.std}

    def on_proprio(self, x, rng):
        return x + rng.normal(0.0, self.std).astype(x.dtype)


class SensorDropout:
    def __init__(self, params: SensorDropoutParams, scene):
        self.p = params
        self.horizon = int(scene.task.horizon)
        self.names = [scene.model.joint(j).name for j in proprio_joints(scene.sim)]
        self.failures: list[tuple[int, int, int, str]] = []
        self.t = 0
        self.last = None
        self.held = {}

    def apply(self, rng) -> dict:
        n = len(self.names)
        k = min(n, int(rng.integers(self.p.joints[0], self.p.joints[1] + 1)))
        idx = rng.choice(n, size=k, replace=False)
        self.failures = []
        for i in idx:
            length = int(round(rng.uniform(*self.p.span) * self.horizon))  # 0 (strength 0): never fails
            start = int(rng.integers(0, max(1, self.horizon - length + 1)))
            mode = self.p.modes[int(rng.integers(len(self.p.modes)))]
            self.failures.append((int(i), start, length, mode))
        self.t, self.last, self.held = 0, None, {}
        return {"failures": [{"index": i, "joint": self.names[i], "start": s, "length": n_, "mode": mode}
                             for i, s, n_, mode in self.failures]}

    def on_proprio(self, x, rng):
        out = np.array(x, copy=True)
        for i, start, length, mode in self.failures:
            if start <= self.t < start + length:
                if mode == "zero":
                    out[i] = 0
                else:
                    if i not in self.held:
                        self.held[i] = out[i] if self.last is None else self.last[i]
                    out[i] = self.held[i]
        self.last = out
        self.t += 1
        return out
