"""Run a suite's runs as Ray tasks, with the driver as the only writer of results.

Who writes what:
- The driver writes spec.json, status.json, eval/<condition>.json, provenance.json (and any
  other file run_one puts in the run directory outside train/).
- A task runs `run_one` in a worker-local scratch store and returns those files' bytes;
  the driver writes them into the run store atomically.
- train/ (checkpoints, learning curve) is the trainer's. When the run store path is visible on
  the worker (a shared filesystem, or a single machine), the scratch run's train/ is a symlink
  to the store's, so checkpoints move through the shared path and a retried run resumes from
  them on any node. When it is not visible, train/ stays in the worker's scratch directory: a
  retry on the same node resumes, one on another node trains again, and only curve.csv comes
  back to the driver.

Faults: Ray re-runs a task whose worker died (`max_retries`); an exception in the run is not
retried (it would fail the same way) and the run is marked failed. Ctrl-C cancels the tasks,
marks unfinished runs "interrupted" and re-raises; a re-run skips what is done.

Progress: a small actor collects each run's latest (phase, done, total) and its attempt starts;
the driver polls it and feeds the ProgressBoard.
"""
from __future__ import annotations

import hashlib
import os
import platform
import shutil
import sys
import tempfile
import time
import traceback
import uuid
from pathlib import Path, PurePosixPath

import rrl_bench
from rrl_bench.core.context import sampler_from_env
from rrl_bench.core.methods import define, defined_methods
from rrl_bench.run.runner import run_one
from rrl_bench.run.shared_inputs import RadSourceInput, shared_inputs
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import atomic_write_bytes, read_json
from rrl_bench.run.suites import Suite

INSTALL_HINT = "--executor ray needs Ray: pip install 'rrl-bench[ray]'"
_DRIVER_FILES = ("spec.json", "status.json")  # the driver writes these itself
_POLL_SECONDS = 0.5


def _import_ray():
    try:
        import ray
    except ImportError:
        raise ValueError(INSTALL_HINT) from None
    return ray


class ProgressSink:
    """Ray actor: latest progress and attempt starts per run, drained by the driver."""

    def __init__(self):
        self.latest: dict[str, tuple] = {}
        self.starts: dict[str, list] = {}

    def put(self, run_id: str, phase: str, done: int, total: int) -> None:
        self.latest[run_id] = (phase, done, total)

    def started(self, run_id: str, node: str, pid: int) -> None:
        self.starts.setdefault(run_id, []).append((node, pid))

    def drain(self) -> tuple[dict, dict]:
        latest, self.latest = self.latest, {}
        starts, self.starts = self.starts, {}
        return latest, starts


def _throttled(sink, run_id: str, every: float = 0.5):
    last = [0.0]

    def progress(label, phase, done, total):
        now = time.monotonic()
        if done >= total or now - last[0] >= every:
            last[0] = now
            sink.put.remote(run_id, phase, done, total)

    return progress


SHARED_CACHES = ("_demos", "_vae")  # store-level caches every run reads


def _scratch_root(store_root: str, run_id: str) -> Path:
    """A run's worker-local scratch store, one per (store, run): two suites on one node that share
    a run id but write to different stores (two drivers, two test sessions) must not empty each
    other's scratch; a retry, or a resumed driver on the same store, finds its own checkpoint."""
    store = hashlib.sha256(str(store_root).encode()).hexdigest()[:12]
    return Path(tempfile.gettempdir()) / "rrl-bench-ray" / store / run_id


