"""The Ray executor on a local 2-CPU Ray instance: same results as local, faults, Ctrl-C, single writer."""
import _thread
import json
import os
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import ray_test_methods
from rrl_bench.run.executor import run_suite
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import read_json
from rrl_bench.run.suites import load_suite, validate_suite

TESTS_DIR = str(Path(__file__).resolve().parent)
TASK = "mjrl/reacher"


@pytest.fixture(scope="module")
def ray_instance():
    """One Ray instance for the module (start-up takes seconds); workers can import the test methods."""
    ray = pytest.importorskip("ray")
    old_path = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (TESTS_DIR, old_path) if p)
    ray_test_methods.register()
    # address="local": a fresh instance, even if someone ran `ray start` on this machine
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             runtime_env={"worker_process_setup_hook": "ray_test_methods.register"})
    try:
        yield ray
    finally:
        ray.shutdown()
        ray_test_methods.unregister()
        if old_path is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old_path


@pytest.fixture
def registered():
    ray_test_methods.register()
    yield
    ray_test_methods.unregister()


def _suite(name, methods, tasks=(TASK,)):
    return validate_suite({"name": name, "profile": "smoke", "tasks": list(tasks), "methods": list(methods),
                           "seeds": [0], "conditions": ["clean"]}, "test")


def _results(path):
    return json.loads(Path(path).read_text())


def _by_method(results):
    return {r["method"]: r for r in results["runs"]}


def test_smoke_suite_through_ray_matches_local(ray_instance, tmp_path, monkeypatch):
    # The smoke suite's conditions and profile on one of its tasks with its two cheapest trainers,
    # so CI runs it twice in seconds; one of them (DAPG) trains and checkpoints.
    smoke = load_suite("smoke")
    suite = validate_suite({"name": "smoke", "profile": smoke.profile, "tasks": [TASK],
                            "methods": ["random", "DAPG(State)"], "seeds": [0],
                            "conditions": list(smoke.conditions)}, "test")
    monkeypatch.setenv("RRL_BENCH_THREADS", "1")  # as a 1-CPU Ray task: same float path, same numbers
    local = _results(run_suite(suite, str(tmp_path / "local"), progress=False))
    out = run_suite(suite, str(tmp_path / "ray"), executor="ray", progress=True, cpus_per_run=1, retries=1)
    remote = _results(out)
    assert remote["failures"] == {} and local["failures"] == {}
    key = lambda res: [(r["run_id"], r["status"], r["conditions"]["clean"]["score"],  # noqa: E731
                        r["conditions"]["clean"]["episodes"]) for r in res["runs"]]
    assert key(remote) == key(local) and len(key(remote)) == 2

    store = RunStore(tmp_path / "ray")
    for run in remote["runs"]:
        status = read_json(store.root / "_store" / run["run_id"] / "status.json")
        assert status["state"] == "done" and status["executor"] == "ray" and status["shared"] is True
    evals = {p: p.stat().st_mtime_ns for p in store.root.glob("_store/*/eval/clean.json")}
    again = _results(run_suite(suite, str(tmp_path / "ray"), executor="ray", progress=False))
    assert again["runs_executed"] == 0, "finished runs are skipped"
    assert {p: p.stat().st_mtime_ns for p in evals} == evals
    assert not list(Path(store.root).rglob(".*.tmp")), "no temp file left behind"


@pytest.mark.ci  # ~20-50 s (worker start-ups, training); .ci/run runs it on every landing
def test_killed_worker_is_retried_and_resumes_from_its_checkpoint(ray_instance, tmp_path):
    res = _results(run_suite(_suite("crash", ["crash-once"]), str(tmp_path), executor="ray", progress=False,
                             retries=1))
    assert res["failures"] == {}
    run = res["runs"][0]
    assert run["status"] == "done" and run["conditions"]["clean"]["n_episodes"] == 2
    # the retry found the checkpoint the dead worker had written through the shared store path
    assert run["provenance"]["resumed_from_step"] == 7


@pytest.mark.ci  # ~20-50 s (worker start-ups, training); .ci/run runs it on every landing
def test_failing_runs_are_reported_and_the_rest_finish(ray_instance, tmp_path):
    suite = _suite("faults", ["random", "always-fail", "crash-always"])
    res = _results(run_suite(suite, str(tmp_path), executor="ray", progress=False, retries=1))
    runs = _by_method(res)
    assert runs["random"]["status"] == "done" and "clean" in runs["random"]["conditions"]
    assert set(res["failures"]) == {runs["always-fail"]["run_id"], runs["crash-always"]["run_id"]}
    assert "boom: this run always fails" in res["failures"][runs["always-fail"]["run_id"]]
    assert "WorkerCrashed" in res["failures"][runs["crash-always"]["run_id"]]
    for method in ("always-fail", "crash-always"):
        status = read_json(tmp_path / "_store" / runs[method]["run_id"] / "status.json")
        assert status["state"] == "failed" and status["error"] == res["failures"][runs[method]["run_id"]]
        assert runs[method]["conditions"] == {}
    assert "RuntimeError" in read_json(tmp_path / "_store" / runs["always-fail"]["run_id"] / "status.json")[
        "traceback"]


