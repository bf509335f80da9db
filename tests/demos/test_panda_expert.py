"""The scripted robosuite expert: solves a short episode, and decides from the state alone."""
import numpy as np

from rrl_bench.demos.experts import make_expert
from rrl_bench.tasks import make


def test_lift_expert_solves_a_short_episode():
    env = make("robosuite/lift", pixels=False, horizon=40)
    env.reset(seed=5)
    expert = make_expert("robosuite/lift", 0)
    expert.reset(env)
    solved = False
    for _ in range(env.horizon):
        *_, info = env.step(expert.act(env))
        solved |= info["success"]
    assert solved


def test_lift_expert_is_a_function_of_the_state():
    """Restored into another env with a fresh expert and no history, it acts the same."""
    env, other = make("robosuite/lift", pixels=False), make("robosuite/lift", pixels=False)
    env.reset(seed=2)
    other.reset(seed=8)
    expert = make_expert("robosuite/lift", 0)
    expert.reset(env)
    for t in range(30):
        a = expert.act(env)
        if t % 6 == 5:  # reaching, descending, closing, lifting
            other.sim.set_sim_state(env.sim.get_sim_state())
            fresh = make_expert("robosuite/lift", 1)
            fresh.reset(other)
            np.testing.assert_array_equal(fresh.act(other), a)
        env.step(a)
