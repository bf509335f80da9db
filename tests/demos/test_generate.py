import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos import experts
from rrl_bench.demos import generate as gen
from rrl_bench.demos.experts import ExpertUnavailableError
from rrl_bench.demos.generate import ExpertError, GenerateConfig, cache_filename, get_demos
from rrl_bench.tasks import get_task

from demo_helpers import RandomExpert


@pytest.mark.parametrize("task_id", ["mjrl/reacher", "mjrl/peg-insertion"])
def test_metaworld_expert_demos_succeed(tmp_path, task_id):
    ds = get_demos(task_id, 2, seed=1, cache_dir=tmp_path)  # seed 0 is checked in
    task = get_task(task_id)
    assert len(ds) == 2 and ds.source["kind"] == "expert" and "metaworld.policies" in ds.source["name"]
    assert all(ep.solved(task.success_steps) for ep in ds.episodes)
    assert all(ep.length == task.horizon and ep.states.shape[0] == task.horizon + 1 for ep in ds.episodes)
    assert len({ep.seed for ep in ds.episodes}) == 2
    m = ds.metadata
    assert m["kept"] == 2 and m["attempts"] >= 2 and m["expert_success_rate"] == 2 / m["attempts"]
    assert m["seconds_per_episode"] > 0 and ds.path.parent == tmp_path


def test_generated_episode_replays_its_own_rollout():
    """The recorded actions, restarted from the reset seed, reproduce the recorded states."""
    ds = gen.generate_demos(GenerateConfig("mjrl/reacher", 1, seed=3))
    ep = ds.episodes[0]
    env = rrl_bench.make("mjrl/reacher", pixels=False)
    obs, _ = env.reset(seed=ep.seed)
    np.testing.assert_array_equal(obs["state"], ep.states[0])
    for t, a in enumerate(ep.actions):
        obs, r, *_ = env.step(a)
        assert r == ep.rewards[t]
    np.testing.assert_array_equal(obs["state"], ep.states[-1])


def test_cache_is_reused_and_keyed_by_content(tmp_path, monkeypatch):
    first = get_demos("mjrl/reacher", 1, seed=1, cache_dir=tmp_path)  # seed 0 is checked in

    def no_generation(*a, **k):
        raise AssertionError("regenerated a cached set")

    monkeypatch.setattr(gen, "generate_demos", no_generation)
    again = get_demos("mjrl/reacher", 1, seed=1, cache_dir=tmp_path)  # seed 0 is checked in
    assert again.path == first.path
    np.testing.assert_array_equal(again.episodes[0].actions, first.episodes[0].actions)
    names = {cache_filename(GenerateConfig("mjrl/reacher", n, s)) for n, s in [(1, 1), (2, 1), (1, 2)]}
    assert len(names) == 3 and first.path.name in names


def test_damaged_cache_entry_is_regenerated(tmp_path):
    first = get_demos("mjrl/reacher", 1, seed=1, cache_dir=tmp_path)  # seed 0 is checked in
    first.path.write_bytes(first.path.read_bytes()[:100])
    again = get_demos("mjrl/reacher", 1, seed=1, cache_dir=tmp_path)  # seed 0 is checked in
    np.testing.assert_array_equal(again.episodes[0].actions, first.episodes[0].actions)


def test_failing_expert_is_reported_with_its_success_rate(tmp_path, monkeypatch):
    monkeypatch.setattr(gen, "make_expert", lambda task_id, seed: RandomExpert(seed))
    with pytest.raises(ExpertError, match=r"solved 0 of 2 attempts \(0%\)"):
        gen.generate_demos(GenerateConfig("mjrl/peg-insertion", 1, max_attempts=2))


def test_expert_that_leaves_the_simulator_moved_is_caught(monkeypatch):
    class Sloppy(RandomExpert):
        def act(self, env):
            env.sim.step(np.zeros(env.action_space.shape))  # plans in place and forgets to restore
            return super().act(env)

    monkeypatch.setattr(gen, "make_expert", lambda task_id, seed: Sloppy(seed))
    with pytest.raises(ExpertError, match="changed the simulator state"):
        gen.generate_demos(GenerateConfig("mjrl/reacher", 1, max_attempts=1))


def test_dmc_and_bad_arguments_are_one_line_errors(tmp_path):
    with pytest.raises(ExpertUnavailableError, match="no DMC demonstrations") as e:
        get_demos("dmc/cheetah-run", 5, cache_dir=tmp_path)
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="n must be >= 1"):
        GenerateConfig("mjrl/reacher", 0)
    with pytest.raises(ValueError, match="unknown task"):
        GenerateConfig("adroit/nope", 1)


def test_missing_expert_module_is_a_one_line_not_available_error():
    factory = experts._lazy("rrl_bench.demos.experts.not_written_yet", "make")
    with pytest.raises(ExpertUnavailableError, match="expert for adroit/door not available") as e:
        factory("adroit/door", 0)
    assert "\n" not in str(e.value)


@pytest.mark.slow
def test_parallel_workers_give_the_same_set(tmp_path):
    one = gen.generate_demos(GenerateConfig("mjrl/peg-insertion", 3, seed=1))
    two = gen.generate_demos(GenerateConfig("mjrl/peg-insertion", 3, seed=1, workers=2))
    assert [e.seed for e in one.episodes] == [e.seed for e in two.episodes]
    for a, b in zip(one.episodes, two.episodes):
        np.testing.assert_array_equal(a.actions, b.actions)


def test_expert_without_name_or_version_gets_them_from_its_source(monkeypatch):
    import sys
    import types

    class Bare:
        def reset(self, env):
            pass

        def act(self, env):
            return np.zeros(4)

    monkeypatch.setitem(experts.EXPERTS, "mjrl/reacher", lambda task_id, seed: Bare())
    a, b = experts.make_expert("mjrl/reacher", 0), experts.make_expert("mjrl/reacher", 1)
    assert a.name.endswith("Bare") and a.version.startswith("src-") and a.version == b.version
    fake = types.ModuleType("fake_experts")

    def unfinished(task_id, seed):
        raise NotImplementedError("no hammer expert yet")

    fake.make = unfinished
    monkeypatch.setitem(sys.modules, "fake_experts", fake)
    with pytest.raises(ExpertUnavailableError, match="not available: no hammer expert yet"):
        experts._lazy("fake_experts", "make")("adroit/hammer", 0)