def run_task(spec_fields: dict, conditions: list[str], eval_episodes: int, store_root: str, token: str,
             done_files: dict[str, bytes], device: str = "cpu", threads: int = 1, sink=None,
             sampler: str | None = None, methods: tuple = ()) -> dict:
    """The body of one Ray task (plain function: tests call it in-process).

    Writes nothing in the run store except under train/ (and only when the store is shared);
    returns the run directory's other files for the driver to write.
    """
    spec = RunSpec(**spec_fields)
    for method in methods:  # the suite's [[method]] definitions: a worker process starts without them
        define(method)
    if sink is not None:
        sink.started.remote(spec.run_id, platform.node(), os.getpid())
    out = {"files": {}, "status": {}, "error": None, "traceback": None, "node": platform.node(),
           "worker_pid": os.getpid(), "shared": False}
    if spec.code_version != rrl_bench.__version__:
        out["error"] = (f"VersionMismatch: worker on {platform.node()} has rrl-bench {rrl_bench.__version__}, "
                        f"the run needs {spec.code_version}; install the same version on every node")
        return out

    shared_dir = RunStore(store_root).run_dir(spec)
    try:
        shared = read_json(shared_dir / "status.json").get("ray_token") == token
    except (OSError, ValueError):
        shared = False
    out["shared"] = shared
    scratch = _scratch_root(store_root, spec.run_id)
    run_dir = RunStore(scratch).run_dir(spec)
    _reset_scratch(run_dir, keep_train=not shared)
    if shared:
        (shared_dir / "train").mkdir(parents=True, exist_ok=True)
        (run_dir / "train").symlink_to((shared_dir / "train").resolve(), target_is_directory=True)
        for cache in SHARED_CACHES:  # the demo sets and VAEs the driver prepared (rrl_bench.run.shared_inputs)
            link, target = scratch / cache, Path(store_root).resolve() / cache
            target.mkdir(parents=True, exist_ok=True)
            if not link.is_symlink():
                link.symlink_to(target, target_is_directory=True)
    for rel, data in done_files.items():  # finished conditions: run_one skips them
        atomic_write_bytes(run_dir / rel, data)

    progress = _throttled(sink, spec.run_id) if sink is not None else None
    try:
        for need in shared_inputs(spec):  # the driver left these to the task: trained on its device
            if isinstance(need, RadSourceInput):
                need.build(scratch, 1, progress=False, device=device, threads=threads)
        run_one(spec, conditions, eval_episodes, str(scratch), progress=progress, device=device, threads=threads,
                sampler=sampler)
    except Exception as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
        out["traceback"] = traceback.format_exc(limit=8)
        if not (run_dir / "status.json").exists():  # failed before run_one began (a RAD source)
            RunStore(scratch).set_status(spec, "failed", error=out["error"], traceback=out["traceback"])
    out["status"] = read_json(run_dir / "status.json")
    for path in _result_files(run_dir):
        rel = path.relative_to(run_dir).as_posix()
        data = path.read_bytes()  # bytes: a run's policy file is binary
        if done_files.get(rel) != data:
            out["files"][rel] = data
    if not shared and (run_dir / "train" / "curve.csv").exists():
        out["files"]["train/curve.csv"] = (run_dir / "train" / "curve.csv").read_bytes()
    if shared or out["error"] is None:
        _reset_scratch(run_dir, keep_train=False)
        shutil.rmtree(scratch, ignore_errors=True)
    return out


def _result_files(run_dir: Path) -> list[Path]:
    """Files of a run directory that the driver writes: all but train/, spec.json, status.json and temp files."""
    files = []
    for child in run_dir.iterdir():
        if child.name == "train" or child.name in _DRIVER_FILES:
            continue
        files.extend([child] if child.is_file() else [p for p in child.rglob("*") if p.is_file()])
    return sorted(p for p in files if not p.name.startswith("."))


def _reset_scratch(run_dir: Path, keep_train: bool) -> None:
    """Empty a scratch run directory (left over by a worker that died), keeping train/ if asked."""
    train = run_dir / "train"
    if train.is_symlink():
        train.unlink()
    if run_dir.exists():
        for child in run_dir.iterdir():
            if keep_train and child.name == "train":
                continue
            shutil.rmtree(child) if child.is_dir() and not child.is_symlink() else child.unlink()
    run_dir.mkdir(parents=True, exist_ok=True)


def _safe_rel(rel: str) -> str:
    path = PurePosixPath(rel)
    if path.is_absolute() or ".." in path.parts or not path.parts:
        raise ValueError(f"worker returned a file outside its run directory: {rel!r}")
    return rel