@pytest.mark.ci  # ~20-50 s (worker start-ups, training); .ci/run runs it on every landing
def test_ctrl_c_leaves_the_store_consistent_and_a_rerun_continues(ray_instance, tmp_path):
    suite = _suite("ctrlc", ["wait-for-release"])
    pid_files = []

    def interrupt_when_training():
        # generous: a Ray worker can take over 30 s to start on a loaded 2-core box (seen beside a
        # reference run); the wait ends as soon as training starts
        deadline = time.time() + 180
        while time.time() < deadline and not pid_files:
            pid_files.extend(tmp_path.glob("_store/*/train/pid"))
            time.sleep(0.05)
        _thread.interrupt_main()

    import signal

    # a background job inherits SIGINT ignored, and then interrupt_main() would do nothing
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    threading.Thread(target=interrupt_when_training, daemon=True).start()
    try:
        with pytest.raises(KeyboardInterrupt):
            run_suite(suite, str(tmp_path), executor="ray", progress=False)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert pid_files, "the run never started training within 180 s"
    train_dir = pid_files[0].parent
    status = read_json(train_dir.parent / "status.json")
    assert status["state"] == "interrupted" and "KeyboardInterrupt" in status["error"]
    assert not (tmp_path / "ctrlc-smoke" / "results.json").exists()
    worker_pid = int(pid_files[0].read_text())
    deadline = time.time() + 10
    while time.time() < deadline and _alive(worker_pid):
        time.sleep(0.1)
    assert not _alive(worker_pid), "the task was cancelled, its worker is gone"

    (train_dir / "release").write_text("")
    res = _results(run_suite(suite, str(tmp_path), executor="ray", progress=False))
    assert res["failures"] == {} and res["runs"][0]["status"] == "done"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead for our purposes
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def _driver_side(store: RunStore, spec: RunSpec, token: str) -> None:
    store.begin(spec)
    (store.run_dir(spec) / "train").mkdir()
    store.set_status(spec, "queued", ray_token=token)


def test_task_writes_only_train_in_the_store(registered, tmp_path):
    """In-process: the task body leaves results to the driver; checkpoints reach the shared train/."""
    from rrl_bench import __version__
    from rrl_bench.run.ray_executor import run_task

    store = RunStore(tmp_path)
    spec = RunSpec(TASK, "wait-for-release", 0, "smoke", "none", __version__)
    _driver_side(store, spec, "tok")
    (store.run_dir(spec) / "train" / "release").write_text("")
    out = run_task(vars(spec), ["clean"], 2, str(tmp_path), "tok", {})
    assert out["error"] is None and out["shared"] is True
    assert set(out["files"]) == {"eval/clean.json", "provenance.json", "policy.safetensors"}
    assert out["status"]["state"] == "done"
    run_dir = store.run_dir(spec)
    assert sorted(p.name for p in run_dir.iterdir()) == ["spec.json", "status.json", "train"]
    assert (run_dir / "train" / "pid").read_text() == str(os.getpid()), "train/ is the store's, via the scratch link"
    assert read_json(run_dir / "status.json")["state"] == "queued", "status is the driver's to write"


def test_task_on_a_node_without_the_store_path_returns_everything(registered, tmp_path):
    from rrl_bench import __version__
    from rrl_bench.run.ray_executor import run_task

    store = RunStore(tmp_path)
    spec = RunSpec(TASK, "random", 0, "smoke", "none", __version__)
    _driver_side(store, spec, "driver-token")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    done = {"eval/other.json": json.dumps({"condition": "other", "metric": "success", "success_rate": 50.0}).encode()}
    out = run_task(vars(spec), ["other", "clean"], 2, str(tmp_path), "another-token", done)
    assert out["error"] is None and out["shared"] is False
    assert set(out["files"]) == {"eval/clean.json", "provenance.json", "policy.safetensors"}, "finished conditions are not redone"
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


