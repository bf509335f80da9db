"""Generate demonstrations with the project's experts, cached by content hash.

    get_demos(task_id, n, seed, cache_dir) -> DemoSet

runs episode attempts i = 0, 1, 2, ... (reset seed `episode_seed(seed, i, "demo")`, a
fresh expert seeded `episode_seed(seed, i, "expert")`) for the full task horizon and keeps
the first n that solve the task by its metric (goal steps > success_steps). Each attempt
depends only on (task, seed, i), so results do not depend on the number of workers.
The file name carries a hash of everything that determines the content (task, backend,
n, seed, expert name and version, format and library versions); an existing file with
that name is reused, in `cache_dir` or in the repository's checked-in `demos/` folder.
"""
from __future__ import annotations

import hashlib
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

import rrl_bench
from rrl_bench import seeding
from rrl_bench.demos.experts import make_expert
from rrl_bench.demos.format import FORMAT_VERSION, DemoFormatError, DemoSet, load_demos, make_episode, save_demos
from rrl_bench.tasks import get_task

GENERATOR_VERSION = 1  # bump when the rollout loop changes what is recorded
CHECKED_IN_DIR = Path(__file__).resolve().parents[2] / "demos"


class ExpertError(ValueError):
    """The expert misbehaved or could not produce enough successful episodes."""


