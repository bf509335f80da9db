"""Import hand_dapg / D4RL demonstration pickles (e.g. door-v0_demos.pickle).

The file is a list of paths (or {"paths": [...]}); each path is a dict with
`observations` (T, S), `actions` (T, A), optionally `rewards`, and `init_state_dict`
(qpos, qvel and the task's variables, e.g. door_body_pos). Per-step simulator state,
when present, is read from `env_infos` or `infos` (qpos, qvel, ... with T rows), and the
episode is restored step by step; otherwise it is re-simulated from `init_state_dict`
(see rebuild.py). The pickle is read with the restricted unpickler: numpy data only.
"""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

import numpy as np

from rrl_bench.demos.format import DemoSet
from rrl_bench.demos.rebuild import DemoImportError, RawEpisode, build_demoset
from rrl_bench.demos.safe_pickle import safe_load_file

_TASK_IN_NAME = re.compile(r"(pen|door|hammer|relocate)")


def import_pickle(path: str | os.PathLike, task_id: str | None = None, long: str = "keep",
                  progress: bool = False) -> DemoSet:
    path = Path(path)
    if not path.is_file():
        raise DemoImportError(f"{path}: no such file")
    if task_id is None:
        m = _TASK_IN_NAME.search(path.name)
        if m is None:
            raise DemoImportError(f"{path}: cannot tell the task from the file name; pass --task")
        task_id = f"adroit/{m.group(1)}"
    raws = [_episode(p, f"{path.name} path {i}") for i, p in enumerate(_paths(safe_load_file(path), path))]
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    source = {"kind": "dataset", "format": "hand_dapg-pickle", "id": path.name, "version": f"sha256-{digest[:12]}",
              "sha256": digest, "path": str(path)}
    return build_demoset(task_id, raws, source, {"dataset_total_episodes": len(raws)}, long, progress)


def _paths(obj, path: Path) -> list:
    if isinstance(obj, dict) and "paths" in obj:
        obj = obj["paths"]
    if not isinstance(obj, (list, tuple)) or not all(isinstance(p, dict) for p in obj):
        raise DemoImportError(f"{path}: expected a list of path dicts (hand_dapg demo format), "
                              f"got {type(obj).__name__}")
    return list(obj)


def _episode(p: dict, where: str) -> RawEpisode:
    if "actions" not in p:
        raise DemoImportError(f"{where}: lacks 'actions' (keys: {sorted(p)})")
    initial = p.get("init_state_dict") or {}
    if not isinstance(initial, dict):
        raise DemoImportError(f"{where}: init_state_dict is a {type(initial).__name__}, expected a dict")
    per_step = {}
    for key in ("env_infos", "infos"):
        infos = p.get(key)
        if isinstance(infos, dict) and {"qpos", "qvel"} <= set(infos):
            per_step = {k: v for k, v in infos.items() if isinstance(v, np.ndarray)}
            break
    obs = p.get("observations")
    return RawEpisode(where, p["actions"], None if obs is None else np.asarray(obs), per_step, dict(initial))


__all__ = ["import_pickle"]
