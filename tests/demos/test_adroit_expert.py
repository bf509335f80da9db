"""The project's own Adroit experts: each succeeds on a seeded episode, and is deterministic."""
import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos.experts.adroit import make_adroit_expert, supported_tasks
from rrl_bench.demos.experts.bench_adroit import run_episode


@pytest.mark.parametrize("task_id,seed", [("adroit/door", 0), ("adroit/door", 2), ("adroit/relocate", 0), ("adroit/hammer", 0)])
def test_expert_solves_a_seeded_episode(task_id, seed):
    env = rrl_bench.make(task_id, pixels=False, reward="sparse")
    ok, goal_steps = run_episode(env, make_adroit_expert(task_id, seed), seed)
    assert ok, f"{task_id} seed {seed}: only {goal_steps} goal steps"


def _actions(env, task_id, seed, steps):
    env.reset(seed=seed)
    expert = make_adroit_expert(task_id, seed)
    expert.reset(env)
    out = []
    for _ in range(steps):
        a = expert.act(env)
        assert a.shape == env.action_space.shape and np.all(np.abs(a) <= 1.0)
        out.append(a)
        env.step(a)
    return np.array(out)


# The pen planner costs ~0.2 s a step, so its check is short; the scripted ones run far
# enough to pass through their grasp stages.
_DETERMINISM_STEPS = {"adroit/pen": 3}


@pytest.mark.parametrize("task_id", supported_tasks())
def test_expert_is_deterministic(task_id):
    steps = _DETERMINISM_STEPS.get(task_id, 120)
    env = rrl_bench.make(task_id, pixels=False, reward="sparse")
    first = _actions(env, task_id, 3, steps)
    again = _actions(env, task_id, 3, steps)  # same env object, reused: no hidden state may leak
    fresh = _actions(rrl_bench.make(task_id, pixels=False, reward="sparse"), task_id, 3, steps)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, fresh)
    assert np.ptp(first, axis=0).max() > 0.1  # it actually moves


def test_unknown_task_is_refused():
    with pytest.raises(NotImplementedError, match="no Adroit expert"):
        make_adroit_expert("adroit/unicycle", 0)


@pytest.mark.slow
def test_pen_planner_solves_a_seeded_episode():
    env = rrl_bench.make("adroit/pen", pixels=False, reward="sparse")
    ok, goal_steps = run_episode(env, make_adroit_expert("adroit/pen", 1), 1)
    assert ok, f"pen seed 1: only {goal_steps} goal steps"


@pytest.mark.slow
@pytest.mark.parametrize("task_id", ["adroit/door", "adroit/hammer", "adroit/relocate"])
def test_expert_meets_the_success_target(task_id):
    env = rrl_bench.make(task_id, pixels=False, reward="sparse")
    wins = sum(run_episode(env, make_adroit_expert(task_id, s), s)[0] for s in range(20))
    assert wins >= 16, f"{task_id}: {wins}/20"
