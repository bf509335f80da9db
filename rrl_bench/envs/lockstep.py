"""Envs stepped in lockstep groups, in the driver or in worker processes; the sampler layouts.

Every pixel sampler (DAPG-family training, evaluation, demo replay) has the same stages
per step: physics, render (Mesa llvmpipe on a CPU: the largest cost), encode (torch, in
the driver) and the policy (in the driver). Two layouts run them:

    simple      one group of N envs. Each step every env steps and renders (in the
                driver, or split across worker processes), then the driver encodes the
                batch and acts. The stages run one after another.
    overlapped  two groups of N envs, each split across W worker processes. While the
                workers step and render one group, the driver encodes the other group's
                frames and computes its actions (double-buffered lockstep).

Work comes in chunks (N episodes started together, e.g. trajectories 0..N-1 of an
iteration), each written as a coroutine that yields ("reset", seeds) or ("step",
actions) and is sent the group's results. A chunk runs through the same code and with
the same batch in both layouts; the overlapped one only interleaves two chunks, so
paths are identical (tested). The driver's torch threads are never changed here (they
change EfficientNet-Lite0's features in the last bits), only where envs live and how
many threads Mesa renders with in the workers.

Choose with RRL_BENCH_SAMPLER (`simple`, `overlapped`, `auto`, plus `,workers=W`,
`,render_threads=T`), which the executors read once where runs start and hand down in the
run context; `auto` picks from the run's core share (`auto_layout`).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
import traceback
from dataclasses import asdict, dataclass, replace
from multiprocessing.connection import wait
from typing import Generator, Iterable

import numpy as np

LAYOUT_ENV = "RRL_BENCH_SAMPLER"
KINDS = ("simple", "overlapped")


class EnvWorkerError(RuntimeError):
    """An env worker process raised or died; the pool is closed when this is raised."""


# -- layouts -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Layout:
    kind: str = "simple"  # "simple" | "overlapped"
    workers: int = 0  # env worker processes (0: envs in the driver; simple only)
    render_threads: int | None = None  # LP_NUM_THREADS in the workers (None: Mesa's default, one per core)
    source: str = "default"  # where the choice came from: default | auto | RRL_BENCH_SAMPLER | argument

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"sampler layout must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.workers < 0 or (self.kind == "overlapped" and self.workers < 1):
            raise ValueError(f"sampler layout {self.kind!r} needs workers >= {int(self.kind == 'overlapped')}, "
                             f"got {self.workers}")
        if self.render_threads is not None and self.render_threads < 0:
            raise ValueError(f"render_threads must be >= 0, got {self.render_threads}")

    @property
    def groups(self) -> int:
        return 2 if self.kind == "overlapped" else 1

    def describe(self, n_envs: int) -> dict:
        """Provenance record: the layout, where envs live, and the threads around them."""
        import torch

        envs = self.groups * int(n_envs)
        return {**asdict(self), "groups": self.groups, "envs_per_group": int(n_envs),
                "envs_per_worker": -(-envs // self.workers) if self.workers else 0,
                "driver_torch_threads": torch.get_num_threads(), "cores": os.cpu_count()}

    def spec(self) -> str:
        text = f"{self.kind},workers={self.workers}"
        return text + (f",render_threads={self.render_threads}" if self.render_threads is not None else "")


def core_budget() -> int:
    """Cores a run may use when it was given no share (`cores`): every core of the machine."""
    return os.cpu_count() or 1


def auto_layout(cores: int | None = None) -> Layout:
    """The default for a run with `cores` cores (default: core_budget()), chosen by `rrl-bench
    bench sampler` (README: sampler). One core: nothing runs side by side, so the simple layout
    in the driver. Otherwise overlapped, one render worker per core, each rendering in its own
    thread (LP_NUM_THREADS=0: measured fastest; at 1, every frame waits for a hand-off to Mesa's
    one raster thread, 2.5x slower on busy cores)."""
    cores = int(cores or core_budget())
    if cores < 2:
        return Layout("simple", 0, None, "auto")
    return Layout("overlapped", cores, 0, "auto")


def parse_layout(text: str, cores: int | None = None, source: str = "argument") -> Layout:
    """'simple' | 'overlapped' | 'auto', optionally followed by ',workers=W' and ',render_threads=T'."""
    head, *items = [part.strip() for part in str(text).split(",") if part.strip()] or ["auto"]
    head = head.lower()
    if head not in (*KINDS, "auto"):
        raise ValueError(f"sampler layout {text!r}: start with simple, overlapped or auto")
    base = auto_layout(cores) if head == "auto" else Layout(head, 0 if head == "simple" else int(cores or core_budget()),
                                                              None if head == "simple" else 0)
    fields = {}
    for item in items:
        key, sep, value = (s.strip() for s in item.partition("="))
        if not sep or key not in ("workers", "render_threads"):
            raise ValueError(f"sampler layout {text!r}: options are workers=W and render_threads=T, got {item!r}")
        try:
            fields[key] = None if value.lower() in ("default", "none") else int(value)
        except ValueError:
            raise ValueError(f"sampler layout {text!r}: {key} must be an integer, got {value!r}") from None
    return replace(base, **fields, source=source)


MIN_FRAMES = 1000  # below this many frames, starting workers (~1-2 s of CPU each) costs more than it saves


def choose_layout(pixels: bool = True, workers: int = 0, cores: int | None = None, frames: int | None = None,
                  chunks: int | None = None, override: str | None = None) -> Layout:
    """The layout a sampler uses: `override` if given (a user's RRL_BENCH_SAMPLER, as given; the
    run context carries it); else, for pixels, auto on `cores` (the run's share), narrowed to what
    the work can use: fewer than MIN_FRAMES `frames` in all stays in the driver, and one chunk at
    a time (`chunks` == 1: nothing to interleave) renders in the workers without a second group.
    For state (no frames) the simple layout with `workers`, a config's own choice."""
    if override:
        return parse_layout(override, cores, source=LAYOUT_ENV)
    if not pixels:
        return Layout("simple", int(workers), None, "default")
    layout = auto_layout(cores)
    if frames is not None and frames < MIN_FRAMES:
        return Layout("simple", 0, None, "auto")
    if layout.kind == "overlapped" and chunks is not None and chunks <= 1:
        return replace(layout, kind="simple")
    return layout


# -- the env pool --------------------------------------------------------------------------
def _step(env, action):
    obs, reward, terminated, truncated, info = env.step(action)
    return obs, reward, terminated, truncated, info["success"]


def _run(envs, cmd, payload):
    if cmd == "reset":
        return [env.reset(seed=s) for env, s in zip(envs, payload)]
    if cmd == "step":
        return [_step(env, a) for env, a in zip(envs, payload)]
    raise ValueError(f"unknown env command {cmd!r}")


def _worker(conn, parent_pid: int, make_kwargs: dict, counts: list[int], render_threads: int | None) -> None:
    """Holds counts[g] envs of each group g; answers (cmd, g, payload) with ("ok" | "error", g, result)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle; it closes the pool
    from rrl_bench.util.procs import die_with_parent

    die_with_parent(parent_pid)
    if render_threads is not None:
        os.environ["LP_NUM_THREADS"] = str(render_threads)  # read when the first GL context is made
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    g = -1
    try:
        from rrl_bench.envs.factory import make

        groups = [[make(**make_kwargs) for _ in range(n)] for n in counts]
        conn.send(("ok", -1, os.getpid()))
        while True:
            cmd, g, payload = conn.recv()
            if cmd == "close":
                break
            if cmd == "seconds":
                conn.send(("ok", g, [dict(env.seconds) for envs in groups for env in envs]))
            else:
                conn.send(("ok", g, _run(groups[g], cmd, payload)))
        for envs in groups:
            for env in envs:
                env.close()
    except (EOFError, BrokenPipeError, KeyboardInterrupt):  # the driver went away
        return
    except BaseException as exc:  # noqa: BLE001 -- reported to the driver, which raises it once
        try:
            conn.send(("error", g, f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
        except (OSError, BrokenPipeError):
            pass
    finally:
        conn.close()


class LockstepPool:
    """`groups` groups of `n_envs` envs each; group g's envs are split across the workers.

    send(g, cmd, payload) starts a command on group g (payload: one seed or action per
    env, possibly fewer than n_envs: the rest of the group idles); recv(g) waits for it.
    With workers=0 the envs live in the driver and send runs the command at once.
    """

    def __init__(self, make_kwargs: dict, n_envs: int, groups: int = 1, workers: int = 0,
                 render_threads: int | None = None):
        self.n_envs, self.groups, self.workers = int(n_envs), int(groups), int(workers)
        self.closed = False
        self._done: dict[int, list] = {}
        if self.workers <= 0:
            from rrl_bench.envs.factory import make

            self.local = [[make(**make_kwargs) for _ in range(self.n_envs)] for _ in range(self.groups)]
            self.conns, self.procs, self.slices = [], [], []
            return
        self.local = []
        split = [s for s in np.array_split(np.arange(self.n_envs), min(self.workers, self.n_envs)) if len(s)]
        self.slices = [slice(int(s[0]), int(s[-1]) + 1) for s in split]  # the same envs of every group
        ctx = mp.get_context("spawn")  # fork would share GL contexts and torch threads
        self.conns, self.procs = [], []
        self._inbox: list[dict[int, tuple]] = []
        try:
            for sl in self.slices:
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_worker, args=(child, os.getpid(), make_kwargs,
                                                         [sl.stop - sl.start] * self.groups, render_threads),
                                   daemon=True, name=f"rrl-bench-env-{len(self.procs)}")
                proc.start()
                child.close()
                self.conns.append(parent)
                self.procs.append(proc)
                self._inbox.append({})
            for w in range(len(self.conns)):  # every worker built its envs (in parallel), or one error
                self._receive(w, -1, "start")
        except BaseException:
            self.close()
            raise

    # -- commands ------------------------------------------------------------------------
    def send(self, g: int, cmd: str, payload) -> None:
        payload = list(payload)
        if len(payload) > self.n_envs:
            raise ValueError(f"{len(payload)} {cmd} items for a group of {self.n_envs} envs")
        if self.local:
            self._done[g] = _run(self.local[g], cmd, payload)
            return
        for w, (conn, sl) in enumerate(zip(self.conns, self.slices)):
            try:
                conn.send((cmd, g, payload[sl]))
            except (BrokenPipeError, OSError):
                self._receive(w, g, cmd)  # reports the worker's own error or its death

    def recv(self, g: int) -> list:
        if self.local:
            return self._done.pop(g)
        return [r for w in range(len(self.conns)) for r in self._receive(w, g, "command")]

    def call(self, g: int, cmd: str, payload) -> list:
        self.send(g, cmd, payload)
        return self.recv(g)

    def seconds(self) -> list[dict]:
        """Per-env cost counters (simulate, render), every group."""
        if self.local:
            return [dict(env.seconds) for envs in self.local for env in envs]
        for conn in self.conns:
            conn.send(("seconds", -2, None))
        return [s for w in range(len(self.conns)) for s in self._receive(w, -2, "seconds")]

    def _receive(self, w: int, g: int, what: str):
        """Worker w's answer for group g (answers for other groups are kept for their recv)."""
        inbox, conn, proc = self._inbox[w], self.conns[w], self.procs[w]
        while g not in inbox:
            ready = wait([conn, proc.sentinel])
            if conn in ready or conn.poll():
                try:
                    status, tag, result = conn.recv()
                except (EOFError, OSError):
                    status, tag, result = "dead", g, None
            else:
                status, tag, result = "dead", g, None
            if status != "ok":
                self._fail(w, what, status, result)
            inbox[tag] = result
        return inbox.pop(g)

    def _fail(self, w: int, what: str, status: str, text: str | None):
        proc = self.procs[w]
        if status == "dead":
            proc.join(timeout=2)
            code = proc.exitcode
            message = f"env worker {w} (pid {proc.pid}) died during {what} (exit code {code})"
            detail = None
        else:
            first, _, detail = (text or "").partition("\n")
            message = f"env worker {w} (pid {proc.pid}) failed during {what}: {first}"
        self.close(force=True)
        err = EnvWorkerError(message)
        if detail:
            err.add_note(f"worker traceback:\n{detail.rstrip()}")
        raise err

    def close(self, force: bool = False) -> None:
        if self.closed:
            return
        self.closed = True
        for envs in self.local:
            for env in envs:
                env.close()
        for conn in self.conns:
            if not force:
                try:
                    conn.send(("close", -3, None))
                except (BrokenPipeError, OSError):
                    pass
        for proc in self.procs:
            proc.join(timeout=0.2 if force else 10)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5)
        for conn in self.conns:
            conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close(force=exc[0] is not None)


