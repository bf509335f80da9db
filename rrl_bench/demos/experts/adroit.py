"""Adroit experts on privileged simulator state, behind one factory.

`make_adroit_expert(task_id, seed)` returns an object with `reset(env)` (call it after
`env.reset(seed=...)`) and `act(env) -> action in [-1, 1]`. `env` is a TaskEnv made with
`rrl_bench.make(task_id, pixels=False, ...)`; the experts read `env.sim.model/data`.
Each expert is deterministic given (seed, env reset seed).
"""
from __future__ import annotations

from rrl_bench.demos.experts.adroit_door import DoorExpert
from rrl_bench.demos.experts.adroit_hammer import HammerExpert
from rrl_bench.demos.experts.adroit_pen import PenExpert
from rrl_bench.demos.experts.adroit_relocate import RelocateExpert

_EXPERTS = {"adroit/door": DoorExpert, "adroit/hammer": HammerExpert, "adroit/pen": PenExpert,
            "adroit/relocate": RelocateExpert}
# door, hammer and relocate are scripted stage controllers (~0.2-1 s/episode); pen is a
# sampling planner (MPPI, ~20 s/episode on 2 cores).


def supported_tasks() -> tuple[str, ...]:
    return tuple(_EXPERTS)


def make_adroit_expert(task_id: str, seed: int):
    if task_id not in _EXPERTS:
        raise NotImplementedError(
            f"no Adroit expert for {task_id!r} yet; available: {', '.join(_EXPERTS)}")
    return _EXPERTS[task_id](seed)
