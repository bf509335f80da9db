"""Expert policies that generate demonstrations, one factory per task.

Interface (fixed; every expert implements it):

    expert = make_expert(task_id, seed)
    obs, info = env.reset(seed=s)   # env = rrl_bench.make(task_id, pixels=False)
    expert.reset(env)               # once per episode, after env.reset
    action = expert.act(env)        # every step; may read env.sim (model, data,
                                    # get_sim_state/set_sim_state) -- privileged access

`act` must read the current state rather than assume its last action was executed: demo
generation may execute a perturbed action (DART noise, see generate.py) and record `act`'s
output as the label, so each call is the expert's correction from wherever the arm is now.

Meta-World tasks use the scripted policies Meta-World ships (they read the state obs);
Adroit tasks use the DAPG authors' released policies (`released.py`, mean action; they
replaced the project's scripted stage controllers, which solved the tasks but could not be
cloned from the state the policy sees: velocity feedback, stage timers, remembered offsets);
robosuite tasks use scripted controllers on the state vector (`panda.py`: stage chosen
from the current positions and gripper opening every step, no timers);
DMC tasks have no expert: the paper's methods need no DMC demonstrations.
"""
from __future__ import annotations

import hashlib
import importlib
import inspect
import sys
from pathlib import Path
from typing import Callable, Protocol

import numpy as np


class Expert(Protocol):
    # name: recorded as the demo set's source; version: part of the demo cache key, bump it
    # when behaviour changes. Both optional: make_expert fills in the class path and a hash
    # of the expert's source files.
    name: str
    version: str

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
        try:
            return make(task_id, seed)
        except NotImplementedError as e:
            raise ExpertUnavailableError(f"expert for {task_id} not available: {e}") from None

    return factory


_ADROIT = _lazy("rrl_bench.demos.experts.released", "make_released_expert")
_PANDA = _lazy("rrl_bench.demos.experts.panda", "make_panda_expert")
EXPERTS: dict[str, Callable[[str, int], Expert]] = {
    "mjrl/peg-insertion": _metaworld("SawyerPegInsertionSideV3Policy"),
    "mjrl/reacher": _metaworld("SawyerReachV3Policy"),
    "adroit/pen": _ADROIT,
    "adroit/door": _ADROIT,
    "adroit/hammer": _ADROIT,
    "adroit/relocate": _ADROIT,
    "robosuite/lift": _PANDA,
    "robosuite/stack": _PANDA,
    "robosuite/door": _PANDA,
    "robosuite/pick-place-can": _PANDA,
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
    return _identified(EXPERTS[task_id](task_id, int(seed)))


def _identified(expert) -> Expert:
    """Fill in `name` and `version` where an expert leaves them out.

    The version goes into the demo cache key, so a missing one is a hash of the expert's
    source (its module and the modules of its package it uses): editing the expert
    invalidates its cached sets, adding another task's expert does not.
    """
    cls = type(expert)
    if not getattr(expert, "name", None):
        expert.name = f"{cls.__module__}.{cls.__qualname__}"
    if not getattr(expert, "version", None):
        expert.version = _source_version(cls)
    return expert


def _source_version(cls) -> str:
    """Hash of the source of `cls`'s module and of the modules of its package it uses."""
    package = cls.__module__.rpartition(".")[0] + "."
    seen, todo = set(), [cls.__module__]
    while todo:
        name = todo.pop()
        if name in seen or name not in sys.modules:
            continue
        seen.add(name)
        for value in vars(sys.modules[name]).values():
            dep = value.__name__ if inspect.ismodule(value) else getattr(value, "__module__", None)
            if isinstance(dep, str) and dep.startswith(package):
                todo.append(dep)
    digest = hashlib.sha256()
    for name in sorted(seen):
        digest.update(name.encode() + Path(inspect.getfile(sys.modules[name])).read_bytes())
    return "src-" + digest.hexdigest()[:12]


__all__ = ["Expert", "ExpertUnavailableError", "MetaWorldExpert", "EXPERTS", "make_expert"]