@dataclass(frozen=True)
class GenerateConfig:
    task_id: str
    n: int
    seed: int = 0
    max_attempts: int | None = None  # default 4n + 10
    workers: int = 1

    def __post_init__(self):
        get_task(self.task_id)  # unknown ids fail here with the registry's message
        if self.n < 1:
            raise ValueError(f"n must be >= 1, got {self.n}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.max_attempts is not None and self.max_attempts < self.n:
            raise ValueError(f"max_attempts ({self.max_attempts}) must be >= n ({self.n})")

    @property
    def attempts(self) -> int:
        return self.max_attempts or 4 * self.n + 10


def default_cache_dir() -> Path:
    return Path(os.environ.get("RRL_BENCH_CACHE", "~/.cache/rrl-bench")).expanduser() / "demos"


def cache_key(cfg: GenerateConfig) -> str:
    expert = make_expert(cfg.task_id, cfg.seed)
    task = get_task(cfg.task_id)
    content = {"task": cfg.task_id, "backend": task.backend, "horizon": task.horizon, "n": cfg.n,
               "seed": cfg.seed, "expert": expert.name, "expert_version": expert.version,
               "format": FORMAT_VERSION, "generator": GENERATOR_VERSION, "mujoco": mujoco.__version__}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


def cache_filename(cfg: GenerateConfig) -> str:
    return f"{cfg.task_id.replace('/', '_')}-n{cfg.n}-s{cfg.seed}-{cache_key(cfg)}.h5"


def get_demos(task_id: str, n: int, seed: int = 0, cache_dir: str | os.PathLike | None = None, *,
              workers: int = 1, max_attempts: int | None = None, progress: bool = False) -> DemoSet:
    """The cached demo set for (task, n, seed), generated once if absent."""
    cfg = GenerateConfig(task_id, n, seed, max_attempts, workers)
    cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    cached = find_cached(cfg, cache_dir)
    if cached is not None:
        try:
            return load_demos(cached)
        except DemoFormatError:
            if cached.parent == CHECKED_IN_DIR:
                raise
            # a damaged cache entry is regenerated below
    return save_demos(generate_demos(cfg, progress=progress), cache_dir / cache_filename(cfg))


def find_cached(cfg: GenerateConfig, cache_dir: Path) -> Path | None:
    name = cache_filename(cfg)
    return next((folder / name for folder in (Path(cache_dir), CHECKED_IN_DIR) if (folder / name).is_file()), None)


def generate_demos(cfg: GenerateConfig, progress: bool = False) -> DemoSet:
    """Roll the expert out until n episodes succeed; record its success rate and speed."""
    task = get_task(cfg.task_id)
    expert = make_expert(cfg.task_id, cfg.seed)
    kept, seconds, attempts = [], [], 0
    start = time.perf_counter()
    with tqdm(total=cfg.n, desc=f"demos {cfg.task_id}", unit="demo", disable=not progress) as bar:
        for ep, secs in _attempts(cfg):
            attempts += 1
            seconds.append(secs)
            if ep.solved(task.success_steps):
                kept.append(ep)
                bar.update(1)
            bar.set_postfix(success=f"{len(kept)}/{attempts}")
            if len(kept) == cfg.n:
                break
    rate = len(kept) / attempts
    if len(kept) < cfg.n:
        raise ExpertError(f"{cfg.task_id}: expert {expert.name} solved {len(kept)} of {attempts} attempts "
                          f"({rate:.0%}), fewer than n={cfg.n}; raise max_attempts or improve the expert")
    metadata = {"expert_success_rate": rate, "attempts": attempts, "kept": len(kept),
                "seconds_per_episode": float(np.mean(seconds)), "wall_seconds": time.perf_counter() - start,
                "workers": cfg.workers, "seed": cfg.seed, "n": cfg.n, "generator_version": GENERATOR_VERSION,
                "cache_key": cache_key(cfg), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    source = {"kind": "expert", "name": expert.name, "version": expert.version}
    return DemoSet(cfg.task_id, task.horizon, source, tuple(kept), metadata)


def measure_expert(task_id: str, episodes: int = 20, seed: int = 0, workers: int = 1, progress: bool = False) -> dict:
    """Success rate and seconds per episode of the task's expert over `episodes` attempts.

    Uses the same attempts (seeds) as generation, so it measures the expert get_demos runs.
    """
    cfg = GenerateConfig(task_id, episodes, seed, episodes, workers)
    steps = get_task(task_id).success_steps
    solved, seconds, goal_steps = [], [], []
    for ep, secs in tqdm(_attempts(cfg), total=episodes, desc=f"measure {task_id}", disable=not progress):
        solved.append(ep.solved(steps))
        seconds.append(secs)
        goal_steps.append(int(ep.success.sum()))
    return {"task": task_id, "expert": make_expert(task_id, seed).name, "episodes": episodes, "seed": seed,
            "success_rate": float(np.mean(solved)), "seconds_per_episode": float(np.mean(seconds)),
            "goal_steps": goal_steps}


def _attempts(cfg: GenerateConfig):
    """(episode, seconds) for attempts 0, 1, ... in order; in parallel waves if workers > 1."""
    if cfg.workers == 1:
        for i in range(cfg.attempts):
            yield _attempt(cfg.task_id, cfg.seed, i)
        return
    # spawn: workers must not inherit a GL context or a half-initialised simulator
    with ProcessPoolExecutor(cfg.workers, mp_context=get_context("spawn")) as pool:
        for wave in range(0, cfg.attempts, cfg.workers):
            idx = range(wave, min(wave + cfg.workers, cfg.attempts))
            yield from pool.map(_attempt, [cfg.task_id] * len(idx), [cfg.seed] * len(idx), idx)


_ENVS: dict = {}  # one env per task per process


def _attempt(task_id: str, seed: int, i: int):
    if task_id not in _ENVS:
        _ENVS[task_id] = rrl_bench.make(task_id, pixels=False)
    env = _ENVS[task_id]
    expert_seed = seeding.episode_seed(seed, i, "expert")
    expert = make_expert(task_id, expert_seed)
    t0 = time.perf_counter()
    ep = rollout(env, expert, seeding.episode_seed(seed, i, "demo"), info={"attempt": i, "expert_seed": expert_seed})
    return ep, time.perf_counter() - t0


def rollout(env, expert, seed: int, info: dict | None = None):
    """One full-horizon expert episode, recording everything the format stores."""
    obs, _ = env.reset(seed=seed)
    expert.reset(env)
    states, proprio, sims = [obs["state"]], [obs["proprio"]], [env.sim.get_sim_state()]
    actions, rewards, success = [], [], []
    for _ in range(env.horizon):
        before = env.sim.state()
        # float32 is what the file stores: step with exactly the recorded action
        action = np.asarray(expert.act(env), dtype=np.float32)
        if not np.array_equal(env.sim.state(), before):
            raise ExpertError(f"{expert.name}.act changed the simulator state; planning must restore it")
        obs, reward, terminated, truncated, step_info = env.step(action)
        actions.append(action)
        rewards.append(reward)
        success.append(step_info["success"])
        states.append(obs["state"])
        proprio.append(obs["proprio"])
        sims.append(env.sim.get_sim_state())
        if terminated or truncated:
            break
    sim_states = {k: np.stack([s[k] for s in sims]) for k in sims[0]}
    return make_episode(states, proprio, actions, rewards, success, sim_states, seed=seed, info=info)


__all__ = ["get_demos", "generate_demos", "GenerateConfig", "ExpertError", "rollout", "cache_filename", "find_cached", "measure_expert",
           "default_cache_dir", "CHECKED_IN_DIR"]
