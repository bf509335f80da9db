"""Atomic writes, and a store that cannot be written: one line, exit 2, and a clean resume."""
import errno
import json
import os
import sys

import pytest

from rrl_bench.util import files
from rrl_bench.util.files import StoreWriteError, atomic_path, atomic_write_json

SUITE = {"name": "full-disk", "profile": "quick", "tasks": ["dmc/cartpole-swingup"], "methods": ["random"],
         "seeds": [0, 1], "conditions": ["clean"], "eval_episodes": 4}


def test_a_failed_write_names_the_file_and_leaves_the_old_one(tmp_path):
    path = tmp_path / "x.json"
    atomic_write_json(path, {"v": 1})
    with pytest.raises(StoreWriteError) as err:
        with atomic_path(path):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # as a library's write on a full disk
    assert str(err.value) == f"cannot write {path}: No space left on device" and err.value.errno == errno.ENOSPC
    assert json.loads(path.read_text()) == {"v": 1} and [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_other_errors_pass_through_unchanged(tmp_path):
    with pytest.raises(FileNotFoundError):
        with atomic_path(tmp_path / "y.json"):
            raise FileNotFoundError(errno.ENOENT, "gone")


def _run(argv, monkeypatch, capsys):
    from rrl_bench.cli import entry

    monkeypatch.setattr(sys, "argv", ["rrl-bench", *argv])
    try:
        entry()
        code = 0
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def test_a_full_disk_gives_one_line_and_a_resume_finishes_with_the_same_scores(tmp_path, monkeypatch, capsys):
    suite = tmp_path / "full-disk.toml"
    suite.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in SUITE.items()) + "\n")
    argv = ["run", "--suite", str(suite), "--quiet", "--no-report", "--workers", "1"]
    real_replace = os.replace

    def full_disk(src, dst):  # the disk fills up when the suite's results.json is written
        if str(dst).endswith("results.json"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_replace(src, dst)

    monkeypatch.setattr(files.os, "replace", full_disk)
    code, err = _run([*argv, "--store", str(tmp_path / "a")], monkeypatch, capsys)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "cannot write" in lines[0] and "results.json" in lines[0] and "No space left on device" in lines[0]

    monkeypatch.setattr(files.os, "replace", real_replace)
    assert _run([*argv, "--store", str(tmp_path / "a")], monkeypatch, capsys)[0] == 0  # resume after the fix
    assert _run([*argv, "--store", str(tmp_path / "b")], monkeypatch, capsys)[0] == 0  # never interrupted

    def scores(root):
        res = json.loads((tmp_path / root / "full-disk-quick" / "results.json").read_text())
        return {r["run_id"]: r["conditions"]["clean"]["episodes"] for r in res["runs"]}

    assert len(scores("a")) == 2 and scores("a") == scores("b")
