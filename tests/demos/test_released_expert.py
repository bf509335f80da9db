"""The released DAPG policies as the Adroit experts, and their demo sets."""
import numpy as np

import rrl_bench
from rrl_bench.demos.experts import make_expert
from rrl_bench.demos.generate import get_demos, rollout
from rrl_bench.demos.replay import render_demos


def test_released_policy_solves_door():
    env = rrl_bench.make("adroit/door", pixels=False)
    expert = make_expert("adroit/door", 0)
    assert expert.name.startswith("hand_dapg/door-v0") and expert.version.startswith("npz-")
    ep = rollout(env, expert, seed=3)
    assert ep.solved(env.task.success_steps)
    assert np.abs(ep.actions).max() <= 1.0  # clipped to the action space


def test_a_released_policy_set_replays_to_pixels(tmp_path):
    ds = get_demos("adroit/hammer", 1, 0, cache_dir=tmp_path)
    assert ds.provenance()["kind"] == "expert" and ds.provenance()["name"].startswith("hand_dapg/hammer")
    batches = list(render_demos(ds, image_size=32, shadow_size=0, max_steps=3))
    frames = np.concatenate([b.frames for b in batches])
    assert frames.shape[0] == 4 and frames.dtype == np.uint8 and frames.std() > 0
