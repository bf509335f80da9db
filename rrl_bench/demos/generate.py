"""Generate demonstrations with the project's experts, cached by content hash.

    get_demos(task_id, n, seed, cache_dir) -> DemoSet

runs episode attempts i = 0, 1, 2, ... (reset seed `episode_seed(seed, i, "demo")`, a
fresh expert seeded `episode_seed(seed, i, "expert")`) for the full task horizon and keeps
the first n that solve the task by its metric (goal steps > success_steps). Each attempt
depends only on (task, seed, i), so results do not depend on the number of workers.
The file name carries a hash of everything that determines the content (task, backend,
n, seed, expert name and version, action noise, format and library versions); an existing
file with that name is reused, in `cache_dir` or in the repository's checked-in `demos/` folder.

Action noise (DART, Laskey et al. 2017). A scripted expert visits a narrow band of states,
so a policy cloned from it drifts off that band and never recovers (compounding error).
With `ActionNoise(scale > 0)` the rollout EXECUTES clip(expert action + noise) but RECORDS
the expert's clean action for the state it saw, so the set also covers off-band states,
labelled with the expert's correction. In a noisy set, therefore:
  states, proprio, sim_states, rewards, success  -- of the executed (noisy) trajectory;
  actions[t]                                      -- the expert's label at states[t], NOT the
                                                     action that produced states[t+1].
Replaying `actions` from the reset seed does not reproduce the states (restore `sim_states`
instead), and (s_t, actions[t], s_t+1) is not a transition: use clean sets where actions are
treated as executed (replay, off-policy buffers). The noise is AR(1) in the normalised action space (stationary std `scale`,
per-step correlation `corr`): Adroit's position servos low-pass the command, so a slowly
varying push moves the arm further than white noise of the same std. It is seeded per attempt
(`episode_seed(seed, i, "noise")`), recorded in the set's `source["noise"]` and
`metadata["action_noise"]`, and part of the cache key when on; a noise-free set has the
same key (and content) as before noise existed. `DEFAULT_NOISE` gives each task's default,
chosen by measurement with `python -m rrl_bench.algos.dapg.bc_probe`.
"""
from __future__ import annotations

import hashlib
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import closing
import dataclasses
from dataclasses import dataclass, replace
from multiprocessing import get_context
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from rrl_bench.util.progress import bar_disabled
import rrl_bench
from rrl_bench.util import seeding
from rrl_bench.util.procs import die_with_parent
from rrl_bench.demos.experts import make_expert
from rrl_bench.demos.format import FORMAT_VERSION, DemoFormatError, DemoSet, load_demos, make_episode, save_demos
from rrl_bench.tasks import get_task
from rrl_bench.util.locks import locked
from rrl_bench.util.resources import shipped_dir

DEMO_SEED = 0  # one demo set per task, shared by every method (as the paper's 25 demos)
GENERATOR_VERSION = 1  # bump when the rollout loop changes what is recorded
CHECKED_IN_DIR = shipped_dir("demos")


class ExpertError(ValueError):
    """The expert misbehaved or could not produce enough successful episodes."""


@dataclass(frozen=True)
class ActionNoise:
    """AR(1) Gaussian noise added to the executed action; scale 0 is off."""
    scale: float = 0.0  # stationary std, in units of the normalised action ([-1, 1])
    corr: float = 0.0  # per-step correlation of the noise (0 = white)

    def __post_init__(self):
        if self.scale < 0 or not 0 <= self.corr < 1:
            raise ValueError(f"need scale >= 0 and 0 <= corr < 1, got {self}")

    @property
    def on(self) -> bool:
        return self.scale > 0

    def as_dict(self) -> dict:
        return {"kind": "ar1-gaussian", "scale": float(self.scale), "corr": float(self.corr)}

    def process(self, rng: np.random.Generator, dim: int):
        """Endless noise vectors n_t = corr n_(t-1) + sqrt(1 - corr^2) scale e_t, n_0 stationary."""
        n = self.scale * rng.standard_normal(dim)
        innovation = self.scale * np.sqrt(1.0 - self.corr ** 2)
        while True:
            yield n
            n = self.corr * n + innovation * rng.standard_normal(dim)


NO_NOISE = ActionNoise()
# Per-task defaults; tasks not listed get clean demos. Empty, i.e. noise is opt-in, because
# (bc_probe, 25 demos): the Adroit stage experts lose most of their success under even small
# correlated noise on hammer and relocate, BC success did not rise there, it rose on door only,
# and other consumers (SAC demo pre-fill, the VAE's expert replay) read `actions` as the
# executed action, which a noisy set breaks. Meta-World sets stay clean and keep their keys.
DEFAULT_NOISE: dict[str, ActionNoise] = {}
# Recorded demo sets (checked-in datasets, not expert rollouts), by task and name. Every task's
# default set is its expert's; a method asks for a recorded one by name (MethodSpec.demo_set).
# door "human": the paper's 25 human teleoperation demos, imported by state (demos/README.md,
# rebuild.py). They reach the task's success in 7 of 25 recordings and BC on them is 0% closed
# loop, so the reference door runs use the released door policy's demos (docs/demos.md).
DATASETS: dict[str, dict[str, str]] = {"adroit/door": {"human": "adroit_door-human-n25.h5"}}


