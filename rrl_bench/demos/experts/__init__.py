"""Expert policies that generate demonstrations, one factory per task.

Interface (fixed; every expert implements it):

    expert = make_expert(task_id, seed)
    obs, info = env.reset(seed=s)   # env = rrl_bench.make(task_id, pixels=False)
    expert.reset(env)               # once per episode, after env.reset
    action = expert.act(env)        # every step; may read env.sim (model, data,
                                    # get_sim_state/set_sim_state) -- privileged access

Meta-World tasks use the scripted policies Meta-World ships (they read the state obs);
Adroit tasks use `rrl_bench.demos.experts.adroit:make_adroit_expert` (imported lazily);
DMC tasks have no expert: the paper's methods need no DMC demonstrations.
"""
from __future__ import annotations

import importlib
from typing import Callable, Protocol

import numpy as np


class Expert(Protocol):
    name: str  # recorded as the demo set's source, e.g. "metaworld.SawyerReachV3Policy"
    version: str  # bump when behaviour changes: it is part of the demo cache key

    def reset(self, env) -> None: ...

    def act(self, env) -> np.ndarray: ...


class ExpertUnavailableError(ValueError):
    """No expert exists (or can be imported) for this task."""


class MetaWorldExpert:
    """Meta-World's scripted policy, fed the TaskEnv's current state observation."""

    def __init__(self, policy_cls_name: str):
        import metaworld
        from metaworld import policies

        self.name = f"metaworld.policies.{policy_cls_name}"
        self.version = f"metaworld-{metaworld.__version__}" if hasattr(metaworld, "__version__") else "metaworld-3.1.1"
        self._policy = getattr(policies, policy_cls_name)()

    def reset(self, env) -> None:  # the scripted policies are stateless
        pass

    def act(self, env) -> np.ndarray:
        action = self._policy.get_action(env.sim.state())
        return np.clip(np.asarray(action, dtype=np.float64), env.action_space.low, env.action_space.high)


def _metaworld(policy_cls_name: str) -> Callable[[str, int], Expert]:
    return lambda task_id, seed: MetaWorldExpert(policy_cls_name)


def _lazy(module: str, attr: str) -> Callable[[str, int], Expert]:
    def factory(task_id: str, seed: int) -> Expert:
        try:
            make = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise ExpertUnavailableError(f"expert for {task_id} not available ({module}:{attr}: {e})") from None
        return make(task_id, seed)

    return factory


_ADROIT = _lazy("rrl_bench.demos.experts.adroit", "make_adroit_expert")
EXPERTS: dict[str, Callable[[str, int], Expert]] = {
    "mjrl/peg-insertion": _metaworld("SawyerPegInsertionSideV3Policy"),
    "mjrl/reacher": _metaworld("SawyerReachV3Policy"),
    "adroit/pen": _ADROIT,
    "adroit/door": _ADROIT,
    "adroit/hammer": _ADROIT,
    "adroit/relocate": _ADROIT,
}


def make_expert(task_id: str, seed: int) -> Expert:
    from rrl_bench.tasks import get_task

    task = get_task(task_id)  # unknown ids fail with the registry's message
    if task.family == "dmc":
        raise ExpertUnavailableError(
            f"{task_id}: no DMC demonstrations; the paper's DMC methods (RAD, CURL, SAC+AE, DrQ, RRL+SAC) "
            "learn without them")
    if task_id not in EXPERTS:
        raise ExpertUnavailableError(f"no expert registered for {task_id}; experts exist for: {', '.join(EXPERTS)}")
    return EXPERTS[task_id](task_id, int(seed))


__all__ = ["Expert", "ExpertUnavailableError", "MetaWorldExpert", "EXPERTS", "make_expert"]
