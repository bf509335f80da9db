"""Run a suite: expand the grid, skip finished runs, run the rest, join results.json.

The local executor runs in-process with --workers 1 and in a spawn process pool
otherwise; the Ray executor (rrl_bench.run.ray_executor) reuses the same run_one.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import platform
import queue
import subprocess
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing.managers import SyncManager
from pathlib import Path

from tqdm import tqdm

import rrl_bench
from rrl_bench.util.procs import die_with_parent, worker_init
from rrl_bench.core.context import sampler_from_env, threads_from_env
from rrl_bench.core.methods import define, defined_methods, get_method
from rrl_bench.util.progress import on_terminal
from rrl_bench.run.runner import collect, run_one
from rrl_bench.run.shared_inputs import prepare
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import atomic_write_json, is_store_error
from rrl_bench.run.suites import RunSelection, Suite, define_methods


def run_weights(encoder: str | None, encoder_weights: str) -> str:
    """The weights label a run's encoder gets from the suite's --encoder-weights value."""
    from rrl_bench.encoders import ENCODERS
    from rrl_bench.encoders.frozen import plugin_weights_label
    from rrl_bench.encoders.weights import weights_for, weights_kind, weights_label

    if encoder is None:
        return "none"
    weights = weights_for(encoder_weights, encoder)  # "resnet34=random": per-encoder choices
    if encoder not in ENCODERS and weights_kind(weights) == "imagenet":
        return plugin_weights_label(encoder)  # a plug-in's own weights, named by their content
    # RRL(VAE) trains its own encoder: the option never reaches it, its label says so
    return weights_label(encoder, weights)


def expand(suite: Suite, encoder_weights: str) -> list[RunSpec]:
    from rrl_bench.run.identity import identity_hash, resolve

    define_methods(suite)
    specs = []
    for task in suite.tasks:
        for method in suite.methods:
            weights = run_weights(get_method(method).encoder, encoder_weights)
            for seed in suite.seeds:
                identity = identity_hash(resolve(task, method, seed, suite.profile, weights))
                specs.append(RunSpec(task, method, seed, suite.profile, weights, rrl_bench.__version__, identity))
    return specs


class ProgressBoard:
    """An overall bar plus one bar per active run, fed by (label, phase, done, total) messages.

    Bars on a terminal only; written to a file or a CI log, it prints one line per finished run.
    """

    def __init__(self, total_runs: int, enabled: bool = True):
        self.lines = enabled and not on_terminal()
        self.enabled = enabled and not self.lines
        self.total, self.finished, self.start = total_runs, 0, time.perf_counter()
        self.overall = tqdm(total=total_runs, desc="suite", unit="run", position=0, disable=not self.enabled)
        self.bars: dict[str, tqdm] = {}

    def update(self, label: str, phase: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        bar = self.bars.get(label)
        if bar is None:
            bar = self.bars[label] = tqdm(total=total, desc=label, position=len(self.bars) + 1, leave=False)
        bar.set_postfix_str(phase, refresh=False)
        bar.total = total
        bar.n = done
        bar.refresh()

    def finish(self, label: str) -> None:
        self.finished += 1
        if self.lines:
            print(f"[{self.finished}/{self.total}] {label} finished ({time.perf_counter() - self.start:.0f} s into "
                  "the suite)", file=sys.stderr, flush=True)
        bar = self.bars.pop(label, None)
        if bar is not None:
            bar.close()
        self.overall.update(1)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()
        self.overall.close()


def _queue_progress(q):
    return lambda label, phase, done, total: q.put((label, phase, done, total))


def _pool_run(spec, conditions, episodes, root, q, threads, sampler, methods=()):
    for method in methods:  # the suite's [[method]] definitions: a spawned worker starts without them
        define(method)
    try:  # workers share the cores (threads each), not oversubscribe them
        return run_one(spec, conditions, episodes, root, progress=_queue_progress(q), threads=threads, sampler=sampler)
    except KeyboardInterrupt:  # Ctrl-C, or the driver died: run_one marked the run interrupted
        os._exit(130)  # leave now; a pool worker would otherwise go on to the next queued run


def run_threads(workers: int) -> int | None:
    """Each run's CPU share under the local executor: RRL_BENCH_THREADS if the user set it (read
    here, where runs start), else the cores split over the pool's workers (None: one run at a
    time, nothing to split)."""
    share = threads_from_env()
    return share or (max(1, (os.cpu_count() or 1) // workers) if workers > 1 else None)


def run_local(todo: list[RunSpec], suite: Suite, store: RunStore, workers: int, board: ProgressBoard) -> dict[str, str]:
    """Run specs; returns {run_id: error} for runs that failed (the rest of the suite still runs)."""
    failures = {}
    args = (list(suite.conditions), suite.eval_episodes, str(store.root))
    if workers <= 1:
        for spec in todo:
            try:
                run_one(spec, *args, progress=board.update, threads=threads_from_env(), sampler=sampler_from_env())
            except Exception as exc:
                if is_store_error(exc):  # every later run would fail the same way
                    raise
                failures[spec.run_id] = f"{type(exc).__name__}: {exc}"
            board.finish(spec.label)
        return failures
    ctx = mp.get_context("spawn")  # fork would share GL contexts and torch threads
    manager = SyncManager(ctx=ctx)
    manager.start(die_with_parent, (os.getpid(),))
    with manager:
        q = manager.Queue()
        stop = threading.Event()

        def pump():
            while not stop.is_set():
                try:
                    board.update(*q.get(timeout=0.2))
                except queue.Empty:
                    pass

        thread = threading.Thread(target=pump, daemon=True)
        thread.start()
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_init,
                                 initargs=(os.getpid(),)) as pool:
            threads = run_threads(workers)
            methods = tuple(defined_methods().values())
            futures = {pool.submit(_pool_run, spec, *args, q, threads, sampler_from_env(), methods): spec
                       for spec in todo}
            try:
                for fut in as_completed(futures):
                    spec = futures[fut]
                    try:
                        fut.result()
                    except Exception as exc:
                        if is_store_error(exc):  # every later run would fail the same way
                            pool.shutdown(wait=False, cancel_futures=True)
                            raise
                        failures[spec.run_id] = f"{type(exc).__name__}: {exc}"
                    board.finish(spec.label)
            except KeyboardInterrupt:
                pool.shutdown(wait=False, cancel_futures=True)  # start no queued run
                raise
        stop.set()
        thread.join()
    return failures


def provenance() -> dict:
    import mujoco
    import numpy
    import torch

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).parent, timeout=5).stdout.strip() or None
    except (OSError, subprocess.TimeoutExpired):
        commit = None
    return {"code_version": rrl_bench.__version__, "git_commit": commit, "python": platform.python_version(),
            "mujoco": mujoco.__version__, "torch": torch.__version__, "numpy": numpy.__version__,
            "device": platform.processor() or platform.machine(), "host": platform.node()}


def parse_workers(value: str | int) -> int:
    """--workers: a positive count, or "auto" (one per core, at most one per 2 GiB of memory)."""
    if str(value).strip().lower() == "auto":
        cores = os.cpu_count() or 1
        try:
            mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2 ** 30
        except (ValueError, OSError):
            mem_gib = 2.0 * cores
        return max(1, min(cores, int(mem_gib // 2)))
    try:
        n = int(value)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"--workers must be a positive integer or auto, got {value!r}")
    return n


def run_suite(suite: Suite, store_root: str = "runs", workers: int = 1, encoder_weights: str = "imagenet",
              executor: str = "local", progress: bool = True, collect_only: bool = False,
              selection: RunSelection = RunSelection(), **executor_options) -> Path:
    """Run what is not done yet of the selected runs (nothing with collect_only) and write the
    whole suite's results.json."""
    store = RunStore(store_root)
    specs = expand(suite, encoder_weights)
    chosen = [s for s in specs if selection.selects(s.task, s.method, s.seed)]
    conditions = list(suite.conditions)
    todo = [] if collect_only else [s for s in chosen if not store.is_done(s, conditions, suite.eval_episodes)]
    board = ProgressBoard(len(chosen), enabled=progress)
    board.overall.update(len(chosen) - len(todo))
    workers = max(1, min(parse_workers(workers), len(todo)))
    t0 = time.time()
    try:
        # once, before runs fan out; a Ray task trains a Fixed RAD source where it runs (its device)
        prepare(todo, store.root, workers=workers, progress=progress, threads=run_threads(workers),
                rad_sources=executor == "local")
        if executor == "local":
            failures = run_local(todo, suite, store, workers, board)
        elif executor == "ray":
            from rrl_bench.run.ray_executor import run_ray

            failures = run_ray(todo, suite, store, board, **executor_options)
        else:
            raise ValueError(f"unknown executor {executor!r} (allowed: local, ray)")
    finally:
        board.close()
    results = {
        "suite": suite.name, "suite_id": suite.suite_id, "profile": suite.profile,
        "conditions": conditions, "eval_episodes": suite.eval_episodes, "encoder_weights": encoder_weights,
        "provenance": provenance(), "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "wall_seconds": time.time() - t0, "runs_executed": len(todo),
        "failures": failures, "runs": [collect(store, s, conditions) for s in specs],
        **({"saliency": suite.saliency} if suite.saliency else {}),  # the report draws attention maps
        # the suite's own methods, so a report in another process knows them (report.load defines them)
        **({"defined_methods": {m.id: m.definition() for m in suite.defined}} if suite.defined else {}),
    }
    out = store.suite_dir(suite.suite_id) / "results.json"
    atomic_write_json(out, results)
    return out
