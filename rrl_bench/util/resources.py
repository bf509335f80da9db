"""Where the folders people edit (suites/, distractors/, demos/) are found: checkout or wheel.

In a checkout (and an editable install) they are the repository's top-level folders, the
place to edit them. A built wheel carries copies under rrl_bench/_data/ (setup.py's
build_py copies them in), so `pip install rrl-bench` on a cluster node has the shipped
suites, presets and demo sets too. User folders add to them through environment
variables: RRL_BENCH_SUITES (suite files), RRL_BENCH_DISTRACTORS (presets).
"""
from __future__ import annotations

import os
from pathlib import Path

SHIPPED = ("suites", "distractors", "demos")
_PACKAGE = Path(__file__).resolve().parent.parent  # rrl_bench/


def shipped_dir(name: str) -> Path:
    """The shipped folder `name`: the wheel's copy if installed from one, else the checkout's."""
    if name not in SHIPPED:
        raise ValueError(f"unknown shipped folder {name!r}; one of {', '.join(SHIPPED)}")
    installed = _PACKAGE / "_data" / name
    return installed if installed.is_dir() else _PACKAGE.parent / name


def user_dirs(env_var: str) -> list[Path]:
    """The folders an os.pathsep-separated environment variable names, in order."""
    return [Path(p.strip()).expanduser() for p in os.environ.get(env_var, "").split(os.pathsep) if p.strip()]
