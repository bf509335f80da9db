"""The demo sets under demos/ (the paper's 25 per task) that runs and CI use instead of running experts."""
import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos import generate as gen
from rrl_bench.demos.format import load_demos
from rrl_bench.demos.generate import CHECKED_IN_DIR, DATASETS, GenerateConfig, cache_filename, get_demos
from rrl_bench.tasks import get_task

RECORDED = {name for sets in DATASETS.values() for name in sets.values()}
SETS = sorted(p for p in CHECKED_IN_DIR.glob("*.h5") if p.name not in RECORDED)
REGENERATE = "regenerate with: python -m rrl_bench.demos.reference_sets ../shared/third_party/hand_dapg"


def test_every_task_with_an_expert_has_a_25_demo_set():
    sets = {load_demos(p).task_id: load_demos(p) for p in SETS}
    assert set(sets) == {"adroit/door", "adroit/hammer", "adroit/pen", "adroit/relocate", "mjrl/peg-insertion", "mjrl/reacher",
                         "robosuite/lift", "robosuite/stack", "robosuite/door", "robosuite/pick-place-can"}
    assert all(len(ds) == 25 for ds in sets.values())
    assert all(sets[t].source["name"].startswith("hand_dapg/")
               for t in ("adroit/door", "adroit/hammer", "adroit/pen", "adroit/relocate"))


def test_a_smaller_set_is_the_first_episodes_of_the_checked_in_one(tmp_path, monkeypatch):
    monkeypatch.setattr(gen, "generate_demos", lambda *a, **k: pytest.fail("generated instead of reusing"))
    full = get_demos("adroit/hammer", 25, 0, cache_dir=tmp_path)
    small = get_demos("adroit/hammer", 3, 0, cache_dir=tmp_path)
    assert len(small) == 3 and small.path == full.path
    np.testing.assert_array_equal(small.episodes[2].actions, full.episodes[2].actions)


def test_door_defaults_to_the_released_policys_demos(tmp_path, monkeypatch):
    monkeypatch.setattr(gen, "generate_demos", lambda *a, **k: pytest.fail("generated instead of the checked-in set"))
    ds = get_demos("adroit/door", 25, 0, cache_dir=tmp_path)
    assert ds.path.parent == CHECKED_IN_DIR and ds.path.name == cache_filename(GenerateConfig("adroit/door", 25, 0))
    assert ds.source["name"] == "hand_dapg/door-v0 (released DAPG policy, mean action)"
    assert ds.source["version"].startswith("npz-")  # the converted weights it ran (their licence beside them)
    assert all(ep.solved(get_task("adroit/door").success_steps) for ep in ds.episodes)


def test_the_human_door_demos_are_the_named_set_human_with_their_attribution(tmp_path):
    ds = get_demos("adroit/door", 5, 0, cache_dir=tmp_path, source="human")
    assert len(ds) == 5 and ds.path.name == DATASETS["adroit/door"]["human"]
    assert ds.source["licence"] == "Apache-2.0" and ds.source["source_commit"].startswith("9a1de23")
    assert ds.provenance()["kind"] == "human" and len(ds.provenance()["sha256"]) == 64
    assert all(ep.info["import_mode"] == "observed" and ep.info["obs_max_abs_diff"] < 0.01 for ep in ds.episodes)


@pytest.mark.parametrize("path", SETS, ids=[p.name for p in SETS])
def test_checked_in_set_is_current_solved_and_restorable(path, tmp_path, monkeypatch):
    ds = load_demos(path)
    m = ds.metadata
    # the name is the cache key of what get_demos would generate today: stale sets are caught here
    assert path.name == cache_filename(GenerateConfig(ds.task_id, m["n"], m["seed"])), \
        REGENERATE.format(t=ds.task_id, n=m["n"], s=m["seed"])
    monkeypatch.setattr(gen, "generate_demos", lambda *a, **k: pytest.fail("checked-in set not found by get_demos"))
    assert get_demos(ds.task_id, m["n"], m["seed"], cache_dir=tmp_path, source="expert").path == path
    assert all(ep.solved(get_task(ds.task_id).success_steps) for ep in ds.episodes)
    env = rrl_bench.make(ds.task_id, pixels=False)
    env.reset(seed=0)
    ep = ds.episodes[0]
    for t in range(0, ep.length + 1, 7):
        env.sim.set_sim_state(ep.sim_state(t))
        # to float32 rounding: robosuite's state vector can differ in its last bits between CPUs
        np.testing.assert_allclose(env.sim.state(), ep.states[t], rtol=1e-6, atol=1e-6)
