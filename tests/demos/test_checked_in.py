"""The small demo sets under demos/ that CI uses instead of running experts."""
import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos import generate as gen
from rrl_bench.demos.format import load_demos
from rrl_bench.demos.generate import CHECKED_IN_DIR, GenerateConfig, cache_filename, get_demos
from rrl_bench.tasks import get_task

SETS = sorted(CHECKED_IN_DIR.glob("*.h5"))
REGENERATE = "regenerate with: rrl-bench demos generate --task {t} --n {n} --seed {s} --cache-dir demos"


def test_every_task_with_a_working_expert_has_a_set():
    tasks = {load_demos(p).task_id for p in SETS}
    assert {"mjrl/peg-insertion", "mjrl/reacher"} <= tasks


@pytest.mark.parametrize("path", SETS, ids=[p.name for p in SETS])
def test_checked_in_set_is_current_solved_and_restorable(path, tmp_path, monkeypatch):
    ds = load_demos(path)
    m = ds.metadata
    # the name is the cache key of what get_demos would generate today: stale sets are caught here
    assert path.name == cache_filename(GenerateConfig(ds.task_id, m["n"], m["seed"])), \
        REGENERATE.format(t=ds.task_id, n=m["n"], s=m["seed"])
    monkeypatch.setattr(gen, "generate_demos", lambda *a, **k: pytest.fail("checked-in set not found by get_demos"))
    assert get_demos(ds.task_id, m["n"], m["seed"], cache_dir=tmp_path).path == path
    assert all(ep.solved(get_task(ds.task_id).success_steps) for ep in ds.episodes)
    env = rrl_bench.make(ds.task_id, pixels=False)
    env.reset(seed=0)
    ep = ds.episodes[0]
    for t in range(0, ep.length + 1, 7):
        env.sim.set_sim_state(ep.sim_state(t))
        np.testing.assert_array_equal(env.sim.state(), ep.states[t])
