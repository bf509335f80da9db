"""Evaluation conditions: visual distractors and sensor perturbations.

A Condition enters a TaskEnv's life in three places:
  edit_spec(spec, task)   once, before the model is compiled (extra lights, geom slots)
  attach(sim, task)       once, after compilation: returns the per-env ActiveCondition
  ActiveCondition         on_reset(rng) sets runtime model fields every episode and returns
                          the sampled parameters; on_proprio(x, rng) corrupts proprioception
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


class ActiveCondition:
    """A condition bound to one simulator (holds its model ids)."""

    def on_reset(self, rng: np.random.Generator) -> dict:
        return {}

    def on_proprio(self, proprio: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return proprio


@dataclass(frozen=True)
class Condition:
    id: str
    description: str = "no perturbation"

    def edit_spec(self, spec: mujoco.MjSpec, task) -> None:
        return None

    def attach(self, sim, task) -> ActiveCondition:
        return ActiveCondition()


CONDITIONS: dict[str, Condition] = {"clean": Condition("clean", "no perturbation")}


class UnknownConditionError(ValueError):
    pass


def get_condition(condition_id: str) -> Condition:
    if condition_id not in CONDITIONS:
        raise UnknownConditionError(
            f"unknown condition {condition_id!r}; available: {', '.join(sorted(CONDITIONS))}"
        )
    return CONDITIONS[condition_id]