class _Driver:
    """Submits tasks, writes what comes back, keeps status.json truthful."""

    def __init__(self, ray, suite: Suite, store: RunStore, board, sink, retries: int):
        self.ray, self.suite, self.store, self.board, self.sink = ray, suite, store, board, sink
        self.retries = retries
        self.conditions = list(suite.conditions)
        self.failures: dict[str, str] = {}
        self.pending: dict = {}  # ObjectRef -> RunSpec
        self.attempts: dict[str, int] = {}

    def submit(self, remote, spec: RunSpec, options: dict, device: str, threads: int) -> None:
        run_dir = self.store.begin(spec)  # checks spec.json against the hash
        (run_dir / "train").mkdir(parents=True, exist_ok=True)
        token = uuid.uuid4().hex
        self.store.set_status(spec, "queued", executor="ray", ray_token=token, pid=os.getpid(), error=None)
        done_files = {f"eval/{c}.json": self.store.eval_path(spec, c).read_bytes()
                      for c in self.conditions if self.store.eval_path(spec, c).exists()}
        ref = remote.options(**options).remote(
            {k: getattr(spec, k) for k in spec.__dataclass_fields__}, self.conditions, self.suite.eval_episodes,
            str(self.store.root.resolve()), token, done_files, device, threads, self.sink, sampler_from_env(),
            tuple(defined_methods().values()))
        self.pending[ref] = spec

    def poll(self) -> None:
        if self.sink is None:
            return
        try:
            latest, starts = self.ray.get(self.sink.drain.remote(), timeout=30)
        except self.ray.exceptions.RayError as exc:  # progress is a convenience: lose it, keep the runs
            print(f"warning: progress actor lost ({type(exc).__name__}); continuing without progress",
                  file=sys.stderr)
            self.sink = None
            return
        live = {s.run_id: s for s in self.pending.values()}
        for run_id, seen in starts.items():
            if run_id in live:
                self.attempts[run_id] = self.attempts.get(run_id, 0) + len(seen)
                node, pid = seen[-1]
                self.store.set_status(live[run_id], "running", node=node, worker_pid=pid,
                                      attempts=self.attempts[run_id])
        for run_id, (phase, done, total) in latest.items():
            if run_id in live:
                self.board.update(live[run_id].label, phase, done, total)

    def finish(self, ref) -> None:
        spec = self.pending[ref]
        try:
            result = self.ray.get(ref)
        except self.ray.exceptions.RayError as exc:  # worker died past its retries, node lost, ...
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            result = {"error": f"{type(exc).__name__}: {first} (retries: {self.retries})", "files": {}, "status": {}}
        for rel, data in result["files"].items():
            atomic_write_bytes(self.store.run_dir(spec) / _safe_rel(rel), data)
        where = {k: result[k] for k in ("node", "worker_pid", "shared") if k in result}
        if result["error"]:
            self.failures[spec.run_id] = result["error"]
            self.store.set_status(spec, "failed", error=result["error"], traceback=result.get("traceback"), **where)
        else:
            worker = result["status"]
            times = {k: worker[k] for k in ("finished", "last_train_seconds", "evaluated") if k in worker}
            self.store.set_status(spec, "done", **{"finished": time.time(), **times}, error=None, **where)
        del self.pending[ref]
        self.board.finish(spec.label)

    def interrupt(self) -> None:
        for ref, spec in self.pending.items():
            self.ray.cancel(ref, force=True)
            self.store.set_status(spec, "interrupted", error="KeyboardInterrupt: the driver was interrupted")
        self.pending.clear()


def _warn_if_unschedulable(ray, cpus: float, gpus: float) -> None:
    nodes = [n.get("Resources", {}) for n in ray.nodes() if n.get("Alive")]
    if not any(r.get("CPU", 0) >= cpus and r.get("GPU", 0) >= gpus for r in nodes):
        print(f"warning: no Ray node offers {cpus:g} CPU and {gpus:g} GPU now; the runs wait until one joins "
              "(Ctrl-C to stop)", file=sys.stderr)


def run_ray(todo: list[RunSpec], suite: Suite, store: RunStore, board, address: str | None = None,
            cpus_per_run: float = 1.0, gpus_per_run: float = 0.0, retries: int = 2) -> dict[str, str]:
    """Run specs as Ray tasks; returns {run_id: error} for runs that failed."""
    ray = _import_ray()
    if retries < 0:
        raise ValueError(f"--retries must be >= 0 (got {retries})")
    if cpus_per_run < 0 or gpus_per_run < 0:
        raise ValueError("--cpus-per-run and --gpus-per-run must be >= 0")
    if not todo:
        return {}
    started_here = not ray.is_initialized()
    if started_here:
        # no address: Ray joins a `ray start` cluster on this machine if there is one, else starts a
        # local instance; "auto", host:port or ray://host:10001 joins that cluster
        ray.init(address=address) if address else ray.init(include_dashboard=False)
    driver = sink = None
    try:
        _warn_if_unschedulable(ray, cpus_per_run, gpus_per_run)
        sink = ray.remote(num_cpus=0)(ProgressSink).remote()
        remote = ray.remote(run_task)
        options = {"num_cpus": cpus_per_run, "num_gpus": gpus_per_run, "max_retries": retries,
                   "retry_exceptions": False}
        device = "cuda" if gpus_per_run > 0 else "cpu"
        threads = max(1, int(round(cpus_per_run)))
        driver = _Driver(ray, suite, store, board, sink, retries)
        for spec in todo:
            driver.submit(remote, spec, options, device, threads)
        while driver.pending:
            ready, _ = ray.wait(list(driver.pending), num_returns=1, timeout=_POLL_SECONDS)
            driver.poll()
            for ref in ready:
                driver.finish(ref)
        return driver.failures
    except KeyboardInterrupt:
        if driver is not None:
            driver.interrupt()
        raise
    finally:
        if sink is not None:
            try:
                ray.kill(sink)
            except Exception:  # already gone with its node
                pass
        if started_here:
            ray.shutdown()
