"""What an evaluation record was evaluated under: its condition key.

A condition id names a preset file, and a preset can be edited; the episode seeds follow the
episode count. The key hashes what the draws follow (each kind's resolved parameters at the
record's severity or strength, the random stream's name, the episode seeds), so a record
knows when it no longer answers for its id: run.runner.evaluate_into_store moves it to
eval/stale/ and evaluates again, and RunStore.is_done does not count it.
"""
from __future__ import annotations

import hashlib
import json

from rrl_bench.core.profiles import EVAL_BASE_SEED
from rrl_bench.perturb.sensors import SENSOR_KINDS
from rrl_bench.util import seeding


def eval_seeds(n_episodes: int) -> list[int]:
    """The reset seeds of a condition's evaluation episodes (the same for every method)."""
    return [seeding.episode_seed(EVAL_BASE_SEED, i, "eval") for i in range(n_episodes)]


def condition_params(condition_id: str) -> dict:
    """The resolved parameters of a condition id (presets read now): JSON-ready."""
    from rrl_bench.perturb import get_condition

    cond = get_condition(condition_id)
    return {"id": cond.id, "stream": cond.seed_key,
            "components": [[kind, params.as_dict()] for kind, params in cond.components]}


def reads_state(method_id: str) -> bool:
    """Whether a method's policy reads `state`, whose joint entries sensor conditions corrupt
    since 2026-12-20 (before, they reached proprio only)."""
    from rrl_bench.core.methods import EXTERNAL_PREFIX, find_method

    if method_id.startswith(EXTERNAL_PREFIX):  # an external policy gets the whole observation
        return True
    method = find_method(method_id)
    return method is not None and "state" in method.observations


def condition_key(condition_id: str, seeds: list[int], state_input: bool = False) -> str:
    """`state_input`: the policy reads `state`; with a sensor component in the condition the key
    says that the corruption reaches the state's joint entries, so a record made before it did
    (or for a policy that does not read state) never answers for one that does."""
    params = condition_params(condition_id)
    body = {"condition": params, "seeds": [int(s) for s in seeds]}
    if state_input and any(kind in SENSOR_KINDS for kind, _ in params["components"]):
        body["sensors_reach"] = "proprio and state joints"
    text = json.dumps(body, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def stamp(summary: dict, condition_id: str, seeds: list[int], state_input: bool = False) -> dict:
    return {**summary, "condition_key": condition_key(condition_id, seeds, state_input),
            "episode_seeds": [int(s) for s in seeds]}


def record_seeds(record: dict) -> list[int]:
    if "episode_seeds" in record:
        return [int(s) for s in record["episode_seeds"]]
    return [int(e["seed"]) for e in record.get("episodes") or []]


def is_current(record: dict, condition_id: str, eval_episodes: int | None = None, state_input: bool = False) -> bool:
    """Whether a stored record still answers for condition_id (eval_episodes None: at its own
    episode count). A record without a key predates keys and is taken as it is (`store migrate`
    stamps one after checking its draws)."""
    if "condition_key" not in record:
        return True
    n = eval_episodes if eval_episodes is not None else int(record.get("n_episodes") or len(record_seeds(record)))
    return record["condition_key"] == condition_key(condition_id, eval_seeds(n), state_input)