@dataclass(frozen=True)
class GenerateConfig:
    task_id: str
    n: int
    seed: int = 0
    max_attempts: int | None = None  # default 4n + 10
    workers: int = 1
    noise: ActionNoise | None = None  # None: the task's DEFAULT_NOISE (resolved here)

    def __post_init__(self):
        get_task(self.task_id)  # unknown ids fail here with the registry's message
        if self.noise is None:
            object.__setattr__(self, "noise", DEFAULT_NOISE.get(self.task_id, NO_NOISE))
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
    if cfg.noise.on:  # only when on, so clean sets keep the keys they had before noise existed
        content["noise"] = cfg.noise.as_dict()
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


def cache_filename(cfg: GenerateConfig) -> str:
    return f"{cfg.task_id.replace('/', '_')}-n{cfg.n}-s{cfg.seed}-{cache_key(cfg)}.h5"


def get_demos(task_id: str, n: int, seed: int = 0, cache_dir: str | os.PathLike | None = None, *,
              workers: int = 1, max_attempts: int | None = None, progress: bool = False,
              noise: ActionNoise | None = None, source: str = "default") -> DemoSet:
    """The demo set for (task, n, seed): a checked-in dataset, a cached set, or generated once.

    source: "default" (the same as "expert") for the task's expert rollouts, or the name of a
    recorded set of the task (DATASETS, e.g. door's "human": its first n, seed ignored).
    noise: None for the task's default (DEFAULT_NOISE), NO_NOISE for clean expert rollouts.
    """
    if source not in ("default", "expert"):
        return dataset_demos(task_id, n, source)
    cfg = GenerateConfig(task_id, n, seed, max_attempts, workers, noise)
    cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    target = cache_dir / cache_filename(cfg)
    with locked(target):  # a second process asking for the same set waits, then loads it
        cached = find_cached(cfg, cache_dir)
        if cached is not None:
            try:
                return first_n(load_demos(cached), n)
            except DemoFormatError:
                if cached.parent == CHECKED_IN_DIR:
                    raise
                # a damaged cache entry is regenerated below
        return save_demos(generate_demos(cfg, progress=progress), target)


def dataset_path(task_id: str, name: str) -> Path:
    """The checked-in file of the task's recorded set `name` (DATASETS)."""
    sets = DATASETS.get(task_id, {})
    if name not in sets:
        allowed = ", ".join(["default", "expert", *sets])
        raise ValueError(f"{task_id} has no demo set {name!r} (allowed: {allowed})")
    return CHECKED_IN_DIR / sets[name]


def dataset_demos(task_id: str, n: int, name: str) -> DemoSet:
    """The first n episodes of the task's recorded set `name` (DATASETS)."""
    path = dataset_path(task_id, name)
    if not path.is_file():
        raise DemoFormatError(f"{task_id}: its demo dataset {path} is missing; demos/README.md says how to rebuild it")
    ds = load_demos(path)
    if n > len(ds):
        raise ExpertError(f"{task_id}: asked for {n} demos, its dataset {path.name} has {len(ds)}")
    return first_n(ds, n)


def find_cached(cfg: GenerateConfig, cache_dir: Path) -> Path | None:
    """The cached set for cfg, or a checked-in set of the same key with more episodes.

    Attempt i depends only on (task, seed, i), so the first n episodes of a larger set
    are exactly the n-episode set: one checked-in 25-demo set serves every smaller n.
    """
    name = cache_filename(cfg)
    exact = next((folder / name for folder in (Path(cache_dir), CHECKED_IN_DIR) if (folder / name).is_file()), None)
    if exact is not None:
        return exact
    prefix = f"{cfg.task_id.replace('/', '_')}-n"
    for path in sorted(CHECKED_IN_DIR.glob(f"{prefix}*-s{cfg.seed}-*.h5")):
        size = path.name[len(prefix):].split("-", 1)[0]
        if size.isdigit() and int(size) > cfg.n and path.name == cache_filename(replace(cfg, n=int(size))):
            return path
    return None


def first_n(ds: DemoSet, n: int) -> DemoSet:
    if len(ds) == n:
        return ds
    return dataclasses.replace(ds, episodes=ds.episodes[:n], metadata={**ds.metadata, "subset_of": len(ds)})