def pool_for(layout: Layout, make_kwargs: dict, n_envs: int) -> LockstepPool:
    return LockstepPool(make_kwargs, n_envs, layout.groups, layout.workers, layout.render_threads)


# -- running chunks ------------------------------------------------------------------------
Chunk = Generator[tuple, list, object]


def run_chunks(pool: LockstepPool, chunks: Iterable[Chunk]) -> list:
    """Drive chunk coroutines over the pool's groups, round robin; their return values, in order.

    A chunk yields (cmd, payload) and is sent the group's results. With one group the
    chunks run one after another. With two, while the workers run one group's command,
    the driver runs the other chunk's code up to its next yield (encode and act).
    """
    source = iter(enumerate(chunks))
    active: dict[int, tuple[int, Chunk]] = {}
    out: dict[int, object] = {}

    def start(g: int) -> None:
        item = next(source, None)
        if item is not None:
            i, chunk = item
            pool.send(g, *next(chunk))
            active[g] = (i, chunk)

    try:
        for g in range(pool.groups):
            start(g)
        while active:
            for g in sorted(active):
                i, chunk = active[g]
                results = pool.recv(g)
                try:
                    command = chunk.send(results)
                except StopIteration as stop:
                    out[i] = stop.value
                    del active[g]
                    start(g)
                    continue
                pool.send(g, *command)
    finally:
        for _, chunk in active.values():
            chunk.close()
    return [out[i] for i in sorted(out)]


