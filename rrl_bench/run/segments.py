"""Provenance a run accumulates: the code it ran and one record per training segment.

A run killed and resumed trains in several segments, possibly on several machines; each
start appends a record to train/segments.json (kept when the run fails or is interrupted),
and provenance.json carries the whole list, so a resumed run keeps every segment's machine,
threads, sampler and seconds. None of this is in the run's identity: it says how the run
went, not what it is.
"""
from __future__ import annotations

import subprocess
import time
from functools import lru_cache
from pathlib import Path

import rrl_bench
from rrl_bench.util.files import atomic_write_json, read_json


@lru_cache(maxsize=1)
def code_origin() -> dict:
    """The git commit the package runs from, or its version when not run from a git checkout."""
    here = Path(rrl_bench.__file__).resolve().parent
    commit = None
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=here, timeout=5)
        if out.returncode == 0:
            commit = out.stdout.strip() or None
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", "."],
                                   capture_output=True, text=True, cwd=here, timeout=5).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        commit = None
    if commit is None:
        return {"git_commit": None, "package_version": rrl_bench.__version__}
    return {"git_commit": commit, "git_dirty": bool(dirty), "package_version": rrl_bench.__version__}


def _path(run_dir: Path) -> Path:
    return Path(run_dir) / "train" / "segments.json"


def load(run_dir: Path) -> list[dict]:
    path = _path(run_dir)
    try:
        return list(read_json(path)) if path.exists() else []
    except (OSError, ValueError):
        return []


def begin(run_dir: Path, machine: dict, threads: int | None) -> int:
    """Record a training segment's start; returns its index."""
    segments = load(run_dir)
    segments.append({"machine": machine, "threads": threads, "sampler": None, "started": time.time(),
                     "finished": None, "seconds": None, "outcome": "running", **code_origin()})
    atomic_write_json(_path(run_dir), segments)
    return len(segments) - 1


def end(run_dir: Path, index: int, outcome: str, seconds: float, sampler: dict | None = None) -> list[dict]:
    segments = load(run_dir)
    if 0 <= index < len(segments):
        segments[index].update(finished=time.time(), seconds=round(seconds, 3), outcome=outcome,
                               sampler=sampler if sampler is not None else segments[index].get("sampler"))
        atomic_write_json(_path(run_dir), segments)
    return segments
