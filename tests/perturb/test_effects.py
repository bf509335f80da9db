"""Every visual condition changes pixels measurably at every severity; hard > easy."""
from __future__ import annotations

import numpy as np
import pytest

from rrl_bench.perturb import SEVERITIES
from rrl_bench.tasks import TASKS

from .conftest import VISUAL, Switch, build

SEEDS = (0, 1, 2)
FAMILY_TASKS = ("adroit/door", "mjrl/peg-insertion", "dmc/walker-walk")


_cache: dict = {}


def pixel_change(task_id, seeds=SEEDS, size=48):
    key = (task_id, seeds, size)
    if key not in _cache:
        _cache[key] = _pixel_change(task_id, seeds, size)
    return _cache[key]


def _pixel_change(task_id, seeds, size):
    env = build(task_id, size=size)
    ids = [f"{cid}@{sev}" for cid in VISUAL for sev in SEVERITIES]
    conds = Switch(env, ids)
    base = {s: conds.use("clean").reset(seed=s)[0]["pixels"].astype(np.int16) for s in seeds}
    out = {}
    for cid in VISUAL:
        for sev in SEVERITIES:
            e = conds.use(f"{cid}@{sev}")
            diffs = [np.abs(e.reset(seed=s)[0]["pixels"] - base[s]) for s in seeds]
            # (mean |change| over the episodes' images, the largest single change). Not every
            # episode must change: object-color on a saturated colour (relocate's pure blue
            # ball) can clip back to the same colour, as the paper's formula does.
            out[cid, sev] = (float(np.mean([d.mean() for d in diffs])), max(int(d.max()) for d in diffs))
    env.close()
    return out


def check(task_id, out):
    for cid in VISUAL:
        for sev in SEVERITIES:
            mean, largest = out[cid, sev]
            # the mean moves, and some pixel changes by at least 3 levels
            assert mean > 0.01 and largest >= 3, f"{task_id} {cid}@{sev}: no measurable change ({mean}, {largest})"


@pytest.mark.parametrize("task_id", FAMILY_TASKS)
def test_each_condition_changes_pixels_at_each_severity(task_id):
    check(task_id, pixel_change(task_id))


def test_hard_changes_more_than_easy_on_average():
    results = {t: pixel_change(t) for t in FAMILY_TASKS}
    for cid in VISUAL:
        easy = np.mean([results[t][cid, "easy"][0] for t in FAMILY_TASKS])
        hard = np.mean([results[t][cid, "hard"][0] for t in FAMILY_TASKS])
        assert hard > easy, f"{cid}: hard {hard:.3f} <= easy {easy:.3f}"


@pytest.mark.slow
@pytest.mark.parametrize("task_id", sorted(TASKS))
def test_all_tasks_every_severity(task_id):
    out = pixel_change(task_id, seeds=(0, 1, 2, 3), size=64)
    check(task_id, out)
    for cid in VISUAL:
        assert out[cid, "hard"][0] > out[cid, "easy"][0], f"{task_id} {cid}"
