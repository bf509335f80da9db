"""Uniform random actions: the plumbing baseline (trains nothing)."""
from __future__ import annotations

import numpy as np

from rrl_bench.util import seeding
from rrl_bench.core.context import RunContext
from rrl_bench.envs.factory import make


class RandomAgent:
    needs_pixels = False

    def __init__(self, low: np.ndarray, high: np.ndarray, seed: int):
        self.low, self.high, self.seed = low, high, seed
        self.rng = seeding.rng(seed, "random-policy")

    def episodes(self, episode_seeds: list[int]):
        """The act function for one batch of episodes. Its stream is tied to the episodes,
        so a resumed evaluation draws what a fresh one would."""
        rng = seeding.rng(self.seed, "random-policy", *episode_seeds)

        def act(obs: dict[str, np.ndarray]) -> np.ndarray:
            n = len(next(iter(obs.values())))
            return rng.uniform(self.low, self.high, size=(n, len(self.low))).astype(np.float32)
        return act

    def provenance(self) -> dict:
        return {"encoder": None, "weights": None}

    def export(self, path, meta: dict | None = None):
        """The kept policy of the random baseline: its seed and the action bounds."""
        import torch

        from rrl_bench.algos import artifact

        tensors = {"low": torch.as_tensor(self.low), "high": torch.as_tensor(self.high)}
        return artifact.write(path, tensors, {**(meta or {}), "family": "random", "seed": int(self.seed),
                                              "provenance": self.provenance()})


def train(ctx: RunContext) -> RandomAgent:
    env = make(ctx.task.id, pixels=False)
    low, high = env.action_space.low.copy(), env.action_space.high.copy()
    env.close()
    ctx.progress("train", 1, 1)
    return RandomAgent(low, high, ctx.spec.seed)


def from_artifact(tensors: dict, meta: dict, device: str = "cpu") -> RandomAgent:
    return RandomAgent(tensors["low"].numpy(), tensors["high"].numpy(), int(meta["seed"]))