def generate_demos(cfg: GenerateConfig, progress: bool = False) -> DemoSet:
    """Roll the expert out until n episodes succeed; record its success rate and speed."""
    task = get_task(cfg.task_id)
    expert = make_expert(cfg.task_id, cfg.seed)
    kept, seconds, attempts = [], [], 0
    start = time.perf_counter()
    # closing(): a break shuts the worker pool down now, not whenever the generator is collected
    with tqdm(total=cfg.n, desc=f"demos {cfg.task_id}", unit="demo", disable=bar_disabled(progress)) as bar, \
            closing(_attempts(cfg)) as episodes:
        for ep, secs in episodes:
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
                          f"({rate:.0%}), fewer than n={cfg.n}; raise max_attempts, lower the action "
                          f"noise ({cfg.noise.scale}) or improve the expert")
    metadata = {"action_noise": cfg.noise.as_dict() if cfg.noise.on else None,
                "expert_success_rate": rate, "attempts": attempts, "kept": len(kept),
                "seconds_per_episode": float(np.mean(seconds)), "wall_seconds": time.perf_counter() - start,
                "workers": cfg.workers, "seed": cfg.seed, "n": cfg.n, "generator_version": GENERATOR_VERSION,
                "cache_key": cache_key(cfg), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    source = {"kind": "expert", "name": expert.name, "version": expert.version}
    if cfg.noise.on:
        source["noise"] = cfg.noise.as_dict()
    return DemoSet(cfg.task_id, task.horizon, source, tuple(kept), metadata)


def measure_expert(task_id: str, episodes: int = 20, seed: int = 0, workers: int = 1, progress: bool = False,
                   noise: ActionNoise | None = None) -> dict:
    """Success rate and seconds per episode of the task's expert over `episodes` attempts.

    Uses the same attempts (seeds) and noise as generation, so it measures the expert
    get_demos runs (noise None: the task's default).
    """
    cfg = GenerateConfig(task_id, episodes, seed, episodes, workers, noise)
    steps = get_task(task_id).success_steps
    solved, seconds, goal_steps = [], [], []
    for ep, secs in tqdm(_attempts(cfg), total=episodes, desc=f"measure {task_id}", disable=bar_disabled(progress)):
        solved.append(ep.solved(steps))
        seconds.append(secs)
        goal_steps.append(int(ep.success.sum()))
    return {"task": task_id, "expert": make_expert(task_id, seed).name, "episodes": episodes, "seed": seed,
            "success_rate": float(np.mean(solved)), "seconds_per_episode": float(np.mean(seconds)),
            "goal_steps": goal_steps, "action_noise": cfg.noise.as_dict() if cfg.noise.on else None}


def _attempts(cfg: GenerateConfig):
    """(episode, seconds) for attempts 0, 1, ... in order; in parallel waves if workers > 1."""
    if cfg.workers == 1:
        for i in range(cfg.attempts):
            yield _attempt(cfg.task_id, cfg.seed, i, cfg.noise)
        return
    # spawn: workers must not inherit a GL context or a half-initialised simulator
    with ProcessPoolExecutor(cfg.workers, mp_context=get_context("spawn"), initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        for wave in range(0, cfg.attempts, cfg.workers):
            idx = range(wave, min(wave + cfg.workers, cfg.attempts))
            yield from pool.map(_attempt, [cfg.task_id] * len(idx), [cfg.seed] * len(idx), idx,
                                [cfg.noise] * len(idx))


_ENVS: dict = {}  # one env per task per process


def _attempt(task_id: str, seed: int, i: int, noise: ActionNoise = NO_NOISE):
    if task_id not in _ENVS:
        _ENVS[task_id] = rrl_bench.make(task_id, pixels=False)
    env = _ENVS[task_id]
    expert_seed = seeding.episode_seed(seed, i, "expert")
    expert = make_expert(task_id, expert_seed)
    info = {"attempt": i, "expert_seed": expert_seed}
    if noise.on:
        info["noise_seed"] = seeding.episode_seed(seed, i, "noise")
    t0 = time.perf_counter()
    ep = rollout(env, expert, seeding.episode_seed(seed, i, "demo"), info=info, noise=noise,
                 noise_seed=info.get("noise_seed"))
    return ep, time.perf_counter() - t0


def rollout(env, expert, seed: int, info: dict | None = None, noise: ActionNoise = NO_NOISE,
            noise_seed: int | None = None):
    """One full-horizon expert episode, recording everything the format stores.

    With noise on, the env executes clip(expert action + noise) and `actions` records the
    expert's clean action (see the module docstring).
    """
    obs, _ = env.reset(seed=seed)
    expert.reset(env)
    low, high = env.action_space.low, env.action_space.high
    push = noise.process(np.random.default_rng(noise_seed), env.action_space.shape[0]) if noise.on else None
    states, proprio, sims = [obs["state"]], [obs["proprio"]], [env.sim.get_sim_state()]
    actions, rewards, success = [], [], []
    for _ in range(env.horizon):
        before = env.sim.state()
        # float32 is what the file stores: without noise, step with exactly the recorded action
        action = np.asarray(expert.act(env), dtype=np.float32)
        if not np.array_equal(env.sim.state(), before):
            raise ExpertError(f"{expert.name}.act changed the simulator state; planning must restore it")
        executed = action if push is None else np.clip(action + next(push), low, high).astype(np.float32)
        obs, reward, terminated, truncated, step_info = env.step(executed)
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


__all__ = ["get_demos", "DEMO_SEED", "dataset_demos", "dataset_path", "DATASETS", "generate_demos", "GenerateConfig", "ActionNoise", "NO_NOISE", "DEFAULT_NOISE", "ExpertError", "rollout", "cache_filename", "find_cached", "measure_expert",
           "default_cache_dir", "CHECKED_IN_DIR"]
