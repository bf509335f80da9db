"""The on-disk demo-set format: one HDF5 file per set, one group per episode.

Layout (format "rrl-bench-demos", version 1)::

    /                      attrs: format, format_version, task_id, horizon,
                                  source (JSON), metadata (JSON), n_episodes
    /episode_000000/       attrs: seed (absent when unknown), info (JSON)
        states     (T+1, S)  float64  privileged state obs, index 0 = after reset
        proprio    (T+1, P)  float32  joint encoder readings, same times as states
        actions    (T, A)    float32  action taken at time t
        rewards    (T,)      float64  reward of the task's env for action t (sparse for Adroit)
        success    (T,)      bool     goal flag after action t (info["success"])
        sim_state/<key> (T+1, ...) float64
                           everything `Simulator.set_sim_state` needs to restore time t
                           exactly; the keys are the family's `get_sim_state()` keys

States are (T+1, S): observation t is what the policy saw before action t, and the final
observation is kept, so replay renders every frame of the episode and a transition
(s_t, a_t, r_t, s_t+1) needs no extra simulation. BC pairs are states[:-1] with actions.

`source` says where the data came from: {"kind": "expert", "name", "version"} for
generated sets, {"kind": "dataset", "id", "version", "path"} for imports.
`metadata` holds how the set was made (expert success rate, seconds per episode, ...).

Datasets are gzip-compressed with Fletcher-32 checksums, so corruption is caught on read;
files are written to a temporary name and renamed, so a crash never leaves half a file.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py
import numpy as np

from rrl_bench.util.files import atomic_path

FORMAT = "rrl-bench-demos"
FORMAT_VERSION = 1
_DTYPES = {"states": np.float64, "proprio": np.float32, "actions": np.float32,
           "rewards": np.float64, "success": np.bool_}


class DemoFormatError(ValueError):
    """A demo file or demo set that does not follow the format."""


@dataclass(frozen=True)
class Episode:
    states: np.ndarray
    proprio: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    success: np.ndarray
    sim_states: dict[str, np.ndarray]
    seed: int | None = None  # the env reset seed; None for imported data without one
    info: dict = field(default_factory=dict)  # per-episode notes (expert seed, import fidelity, ...)

    @property
    def length(self) -> int:
        return int(self.actions.shape[0])

    def sim_state(self, t: int) -> dict[str, np.ndarray]:
        return {k: v[t] for k, v in self.sim_states.items()}

    def solved(self, success_steps: int) -> bool:
        """The task's episode metric: more than `success_steps` steps with the goal achieved."""
        return int(self.success.sum()) > success_steps


@dataclass(frozen=True)
class DemoSet:
    task_id: str
    horizon: int
    source: dict
    episodes: tuple[Episode, ...]
    metadata: dict = field(default_factory=dict)
    path: Path | None = None

    def __len__(self) -> int:
        return len(self.episodes)

    def __iter__(self):
        return iter(self.episodes)

    def success_rate(self, success_steps: int) -> float:
        return float(np.mean([e.solved(success_steps) for e in self.episodes])) if self.episodes else 0.0

    def provenance(self) -> dict:
        """What a result records about the demos it learned from: source, file and its hash."""
        src = self.source
        kind = "human" if src.get("collected_by") == "human teleoperation" else src.get("kind")
        return {"kind": kind, "name": src.get("name") or src.get("id"), "version": src.get("version"),
                "n": len(self.episodes), "file": self.path.name if self.path else None,
                "sha256": _sha256(self.path) if self.path else None}


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def make_episode(states, proprio, actions, rewards, success, sim_states: dict, seed=None, info=None) -> Episode:
    """An Episode with the format's dtypes, checked."""
    ep = Episode(
        states=np.asarray(states, np.float64), proprio=np.asarray(proprio, np.float32),
        actions=np.asarray(actions, np.float32), rewards=np.asarray(rewards, np.float64),
        success=np.asarray(success, np.bool_),
        sim_states={k: np.asarray(v, np.float64) for k, v in sim_states.items()},
        seed=None if seed is None else int(seed), info=dict(info or {}),
    )
    validate_episode(ep, "episode")
    return ep


def validate_episode(ep: Episode, where: str) -> None:
    T = ep.actions.shape[0] if ep.actions.ndim == 2 else -1
    if T < 1:
        raise DemoFormatError(f"{where}: actions must be (T, A) with T >= 1, got shape {ep.actions.shape}")
    expect = {"states": (T + 1,), "proprio": (T + 1,), "actions": (T,), "rewards": (T,), "success": (T,)}
    for name, lead in expect.items():
        arr = getattr(ep, name)
        if arr.dtype != _DTYPES[name]:
            raise DemoFormatError(f"{where}: {name} has dtype {arr.dtype}, expected {np.dtype(_DTYPES[name])}")
        ndim = 1 if name in ("rewards", "success") else 2
        if arr.ndim != ndim or arr.shape[0] != lead[0]:
            want = f"({lead[0]},)" if ndim == 1 else f"({lead[0]}, n)"
            raise DemoFormatError(f"{where}: {name} has shape {arr.shape}, expected {want} for T={T}")
        if arr.dtype.kind == "f" and not np.isfinite(arr).all():
            raise DemoFormatError(f"{where}: {name} contains NaN or inf")
    if not ep.sim_states:
        raise DemoFormatError(f"{where}: sim_state is empty; replay needs the simulator state of every step")
    for key, arr in ep.sim_states.items():
        if arr.dtype != np.float64 or arr.ndim < 1 or arr.shape[0] != T + 1:
            raise DemoFormatError(
                f"{where}: sim_state/{key} has shape {arr.shape} dtype {arr.dtype}, expected ({T + 1}, ...) float64")


