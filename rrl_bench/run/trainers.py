"""Which code trains each algorithm family: the run layer's table, read when a run starts.

Trainers are imported by module name only when a run needs one, so listing, validating and
reporting never load torch or stable-baselines3. Each module exposes `train(ctx) -> Agent`.
"""
from __future__ import annotations

import importlib
import importlib.util
from typing import Callable

from rrl_bench.core.methods import MethodSpec

# algorithm family -> the module whose train(ctx) learns it
TRAINERS: dict[str, str] = {
    "random": "rrl_bench.algos.random_policy",
    "dapg": "rrl_bench.algos.dapg.trainer",
    "npg": "rrl_bench.algos.dapg.trainer",
    "bc": "rrl_bench.algos.dapg.trainer",
    "sac": "rrl_bench.algos.sac.trainer",
}


class MethodNotAvailableError(ValueError):
    pass


def unavailable_reason(method: MethodSpec) -> str | None:
    module = TRAINERS.get(method.algorithm)
    try:
        found = module is not None and importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        found = False
    return None if found else f"method {method.id!r} has no trainer (algorithm {method.algorithm!r}: {module or 'unknown'})"


def trainer_for(method: MethodSpec) -> Callable:
    reason = unavailable_reason(method)
    if reason:
        raise MethodNotAvailableError(reason)
    return importlib.import_module(TRAINERS[method.algorithm]).train