def test_one_run_in_two_stores_on_one_node_keeps_two_scratches(registered, tmp_path):
    """Two drivers (two stores, or two test sessions) running the same run id on one node: one
    finishing must not empty the other's scratch (it once did, so a record went missing)."""
    from rrl_bench import __version__
    from rrl_bench.run.ray_executor import run_task

    spec = RunSpec(TASK, "wait-for-release", 0, "smoke", "none", __version__)
    stores = [RunStore(tmp_path / "a"), RunStore(tmp_path / "b")]
    for store in stores:
        _driver_side(store, spec, "tok")
    outs = {}
    first = threading.Thread(target=lambda: outs.setdefault("a", run_task(vars(spec), ["clean"], 2,
                                                                           str(stores[0].root), "tok", {})))
    first.start()
    pid_file = stores[0].run_dir(spec) / "train" / "pid"
    deadline = time.time() + 30
    while not pid_file.exists() and time.time() < deadline:  # a is training in its scratch
        time.sleep(0.05)
    (stores[1].run_dir(spec) / "train" / "release").write_text("")
    outs["b"] = run_task(vars(spec), ["clean"], 2, str(stores[1].root), "tok", {})
    (stores[0].run_dir(spec) / "train" / "release").write_text("")
    first.join(60)
    for name in "ab":
        assert outs[name]["error"] is None, outs[name]["error"]
        assert "eval/clean.json" in outs[name]["files"]


def test_version_mismatch_is_a_clear_error(registered, tmp_path):
    from rrl_bench.run.ray_executor import run_task

    spec = RunSpec(TASK, "random", 0, "smoke", "none", "0.0.0-other")
    out = run_task(vars(spec), ["clean"], 2, str(tmp_path), "tok", {})
    assert out["error"].startswith("VersionMismatch:") and "install the same version" in out["error"]


def test_without_ray_the_cli_says_how_to_install_it(monkeypatch, tmp_path):
    from rrl_bench.cli import main
    from rrl_bench.run.ray_executor import INSTALL_HINT, run_ray

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError
    out = CliRunner().invoke(main, ["run", "--suite", "smoke", "--executor", "ray", "--store", str(tmp_path),
                                    "--encoder-weights", "random"])
    assert out.exit_code != 0
    assert out.output.strip() == "Error: --executor ray needs Ray: pip install 'rrl-bench[ray]'"
    assert INSTALL_HINT in out.output, "preflight and the executor say the same line"
    assert not list(tmp_path.iterdir()), "nothing ran"
    with pytest.raises(ValueError, match=r"pip install 'rrl-bench\[ray\]'"):
        run_ray([], load_suite("smoke"), RunStore(tmp_path), None)


def test_bad_resource_options_fail_before_ray_starts(tmp_path):
    pytest.importorskip("ray")
    from rrl_bench.run.ray_executor import run_ray

    with pytest.raises(ValueError, match="--retries must be >= 0"):
        run_ray([], load_suite("smoke"), RunStore(tmp_path), None, retries=-1)
    with pytest.raises(ValueError, match="--gpus-per-run"):
        run_ray([], load_suite("smoke"), RunStore(tmp_path), None, gpus_per_run=-0.5)


@pytest.mark.slow
def test_real_trainer_killed_mid_run_resumes_to_the_uninterrupted_result(ray_instance, tmp_path):
    """NPG(State), quick profile (checkpoint every 5 iterations): SIGKILL the Ray worker after iteration 6.

    Both executors run with 1 torch thread here (OMP_NUM_THREADS=1 from conftest, and Ray's
    default for a 1-CPU task); with unequal thread counts float sums differ in the last digits.
    """
    import signal

    suite = validate_suite({"name": "kill", "profile": "quick", "tasks": ["adroit/door"], "methods": ["NPG(State)"],
                            "seeds": [0], "conditions": ["clean"], "eval_episodes": 2}, "test")
    killed = []

    def kill_after_the_first_checkpoint():
        deadline = time.time() + 600
        while time.time() < deadline and not killed:
            for curve in (tmp_path / "ray").glob("_store/*/train/curve.csv"):
                status = read_json(curve.parent.parent / "status.json")
                if len(curve.read_text().splitlines()) - 1 >= 6 and status.get("worker_pid"):
                    os.kill(status["worker_pid"], signal.SIGKILL)
                    killed.append(status["worker_pid"])
            time.sleep(0.2)

    threading.Thread(target=kill_after_the_first_checkpoint, daemon=True).start()
    remote = _results(run_suite(suite, str(tmp_path / "ray"), executor="ray", progress=False, retries=2))
    assert killed and remote["failures"] == {}
    local = _results(run_suite(suite, str(tmp_path / "local"), progress=False))
    run_id = local["runs"][0]["run_id"]
    assert read_json(tmp_path / "ray" / "_store" / run_id / "status.json")["attempts"] == 2

    def curve(root):
        text = (root / "_store" / run_id / "train" / "curve.csv").read_text().splitlines()
        header = text[0].split(",")
        keep = [i for i, name in enumerate(header) if not name.endswith("_s")]  # timings differ
        return [[row.split(",")[i] for i in keep] for row in text[1:]]

    assert len(curve(tmp_path / "ray")) == 30
    assert curve(tmp_path / "ray") == curve(tmp_path / "local")
    assert remote["runs"][0]["conditions"]["clean"]["episodes"] == local["runs"][0]["conditions"]["clean"]["episodes"]