# -- a generator in a worker process (demo replay) -----------------------------------------
def _prefetch_worker(q, parent_pid: int, fn, args, kwargs, render_threads) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from rrl_bench.util.procs import die_with_parent

    die_with_parent(parent_pid)
    if render_threads is not None:
        os.environ["LP_NUM_THREADS"] = str(render_threads)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        for item in fn(*args, **kwargs):
            q.put(("item", item))  # blocks once `depth` items wait for the consumer
        q.put(("done", None))
    except KeyboardInterrupt:
        return
    except BaseException as exc:  # noqa: BLE001
        q.put(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
    finally:
        q.close()
        q.join_thread()


class Prefetch:
    """Iterate fn(*args, **kwargs) in a worker process, up to `depth` items ahead of the consumer.

    The items are the same, in the same order, as iterating fn in the driver; the worker
    produces the next ones (e.g. renders batches of frames) while the driver uses this one.
    The worker starts at construction; close() (or the end) stops it.
    """

    def __init__(self, fn, *args, render_threads: int | None = None, depth: int = 4, **kwargs):
        ctx = mp.get_context("spawn")
        self.queue = ctx.Queue(maxsize=max(1, int(depth)))
        self.proc = ctx.Process(target=_prefetch_worker, args=(self.queue, os.getpid(), fn, args, kwargs,
                                                               render_threads), daemon=True, name="rrl-bench-prefetch")
        self.proc.start()
        self.finished = False

    def __iter__(self):
        return self

    def __next__(self):
        import queue as _queue

        while not self.finished:
            try:
                kind, item = self.queue.get(timeout=0.5)
            except _queue.Empty:
                if self.proc.is_alive():
                    continue
                try:  # it may have put its last message just before exiting
                    kind, item = self.queue.get(timeout=0.5)
                except _queue.Empty:
                    self.close()
                    raise EnvWorkerError(f"prefetch worker (pid {self.proc.pid}) died "
                                         f"(exit code {self.proc.exitcode})") from None
            if kind == "item":
                return item
            self.close()
            if kind == "error":
                first, _, detail = item.partition("\n")
                err = EnvWorkerError(f"prefetch worker (pid {self.proc.pid}) failed: {first}")
                err.add_note(f"worker traceback:\n{detail.rstrip()}")
                raise err
        raise StopIteration

    def close(self) -> None:
        if self.finished:
            return
        self.finished = True
        self.proc.join(timeout=0.5)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(timeout=5)
        self.queue.cancel_join_thread()
        self.queue.close()


__all__ = ["Layout", "auto_layout", "parse_layout", "choose_layout", "LockstepPool", "EnvWorkerError", "pool_for",
           "run_chunks", "Prefetch", "LAYOUT_ENV"]
