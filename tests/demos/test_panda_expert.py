"""The scripted robosuite experts: solve a short episode, and decide from the state alone."""
import numpy as np
import pytest

from rrl_bench.demos.experts import make_expert
from rrl_bench.envs.factory import make

# (task, short horizon that still solves, steps checked for Markov, check every k steps)
CASES = {"robosuite/lift": (40, 30, 6),  # reaching, descending, closing, lifting
         "robosuite/door": (100, 100, 10),  # reaching, moving in, closing, turning, pulling
         "robosuite/pick-place-can": (140, 100, 10)}  # reaching, grasping, lifting, carrying, placing


@pytest.mark.parametrize("task_id", CASES)
def test_expert_solves_a_short_episode(task_id):
    env = make(task_id, pixels=False, horizon=CASES[task_id][0])
    env.reset(seed=5)
    expert = make_expert(task_id, 0)
    expert.reset(env)
    solved = False
    for _ in range(env.horizon):
        *_, info = env.step(expert.act(env))
        solved |= info["success"]
    assert solved


@pytest.mark.parametrize("task_id", CASES)
def test_expert_is_a_function_of_the_state(task_id):
    """Restored into another env with a fresh expert and no history, it acts the same."""
    _, steps, every = CASES[task_id]
    env, other = make(task_id, pixels=False), make(task_id, pixels=False)
    env.reset(seed=2)
    other.reset(seed=8)
    expert = make_expert(task_id, 0)
    expert.reset(env)
    for t in range(steps):
        a = expert.act(env)
        if t % every == every - 1:
            other.sim.set_sim_state(env.sim.get_sim_state())
            fresh = make_expert(task_id, 1)
            fresh.reset(other)
            np.testing.assert_array_equal(fresh.act(other), a)
        env.step(a)
