"""Importing demos that record observations but no per-step simulator state (hand_dapg human door)."""
from pathlib import Path

import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos.experts import make_expert
from rrl_bench.demos.generate import rollout
from rrl_bench.demos.pickle_import import import_pickle
from rrl_bench.demos.rebuild import RawEpisode, rebuild

HUMAN_DOOR = Path(__file__).resolve().parents[3] / "shared" / "third_party" / "hand_dapg" / "door-v0_demos.pickle"
TOLERANCE = 0.01  # largest gap between our observation and the recorded one (metres / radians)


def test_states_solved_from_observations_reproduce_a_known_episode():
    env = rrl_bench.make("adroit/door", pixels=False)
    ep = rollout(env, make_expert("adroit/door", 0), seed=5)
    initial = {k: v[0] for k, v in ep.sim_states.items() if k != "obs"}
    initial["qpos"] = initial["qpos"] + 0.05  # wrong on purpose: only door_body_pos may be used
    got = rebuild(env, RawEpisode("ep", ep.actions, ep.states[:-1], initial=initial))
    assert got.info["import_mode"] == "observed"
    assert got.info["obs_max_abs_diff"] < 1e-6
    np.testing.assert_allclose(got.sim_states["qpos"][:-1], ep.sim_states["qpos"][:-1], atol=1e-6)
    assert int(got.success.sum()) == pytest.approx(int(ep.success.sum()), abs=2)


@pytest.mark.skipif(not HUMAN_DOOR.is_file(), reason="the hand_dapg human door demos are not in ../shared")
def test_human_door_demos_are_restored_by_state(tmp_path):
    from rrl_bench.demos.safe_pickle import safe_load_file

    (tmp_path / "door-v0_demos.pickle").write_bytes(HUMAN_DOOR.read_bytes())
    ds = import_pickle(tmp_path / "door-v0_demos.pickle")
    raw = safe_load_file(HUMAN_DOOR)
    assert len(ds) == 25 and all(ep.info["import_mode"] == "observed" for ep in ds.episodes)
    assert max(ep.info["obs_max_abs_diff"] for ep in ds.episodes) < TOLERANCE
    # success is the recording's: the door hinge past the task's 1.35 rad on more than 25 steps
    recorded = [int((p["observations"][1:, 28] >= 1.35).sum()) > 25 for p in raw]
    assert [ep.solved(25) for ep in ds.episodes] == recorded
