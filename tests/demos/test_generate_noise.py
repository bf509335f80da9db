"""DART-style action noise in demo generation: executed states change, labels stay the expert's."""
import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos import generate as gen
from rrl_bench.demos.experts import make_expert
from rrl_bench.demos.generate import (DEFAULT_NOISE, NO_NOISE, ActionNoise, GenerateConfig, cache_filename,
                                      rollout)

NOISE = ActionNoise(0.2, 0.9)


def relabel(task_id: str, ep, expert_seed: int = 0) -> np.ndarray:
    """The expert's actions along a recorded trajectory: restore state t, ask the expert.

    The expert is stepped through the states in order, so a stateful (stage) expert goes
    through the same internal history as during generation.
    """
    env = rrl_bench.make(task_id, pixels=False)
    env.reset(seed=ep.seed)
    expert = make_expert(task_id, expert_seed)
    env.sim.set_sim_state(ep.sim_state(0))
    expert.reset(env)
    labels = []
    for t in range(ep.length):
        env.sim.set_sim_state(ep.sim_state(t))
        labels.append(np.asarray(expert.act(env), dtype=np.float32))
    return np.stack(labels)


@pytest.mark.parametrize("task_id", ["mjrl/reacher", "adroit/door"])
def test_noise_moves_the_states_but_labels_are_the_clean_expert_actions(task_id):
    env = rrl_bench.make(task_id, pixels=False)
    clean = rollout(env, make_expert(task_id, 0), seed=5)
    noisy = rollout(env, make_expert(task_id, 0), seed=5, noise=NOISE, noise_seed=11)
    np.testing.assert_array_equal(noisy.states[0], clean.states[0])  # same reset
    assert np.abs(noisy.states - clean.states).max() > 1e-2  # the executed trajectory differs
    # every label is what the (stateful) expert outputs at the recorded state
    np.testing.assert_array_equal(noisy.actions, relabel(task_id, noisy))
    np.testing.assert_array_equal(clean.actions, relabel(task_id, clean))
    # and the labels did not produce the states: replaying them drifts off the recorded states
    env.reset(seed=noisy.seed)
    for a in noisy.actions:
        obs, *_ = env.step(a)
    assert not np.allclose(obs["state"], noisy.states[-1])


def test_cache_key_includes_the_noise_and_clean_keys_are_unchanged():
    names = {cache_filename(GenerateConfig("mjrl/reacher", 3, 0, noise=n))
             for n in (NO_NOISE, ActionNoise(0.1, 0.9), ActionNoise(0.2, 0.9), ActionNoise(0.1, 0.5))}
    assert len(names) == 4
    # a clean set keeps the key it had before noise existed (the checked-in reacher set)
    assert cache_filename(GenerateConfig("mjrl/reacher", 3, 0, noise=NO_NOISE)) == \
        "mjrl_reacher-n3-s0-f553b40caad22338.h5"
    for task in ("mjrl/reacher", "adroit/door", "adroit/pen"):
        assert GenerateConfig(task, 1).noise == DEFAULT_NOISE.get(task, NO_NOISE)
    with pytest.raises(ValueError):
        ActionNoise(0.1, 1.0)


def test_noisy_generation_is_deterministic_and_records_the_noise():
    cfg = GenerateConfig("mjrl/reacher", 2, seed=0, noise=NOISE)
    a, b = gen.generate_demos(cfg), gen.generate_demos(cfg)
    for x, y in zip(a.episodes, b.episodes):
        np.testing.assert_array_equal(x.states, y.states)
        np.testing.assert_array_equal(x.actions, y.actions)
    assert a.episodes[0].info["noise_seed"] != a.episodes[1].info["noise_seed"]
    assert a.source["noise"] == a.metadata["action_noise"] == NOISE.as_dict()
    clean = gen.generate_demos(GenerateConfig("mjrl/reacher", 1, seed=0, noise=NO_NOISE))
    assert "noise" not in clean.source and clean.metadata["action_noise"] is None
    assert "noise_seed" not in clean.episodes[0].info


def test_noise_process_is_stationary_and_correlated():
    draws = np.stack([n for n, _ in zip(ActionNoise(0.3, 0.9).process(np.random.default_rng(0), 2000), range(2000))])
    assert abs(draws.std() - 0.3) < 0.03
    lag1 = np.mean([np.corrcoef(draws[:-1, i], draws[1:, i])[0, 1] for i in range(draws.shape[1])])
    assert abs(lag1 - 0.9) < 0.03