def validate_demoset(ds: DemoSet) -> None:
    where = str(ds.path or ds.task_id)
    if not ds.episodes:
        raise DemoFormatError(f"{where}: demo set has no episodes")
    first = ds.episodes[0]
    for i, ep in enumerate(ds.episodes):
        validate_episode(ep, f"{where}: episode {i}")
        for name in ("states", "proprio", "actions"):
            if getattr(ep, name).shape[1:] != getattr(first, name).shape[1:]:
                raise DemoFormatError(f"{where}: episode {i} {name} width {getattr(ep, name).shape[1:]} "
                                      f"differs from episode 0 {getattr(first, name).shape[1:]}")
        if set(ep.sim_states) != set(first.sim_states):
            raise DemoFormatError(f"{where}: episode {i} sim_state keys {sorted(ep.sim_states)} "
                                  f"differ from episode 0 {sorted(first.sim_states)}")


# -- writing -----------------------------------------------------------------------------
def save_demos(ds: DemoSet, path: str | os.PathLike) -> DemoSet:
    """Write `ds` to `path` atomically; returns the set with `path` filled in."""
    validate_demoset(ds)
    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "task_id": ds.task_id,
                            "horizon": int(ds.horizon), "source": json.dumps(ds.source),
                            "metadata": json.dumps(ds.metadata), "n_episodes": len(ds.episodes)})
            for i, ep in enumerate(ds.episodes):
                _write_episode(f.create_group(f"episode_{i:06d}"), ep)
    return replace(ds, path=path)


def _write_episode(g: h5py.Group, ep: Episode) -> None:
    opts = {"compression": "gzip", "compression_opts": 4, "shuffle": True, "fletcher32": True}
    for name in _DTYPES:
        g.create_dataset(name, data=getattr(ep, name), **opts)
    sim = g.create_group("sim_state")
    for key, arr in ep.sim_states.items():
        if arr.shape == ep.states.shape and np.array_equal(arr, ep.states):
            sim[key] = h5py.SoftLink(f"{g.name}/states")  # Sawyer/Adroit keep the obs: store it once
        else:
            sim.create_dataset(key, data=arr, **opts)
    if ep.seed is not None:
        g.attrs["seed"] = int(ep.seed)
    g.attrs["info"] = json.dumps(ep.info)


# -- reading -----------------------------------------------------------------------------
def load_demos(path: str | os.PathLike) -> DemoSet:
    """Read and validate a demo file; any defect raises DemoFormatError with one line."""
    path = Path(path)
    if not path.is_file():
        raise DemoFormatError(f"{path}: no such demo file")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise DemoFormatError(f"{path}: not a readable HDF5 demo file (truncated or corrupt?): {_first_line(e)}") from None
    try:
        with f:
            ds = _read(f, path)
    except DemoFormatError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as e:  # h5py raises these for damaged data
        raise DemoFormatError(f"{path}: damaged demo file: {_first_line(e)}") from None
    validate_demoset(ds)
    return ds


def _read(f: h5py.File, path: Path) -> DemoSet:
    if f.attrs.get("format") != FORMAT:
        raise DemoFormatError(f"{path}: not an rrl-bench demo file (format attribute {f.attrs.get('format')!r})")
    version = int(f.attrs.get("format_version", -1))
    if version != FORMAT_VERSION:
        raise DemoFormatError(f"{path}: format_version {version}, this code reads {FORMAT_VERSION}")
    n = int(f.attrs["n_episodes"])
    names = sorted(k for k in f.keys() if k.startswith("episode_"))
    if names != [f"episode_{i:06d}" for i in range(n)]:
        raise DemoFormatError(f"{path}: expected {n} episode groups, found {len(names)} (truncated write?)")
    episodes = []
    for i, name in enumerate(names):
        g = f[name]
        missing = [k for k in (*_DTYPES, "sim_state") if k not in g]
        if missing:
            raise DemoFormatError(f"{path}: {name} lacks {', '.join(missing)}")
        episodes.append(Episode(
            **{k: g[k][()] for k in _DTYPES},
            sim_states={k: v[()] for k, v in g["sim_state"].items()},
            seed=int(g.attrs["seed"]) if "seed" in g.attrs else None,
            info=json.loads(g.attrs.get("info", "{}")),
        ))
    return DemoSet(task_id=str(f.attrs["task_id"]), horizon=int(f.attrs["horizon"]),
                   source=json.loads(f.attrs["source"]), metadata=json.loads(f.attrs["metadata"]),
                   episodes=tuple(episodes), path=path)


def _first_line(e: Exception) -> str:
    return (str(e).strip().splitlines() or [type(e).__name__])[0]


__all__ = ["Episode", "DemoSet", "DemoFormatError", "make_episode", "save_demos", "load_demos",
           "validate_demoset", "FORMAT", "FORMAT_VERSION"]
