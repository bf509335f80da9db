import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rrl_bench.run.executor import run_suite
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import atomic_write_json
from rrl_bench.run.suites import validate_suite

SUITE = {"name": "resume", "profile": "quick", "tasks": ["dmc/cartpole-swingup"], "methods": ["random"],
         "seeds": [0, 1, 2], "conditions": ["clean"], "eval_episodes": 6}


def _suite_file(tmp_path):
    path = tmp_path / "resume.toml"
    path.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in SUITE.items()) + "\n")
    return path


def test_run_id_is_a_content_hash():
    a = RunSpec("adroit/door", "RRL", 0, "quick", "random", "0.1.0")
    assert a.run_id == RunSpec("adroit/door", "RRL", 0, "quick", "random", "0.1.0").run_id
    assert a.run_id != RunSpec("adroit/door", "RRL", 1, "quick", "random", "0.1.0").run_id
    assert a.run_id != RunSpec("adroit/door", "RRL", 0, "quick", "imagenet", "0.1.0").run_id


def test_atomic_write_leaves_old_file_when_interrupted(tmp_path, monkeypatch):
    path = tmp_path / "x.json"
    atomic_write_json(path, {"v": 1})

    class Boom:  # not serialisable: the write fails mid-way
        pass

    with pytest.raises(TypeError):
        atomic_write_json(path, {"v": Boom()})
    assert json.loads(path.read_text()) == {"v": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"], "no temp file left behind"


def _descendants(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        for child in (task / "children").read_text().split():
            out += [int(child), *_descendants(int(child))]
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.ci  # ~25 s (three CLI runs); .ci/run runs it on every landing
def test_killed_suite_resumes_without_redoing_finished_work(tmp_path):
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "rrl_bench.cli", "run", "--suite", str(_suite_file(tmp_path)), "--store", str(store),
           "--quiet", "--no-report"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    evals = []
    while time.time() < deadline and not evals:
        evals = list(store.glob("_store/*/eval/clean.json"))
        time.sleep(0.05)
    children = _descendants(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert evals, "the first run never finished"
    # the pool's workers and its manager end with the driver rather than run on into the store
    deadline = time.time() + 20
    while time.time() < deadline and any(_alive(pid) for pid in children):
        time.sleep(0.1)
    assert not [pid for pid in children if _alive(pid)], "processes outlived the killed driver"
    assert not (store / "resume-quick" / "results.json").exists(), "killed before the suite finished"
    first_mtime = {p: p.stat().st_mtime_ns for p in store.glob("_store/*/eval/clean.json")}
    # a kill between a run's last evaluation file and its status write leaves it unfinished:
    # the resume keeps the file (checked below) but still has to finish, so count done runs
    first_done = [p for p in store.glob("_store/*/status.json") if json.loads(p.read_text())["state"] == "done"]

    # the resume in one process: what it must keep does not depend on the pool (spawning one costs ~10 s)
    subprocess.run([*cmd, "--workers", "1"], check=True, timeout=300)
    for path, mtime in first_mtime.items():
        assert path.stat().st_mtime_ns == mtime, "a finished evaluation was redone"
    resumed = json.loads((store / "resume-quick" / "results.json").read_text())
    assert len(resumed["runs"]) == 3 and all(r["status"] == "done" for r in resumed["runs"])
    assert resumed["runs_executed"] == 3 - len(first_done)

    fresh = run_suite(validate_suite(SUITE, "mem"), str(tmp_path / "fresh"), progress=False)
    fresh = json.loads(fresh.read_text())
    score = lambda res: [r["conditions"]["clean"]["score"] for r in res["runs"]]  # noqa: E731
    assert score(resumed) == score(fresh), "a resumed suite must give the uninterrupted suite's numbers"


def test_finished_suite_rerun_does_no_work(tmp_path):
    suite = validate_suite({**SUITE, "profile": "smoke", "eval_episodes": 2}, "mem")
    first = json.loads(run_suite(suite, str(tmp_path), progress=False).read_text())
    assert first["runs_executed"] == 3
    eval_files = sorted(tmp_path.glob("_store/*/eval/*.json"))
    mtimes = [p.stat().st_mtime_ns for p in eval_files]
    second = json.loads(run_suite(suite, str(tmp_path), progress=False).read_text())
    assert second["runs_executed"] == 0
    assert [p.stat().st_mtime_ns for p in eval_files] == mtimes
    assert [r["conditions"] for r in second["runs"]] == [r["conditions"] for r in first["runs"]]


def test_failed_run_is_recorded_and_suite_finishes(tmp_path, monkeypatch):
    from rrl_bench.algos import random_policy

    real = random_policy.train

    def flaky(ctx):
        if ctx.spec.seed == 1:
            raise RuntimeError("boom")
        return real(ctx)

    monkeypatch.setattr(random_policy, "train", flaky)
    suite = validate_suite({**SUITE, "profile": "smoke", "eval_episodes": 1}, "mem")
    res = json.loads(run_suite(suite, str(tmp_path), progress=False).read_text())
    states = {r["seed"]: r["status"] for r in res["runs"]}
    assert states == {0: "done", 1: "failed", 2: "done"}
    assert list(res["failures"].values()) == ["RuntimeError: boom"]
    from rrl_bench.run.identity import with_identity  # suite runs carry their resolved identity

    spec, _ = with_identity(RunSpec("dmc/cartpole-swingup", "random", 1, "smoke", "none", "0.1.0"))
    status = RunStore(tmp_path).status(spec)
    assert status["state"] == "failed" and "boom" in status["error"]
