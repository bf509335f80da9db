"""Lockstep sampler: N envs step together; one batched encode and one policy call per step.

Envs live in worker processes (or in-process with workers=0). Every step, each worker
steps and renders its envs once; the driver stacks all observations, encodes all frames
in one call, drops the frames and feeds the policy one batch. Reset seeds and action
noise come from streams named by (seed, iteration, trajectory index), so the result
depends on the seed and the number of envs, not on timing.
"""
from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass, field

import numpy as np

from rrl_bench import seeding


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


def _make_envs(make_kwargs: dict, n: int):
    from rrl_bench.tasks import make

    return [make(**make_kwargs) for _ in range(n)]


def _worker(conn, make_kwargs: dict, n: int) -> None:
    import torch

    torch.set_num_threads(1)
    envs = _make_envs(make_kwargs, n)
    while True:
        cmd, payload = conn.recv()
        if cmd == "reset":
            conn.send([env.reset(seed=s)[0] for env, s in zip(envs, payload)])
        elif cmd == "step":
            conn.send([_step(env, a) for env, a in zip(envs, payload)])
        elif cmd == "seconds":
            conn.send([dict(env.seconds) for env in envs])
        elif cmd == "close":
            for env in envs:
                env.close()
            conn.close()
            return


def _step(env, action):
    obs, reward, terminated, truncated, info = env.step(action)
    return obs, reward, terminated, truncated, info["success"]


class LockstepSampler:
    def __init__(self, make_kwargs: dict, n_envs: int, workers: int = 0):
        self.n_envs, self.workers = int(n_envs), int(workers)
        self.times = PhaseTimes()
        if self.workers <= 0:
            self.envs = _make_envs(make_kwargs, self.n_envs)
            self.conns, self.procs = [], []
            return
        ctx = mp.get_context("spawn")
        split = np.array_split(np.arange(self.n_envs), self.workers)
        self.slices = [slice(int(s[0]), int(s[-1]) + 1) for s in split if len(s)]
        self.conns, self.procs = [], []
        for sl in self.slices:
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child, make_kwargs, sl.stop - sl.start), daemon=True)
            proc.start()
            self.conns.append(parent)
            self.procs.append(proc)
        self.envs = []

    # -- the two operations every step needs --------------------------------------------
    def _reset(self, seeds: list[int]) -> list[dict]:
        if not self.conns:
            return [env.reset(seed=s)[0] for env, s in zip(self.envs, seeds)]
        for conn, sl in zip(self.conns, self.slices):
            conn.send(("reset", seeds[sl]))
        return [o for conn in self.conns for o in conn.recv()]

    def _step(self, actions: np.ndarray) -> list[tuple]:
        if not self.conns:
            return [_step(env, a) for env, a in zip(self.envs, actions)]
        for conn, sl in zip(self.conns, self.slices):  # all workers step and render at once
            conn.send(("step", actions[sl]))
        return [r for conn in self.conns for r in conn.recv()]

    def _env_seconds(self) -> list[dict]:
        if not self.conns:
            return [dict(env.seconds) for env in self.envs]
        for conn in self.conns:
            conn.send(("seconds", None))
        return [s for conn in self.conns for s in conn.recv()]

    # -- sampling ------------------------------------------------------------------------
    def sample(self, n_paths: int, policy, pipeline, seed: int, iteration: int, deterministic: bool = False
               ) -> list[Path]:
        """n_paths full episodes; policy(obs_batch, rngs or None) -> actions."""
        before, encode_before = self._env_seconds(), pipeline.encode_seconds
        paths: list[Path] = []
        for start in range(0, n_paths, self.n_envs):
            idx = list(range(start, min(start + self.n_envs, n_paths)))
            seeds = [seeding.episode_seed(seed, i, f"train-reset-{iteration}") for i in idx]
            seeds += seeds[-1:] * (self.n_envs - len(idx))  # idle slots replay the last episode; dropped below
            rngs = None if deterministic else [seeding.rng(seed, "action-noise", iteration, i) for i in idx]
            obs_list = self._reset(seeds)
            rows = {k: [] for k in ("obs", "actions", "rewards", "goals")}
            done = False
            while not done:
                x = pipeline(_stack(obs_list))
                t0 = time.perf_counter()
                actions = policy(x, rngs, len(idx))
                self.times.policy += time.perf_counter() - t0
                full = np.concatenate([actions, np.repeat(actions[-1:], self.n_envs - len(idx), 0)])
                results = self._step(full)
                obs_list = [r[0] for r in results]
                rows["obs"].append(x[:len(idx)])
                rows["actions"].append(actions)
                rows["rewards"].append([r[1] for r in results[:len(idx)]])
                rows["goals"].append([r[4] for r in results[:len(idx)]])
                done = results[0][2] or results[0][3]  # same horizon everywhere: all end together
            stacked = {k: np.stack(v, axis=1) for k, v in rows.items()}  # (n, T, ...)
            for j in range(len(idx)):
                paths.append(Path(stacked["obs"][j], stacked["actions"][j].astype(np.float32),
                                  stacked["rewards"][j].astype(np.float64), stacked["goals"][j].astype(bool),
                                  bool(results[j][2])))
        after = self._env_seconds()
        self.times.simulate += sum(a["simulate"] - b["simulate"] for a, b in zip(after, before))
        self.times.render += sum(a["render"] - b["render"] for a, b in zip(after, before))
        self.times.encode += pipeline.encode_seconds - encode_before
        return paths

    def close(self) -> None:
        for conn in self.conns:
            conn.send(("close", None))
        for proc in self.procs:
            proc.join(timeout=10)
        for env in self.envs:
            env.close()


def _stack(obs_list: list[dict]) -> dict[str, np.ndarray]:
    return {k: np.stack([o[k] for o in obs_list]) for k in obs_list[0]}
