"""A condition id keeps meaning what it meant: the checked-in reference evaluation records
(reports/reference/) store each episode's drawn condition parameters, and today's code must
draw the same ones for the same task, condition and episode seed. A change that moves them
(new geoms in the placement's free-space test, a reordered random stream) would silently
make old and new reference runs face different distractors."""
import glob
import json
from pathlib import Path

import pytest

from rrl_bench.tasks import make

REFERENCE = Path(__file__).resolve().parents[2] / "reports" / "reference" / "_store"


def _records() -> list[tuple[str, str, Path]]:
    seen, out = set(), []
    for rec in sorted(REFERENCE.glob("*/eval/*.json")):
        task = json.loads((rec.parents[1] / "spec.json").read_text())["task"]
        cond = json.loads(rec.read_text())["condition"]
        if cond != "clean" and (task, cond) not in seen:  # one record per task and condition suffices
            seen.add((task, cond))
            out.append((task, cond, rec))
    return out


@pytest.mark.parametrize("task, condition, record", _records(), ids=lambda v: v if isinstance(v, str) else "")
def test_condition_draws_match_the_checked_in_reference_records(task, condition, record):
    episodes = json.loads(record.read_text())["episodes"]
    env = make(task, condition=condition, pixels=False)
    try:
        for e in episodes:
            _, info = env.reset(seed=e["seed"])
            assert json.loads(json.dumps(info["condition_params"])) == e["condition_params"], (
                f"{task} {condition} seed {e['seed']}: the draws differ from {record}")
    finally:
        env.close()
