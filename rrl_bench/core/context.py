"""What a trainer hands back, and what it is handed.

An Agent maps a batch of observation dicts to a batch of deterministic actions; the
evaluator steps several envs in lockstep and calls the act function once per step for all
of them. An agent whose actions depend on more than the current input (the SAC family's
frame stacks, a seeded random stream) offers `episodes(seeds)` instead of `act`: a fresh act
function per batch of episodes, so batches may interleave (the overlapped sampler layout).
"""
from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from rrl_bench.core.methods import MethodSpec
from rrl_bench.envs.lockstep import LAYOUT_ENV, Layout, choose_layout
from rrl_bench.core.profiles import Profile
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import atomic_write_text
from rrl_bench.tasks.spec import TaskSpec


class Agent(Protocol):
    needs_pixels: bool

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """obs: each key stacked over envs (axis 0). Returns (n_envs, action_dim), deterministic.
        (Or `episodes(seeds) -> act`, for agents with per-episode state: see above.)"""

    def provenance(self) -> dict:
        """Encoder weights identity and anything else a result must record."""


ProgressFn = Callable[[str, int, int], None]  # (phase, done, total)


@dataclass
class RunContext:
    spec: RunSpec
    method: MethodSpec
    task: TaskSpec
    profile: Profile
    run_dir: Path
    device: str = "cpu"
    progress: ProgressFn = field(default=lambda phase, done, total: None)
    # CPU threads this run may use: the executor's per-run share (None: the run was not given
    # one; each trainer then keeps its own default)
    threads: int | None = None
    # the Fixed RAD Encoder's source run, as the run layer resolved it (None: derive it from spec)
    rad_source: RunSpec | None = None
    # a user's sampler layout (RRL_BENCH_SAMPLER, read where runs start); None: chosen per run
    sampler: str | None = None

    def layout(self, pixels: bool, **work) -> Layout:
        """Where this run's envs live (envs.lockstep.choose_layout on the run's core share)."""
        return choose_layout(pixels=pixels, cores=self.threads, override=self.sampler, **work)

    def env_kwargs(self, pixels: bool, condition: str | None = None) -> dict:
        """Keyword arguments of rrl_bench.envs.factory.make for this run's envs (default: the
        training condition, with the method's reward)."""
        return env_kwargs(self.task, self.profile, condition or self.method.train_condition, pixels,
                          reward=self.method.reward)

    @property
    def store(self) -> RunStore:
        """The run store, for the inputs runs share (store.demos_dir, store.vae_dir)."""
        return RunStore.of_run_dir(self.run_dir)

    @property
    def train_dir(self) -> Path:
        path = self.run_dir / "train"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def write_curve(self, rows: list[dict]) -> None:
        """Rewrite the learning curve atomically (rows are small: one per iteration)."""
        if not rows:
            return
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_text(self.train_dir / "curve.csv", buf.getvalue())

    def read_curve(self) -> list[dict]:
        path = self.train_dir / "curve.csv"
        if not path.exists():
            return []
        with open(path, newline="") as f:
            return list(csv.DictReader(f))


def env_kwargs(task: TaskSpec, profile: Profile, condition: str, pixels: bool, reward: str | None = None) -> dict:
    """make() keyword arguments for a task at a profile's render settings and horizon; without a
    reward, the task's default one (what evaluation uses)."""
    kwargs = dict(task_id=task.id, condition=condition, image_size=profile.image_size, pixels=pixels)
    if reward is not None:
        kwargs["reward"] = reward
    return {**kwargs, "shadow_size": profile.shadow_size, "horizon": profile.horizon(task.horizon)}


def sampler_from_env() -> str | None:
    """RRL_BENCH_SAMPLER, read once where runs start, like RRL_BENCH_THREADS."""
    return os.environ.get(LAYOUT_ENV, "").strip() or None


def threads_from_env() -> int | None:
    """RRL_BENCH_THREADS, read once where a run starts (executors): a user's
    `RRL_BENCH_THREADS=1 rrl-bench run ...` keeps working. None when unset or empty."""
    text = os.environ.get("RRL_BENCH_THREADS", "").strip()
    return int(text) or None if text else None


def cpu_threads(threads: int | None = None) -> int:
    """The run's thread share, else every core."""
    return threads or max(1, (os.cpu_count() or 1))
