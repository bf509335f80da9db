"""A condition id keeps meaning what it meant: the checked-in reference evaluation records
(reports/reference/) store each episode's drawn condition parameters, and today's code must
draw the same ones for the same task, condition and episode seed. A change that moves them
(new geoms in the placement's free-space test, a reordered random stream) would silently
make old and new reference runs face different distractors."""
import json
import math
from pathlib import Path

import pytest

from rrl_bench.envs.factory import make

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


def _same_draws(a, b) -> bool:
    """Equal structure and values; floats to 1e-12 relative. The raw samples repeat bit for bit,
    but values computed from them (a normalised light direction) can differ in the last bit
    between CPUs (numpy picks SIMD kernels per machine), while another draw differs in every digit."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same_draws(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same_draws(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, (int, float)) and isinstance(b, (int, float)) and math.isclose(a, b, rel_tol=1e-12,
                                                                                            abs_tol=1e-15)
    return a == b


def test_draw_comparison_allows_the_last_bit_only():
    rec = {"lights": [{"light": 0, "dir": [-0.22316902062020313, 0.1536380787696778]}]}
    assert _same_draws({"lights": [{"light": 0, "dir": [-0.2231690206202031, 0.15363807876967778]}]}, rec)
    assert not _same_draws({"lights": [{"light": 0, "dir": [-0.2231690206, 0.15363807876967778]}]}, rec)
    assert not _same_draws({"lights": [{"light": 1, "dir": [-0.22316902062020313, 0.1536380787696778]}]}, rec)
    assert not _same_draws({"lights": []}, rec)


@pytest.mark.parametrize("task, condition, record", _records(), ids=lambda v: v if isinstance(v, str) else "")
def test_condition_draws_match_the_checked_in_reference_records(task, condition, record):
    episodes = json.loads(record.read_text())["episodes"]
    env = make(task, condition=condition, pixels=False)
    try:
        for e in episodes:
            _, info = env.reset(seed=e["seed"])
            assert _same_draws(json.loads(json.dumps(info["condition_params"])), e["condition_params"]), (
                f"{task} {condition} seed {e['seed']}: the draws differ from {record}")
    finally:
        env.close()
