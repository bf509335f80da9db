"""What the task layer needs from an evaluation condition, as a protocol.

The conditions themselves live above this layer (`rrl_bench.perturb.Condition`); tasks may
not import them, so TaskEnv is typed against the few members it calls, and perturb's
classes satisfy these protocols structurally (no inheritance, no registration).
Spec edits are not part of it: a condition's edits reach the simulator as plain
SpecEditor callables (simulator.py), built by whoever pairs task and condition (envs).
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from rrl_bench.tasks.simulator import Simulator
from rrl_bench.tasks.spec import TaskSpec


@runtime_checkable
class BoundCondition(Protocol):
    """A condition attached to one simulator: what TaskEnv calls every episode and step."""

    def on_reset(self, rng: np.random.Generator) -> dict:
        """Set this episode's runtime model fields from `rng`; return the sampled
        parameters (JSON-ready), reported as info["condition_params"]."""

    def on_step(self, t: int) -> None:
        """Control step t was taken (moving distractors update runtime fields here; render-only)."""

    def on_proprio(self, proprio: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Proprioception as the policy sees it (sensor corruption; identity otherwise)."""


@runtime_checkable
class TaskCondition(Protocol):
    """A condition as TaskEnv holds it. Read-only properties, so a frozen dataclass
    (perturb.Condition) conforms."""

    @property
    def id(self) -> str:
        """Reported as info["condition"]."""

    @property
    def seed_key(self) -> str:
        """Names the episode's condition and sensor random streams."""

    def attach(self, sim: Simulator, task: TaskSpec) -> BoundCondition:
        """Bind to a compiled simulator, once per env."""


class BareCondition:
    """No condition at all: no spec edits, no draws, proprio untouched. TaskEnv's default,
    and observation-for-observation what an empty perturb.Condition("bare") does (that one
    also draws nothing when it has no components)."""

    id = seed_key = "bare"

    def attach(self, sim, task) -> BareCondition:
        return self

    def on_reset(self, rng: np.random.Generator) -> dict:
        return {}

    def on_step(self, t: int) -> None:
        pass

    def on_proprio(self, proprio: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return proprio


BARE = BareCondition()
