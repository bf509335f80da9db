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


def condition_key(condition_id: str, seeds: list[int]) -> str:
    text = json.dumps({"condition": condition_params(condition_id), "seeds": [int(s) for s in seeds]},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def stamp(summary: dict, condition_id: str, seeds: list[int]) -> dict:
    return {**summary, "condition_key": condition_key(condition_id, seeds), "episode_seeds": [int(s) for s in seeds]}


def record_seeds(record: dict) -> list[int]:
    if "episode_seeds" in record:
        return [int(s) for s in record["episode_seeds"]]
    return [int(e["seed"]) for e in record.get("episodes") or []]


def is_current(record: dict, condition_id: str, eval_episodes: int | None = None) -> bool:
    """Whether a stored record still answers for condition_id (eval_episodes None: at its own
    episode count). A record without a key predates keys and is taken as it is (`store migrate`
    stamps one after checking its draws)."""
    if "condition_key" not in record:
        return True
    n = eval_episodes if eval_episodes is not None else int(record.get("n_episodes") or len(record_seeds(record)))
    return record["condition_key"] == condition_key(condition_id, eval_seeds(n))
