"""Lockstep sampler: N envs step together; one batched encode and one policy call per step.

Envs live in the driver or in worker processes (`rrl_bench.envs.lockstep`). Every step, each
env steps and renders once; the driver stacks all observations, encodes all frames in
one call, drops the frames and feeds the policy one batch. Reset seeds and action noise
come from streams named by (seed, iteration, trajectory index), so the result depends on
the seed and the number of envs, not on timing or on the layout.

Layouts (envs.lockstep): `simple` runs the chunks of N trajectories one after another;
`overlapped` keeps two groups of N envs in the workers and renders one group while the
driver encodes the other's frames. Each chunk is the same coroutine with the same batch
in both, so the paths are identical.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from rrl_bench.util import seeding
from rrl_bench.envs.lockstep import EnvWorkerError, Layout, pool_for, run_chunks  # noqa: F401 (EnvWorkerError: API)


@dataclass
class Path:
    obs: np.ndarray  # (T, obs_dim) policy inputs
    actions: np.ndarray  # (T, act_dim)
    rewards: np.ndarray  # (T,)
    goals: np.ndarray  # (T,) bool, the task's per-step goal flag
    terminated: bool = False


@dataclass
class PhaseTimes:
    simulate: float = 0.0
    render: float = 0.0
    encode: float = 0.0
    policy: float = 0.0

    def as_dict(self) -> dict:
        return {"simulate_s": self.simulate, "render_s": self.render, "encode_s": self.encode, "policy_s": self.policy}


class LockstepSampler:
    """n_envs envs per group. layout: an envs.lockstep.Layout; without one, the simple layout with
    `workers` worker processes (0: envs in the driver), as before layouts existed."""

    def __init__(self, make_kwargs: dict, n_envs: int, workers: int = 0, layout: Layout | None = None):
        self.layout = layout or Layout("simple", int(workers))
        self.n_envs, self.workers = int(n_envs), self.layout.workers
        self.times = PhaseTimes()
        self.pool = pool_for(self.layout, make_kwargs, self.n_envs)

    def describe(self) -> dict:
        return self.layout.describe(self.n_envs)

    # -- sampling ------------------------------------------------------------------------
    def sample(self, n_paths: int, policy, pipeline, seed: int, iteration: int, deterministic: bool = False
               ) -> list[Path]:
        """n_paths full episodes; policy(obs_batch, rngs or None, n) -> actions."""
        before, encode_before = self.pool.seconds(), pipeline.encode_seconds
        chunks = (self._chunk(list(range(start, min(start + self.n_envs, n_paths))), policy, pipeline, seed,
                              iteration, deterministic) for start in range(0, n_paths, self.n_envs))
        paths = [p for chunk in run_chunks(self.pool, chunks) for p in chunk]
        after = self.pool.seconds()
        self.times.simulate += sum(a["simulate"] - b["simulate"] for a, b in zip(after, before))
        self.times.render += sum(a["render"] - b["render"] for a, b in zip(after, before))
        self.times.encode += pipeline.encode_seconds - encode_before
        return paths

    def _chunk(self, idx: list[int], policy, pipeline, seed: int, iteration: int, deterministic: bool):
        """Trajectories `idx`, started together on one group of envs (a coroutine: see envs.lockstep.run_chunks)."""
        seeds = [seeding.episode_seed(seed, i, f"train-reset-{iteration}") for i in idx]
        seeds += seeds[-1:] * (self.n_envs - len(idx))  # idle slots replay the last episode; dropped below
        rngs = None if deterministic else [seeding.rng(seed, "action-noise", iteration, i) for i in idx]
        obs_list = [o for o, _ in (yield ("reset", seeds))]
        rows = {k: [] for k in ("obs", "actions", "rewards", "goals")}
        done = False
        while not done:
            x = pipeline(_stack(obs_list))
            t0 = time.perf_counter()
            actions = policy(x, rngs, len(idx))
            self.times.policy += time.perf_counter() - t0
            full = np.concatenate([actions, np.repeat(actions[-1:], self.n_envs - len(idx), 0)])
            results = yield ("step", full)
            obs_list = [r[0] for r in results]
            rows["obs"].append(x[:len(idx)])
            rows["actions"].append(actions)
            rows["rewards"].append([r[1] for r in results[:len(idx)]])
            rows["goals"].append([r[4] for r in results[:len(idx)]])
            done = results[0][2] or results[0][3]  # same horizon everywhere: all end together
        stacked = {k: np.stack(v, axis=1) for k, v in rows.items()}  # (n, T, ...)
        return [Path(stacked["obs"][j], stacked["actions"][j].astype(np.float32),
                     stacked["rewards"][j].astype(np.float64), stacked["goals"][j].astype(bool),
                     bool(results[j][2])) for j in range(len(idx))]

    def close(self) -> None:
        self.pool.close()


def _stack(obs_list: list[dict]) -> dict[str, np.ndarray]:
    return {k: np.stack([o[k] for o in obs_list]) for k in obs_list[0]}
