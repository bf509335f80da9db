"""Shared helpers for the demos tests."""
import numpy as np
from rrl_bench.demos.format import DemoSet, make_episode


class RandomExpert:
    """Uniform random actions from a seeded stream: exercises recording without a real expert."""

    name, version = "test.random", "0"

    def __init__(self, seed=0):
        self.rng = np.random.default_rng(seed)

    def reset(self, env):
        pass

    def act(self, env):
        return self.rng.uniform(env.action_space.low, env.action_space.high)


def synthetic_episode(T=5, S=3, P=2, A=2, seed=7):
    rng = np.random.default_rng(seed)
    return make_episode(rng.normal(size=(T + 1, S)), rng.normal(size=(T + 1, P)), rng.uniform(-1, 1, (T, A)),
                        rng.normal(size=T), rng.random(T) > 0.5,
                        {"qpos": rng.normal(size=(T + 1, 4)), "body_pos": rng.normal(size=(T + 1, 3, 3))},
                        seed=seed, info={"note": "synthetic"})


def synthetic_set():
    eps = (synthetic_episode(5, seed=1), synthetic_episode(8, seed=2))
    return DemoSet("mjrl/reacher", 150, {"kind": "expert", "name": "test", "version": "0"}, eps, {"k": 1})
