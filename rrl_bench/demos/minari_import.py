"""Import a Minari dataset (e.g. D4RL/door/human-v2) into the demo format.

`source` may be a dataset id, a dataset folder or its data/main_data.hdf5. An id is found
through Minari's own API when Minari is installed (it cannot be installed beside this
project's pins: minari 0.5 needs numpy>=2), else under $MINARI_DATASETS_PATH or
~/.minari/datasets, Minari's default root. The HDF5 file is read directly, in the layout
Minari documents and writes:

    main_data.hdf5/episode_<i>/   attrs: id, total_steps, seed (optional),
                                         options/... (flattened reset options, optional)
        observations (T+1, S)   actions (T, A)   rewards, terminations, truncations (T,)
        infos/<key> (T+1, ...)  nested groups allowed (e.g. infos/state/qpos)
    metadata.json (beside it; older versions keep it in the file's root attrs):
        dataset_id, minari_version, env_spec (JSON with the env id), ...

The simulator state per step is looked for in the episode's `state` group, then
`infos/state`, then `infos` itself (qpos, qvel and the task's keys); keys missing there
come from the reset options' `initial_state_dict`. See rebuild.py for what happens next.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from rrl_bench.demos.format import DemoSet
from rrl_bench.demos.rebuild import DemoImportError, RawEpisode, build_demoset

_MAIN = "main_data.hdf5"
# Minari env ids of the tasks that have datasets
_ENV_TASKS = {"AdroitHandPen": "adroit/pen", "AdroitHandDoor": "adroit/door", "AdroitHandHammer": "adroit/hammer",
              "AdroitHandRelocate": "adroit/relocate"}


def import_minari(source: str | os.PathLike, task_id: str | None = None, long: str = "keep",
                  progress: bool = False) -> DemoSet:
    path = locate(source)
    meta = _metadata(path)
    task_id = task_id or _task_from_env_id(meta, path)
    raws = list(read_episodes(path))
    src = {"kind": "dataset", "format": "minari-hdf5", "id": meta.get("dataset_id", str(source)),
           "version": str(meta.get("minari_version", "unknown")), "path": str(path)}
    return build_demoset(task_id, raws, src, {"dataset_total_episodes": len(raws)}, long, progress)


def locate(source: str | os.PathLike) -> Path:
    """The main_data.hdf5 of a dataset given as a file, a folder or a Minari id."""
    p = Path(source).expanduser()
    for candidate in (p, p / _MAIN, p / "data" / _MAIN):
        if candidate.is_file():
            return candidate
    api_path = _via_minari_api(str(source))
    root = Path(os.environ.get("MINARI_DATASETS_PATH", "~/.minari/datasets")).expanduser()
    for candidate in filter(None, (api_path, root / str(source) / "data" / _MAIN)):
        if candidate.is_file():
            return candidate
    raise DemoImportError(f"Minari dataset {source!r} not found (looked for a file or folder of that name "
                          f"and under {root}); download it with `minari download {source}`")


def _via_minari_api(dataset_id: str) -> Path | None:
    try:
        import minari
    except ImportError:
        return None
    try:
        dataset = minari.load_dataset(dataset_id)
    except Exception:  # not downloaded, or an id Minari rejects: fall back to the default root
        return None
    data_path = getattr(getattr(dataset, "storage", None), "data_path", None)
    return Path(data_path) / _MAIN if data_path else None


def _metadata(path: Path) -> dict:
    meta_file = path.parent / "metadata.json"
    if meta_file.is_file():
        try:
            return json.loads(meta_file.read_text())
        except json.JSONDecodeError as e:
            raise DemoImportError(f"{meta_file}: not valid JSON ({e})") from None
    with _open(path) as f:
        return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}


def _task_from_env_id(meta: dict, path: Path) -> str:
    spec = meta.get("env_spec")
    env_id = (json.loads(spec) if isinstance(spec, str) else spec or {}).get("id", "")
    task = _ENV_TASKS.get(env_id.split("-v")[0])
    if task is None:
        raise DemoImportError(f"{path}: cannot tell the task from env id {env_id!r}; pass --task")
    return task


def read_episodes(path: Path):
    with _open(path) as f:
        names = sorted((k for k in f if k.startswith("episode_")), key=lambda k: int(k.split("_")[1]))
        if not names:
            raise DemoImportError(f"{path}: no episode_<i> groups (not a Minari HDF5 dataset?)")
        for name in names:
            yield _episode(f[name], f"{path.name} {name}")


def _episode(g: h5py.Group, where: str) -> RawEpisode:
    for key in ("observations", "actions"):
        if key not in g:
            raise DemoImportError(f"{where}: lacks {key}")
    if not isinstance(g["observations"], h5py.Dataset):
        raise DemoImportError(f"{where}: observations is a {type(g['observations']).__name__} (dict observation "
                              "space); only flat Box observations are supported")
    infos = _arrays(g["infos"]) if "infos" in g and isinstance(g["infos"], h5py.Group) else {}
    per_step = {}
    for candidate in (_arrays(g["state"]) if "state" in g else {}, infos.get("state", {}), infos):
        if isinstance(candidate, dict) and {"qpos", "qvel"} <= set(candidate):
            per_step = {k: v for k, v in candidate.items() if isinstance(v, np.ndarray)}
            break
    prefix = "options/initial_state_dict/"
    initial = {k[len(prefix):]: np.asarray(v) for k, v in g.attrs.items() if k.startswith(prefix)}
    seed = g.attrs.get("seed")
    seed = int(seed) if seed is not None and np.ndim(seed) == 0 and not _is_none(seed) else None
    return RawEpisode(where, g["actions"][()], g["observations"][()], per_step, initial, seed)


def _arrays(group: h5py.Group) -> dict:
    return {k: (_arrays(v) if isinstance(v, h5py.Group) else v[()]) for k, v in group.items()}


def _is_none(value) -> bool:
    return isinstance(value, (bytes, str)) and value in (b"None", "None")


def _open(path: Path) -> h5py.File:
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise DemoImportError(f"{path}: not a readable HDF5 file ({str(e).splitlines()[0]})") from None


__all__ = ["import_minari", "locate", "read_episodes"]
