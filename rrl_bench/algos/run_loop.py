"""The bookkeeping around a trainer's loop, shared by the DAPG and SAC families.

A trainer's loop should read like its algorithm; what it leaves in the run directory lives
here: the learning curve (one row per iteration or per logging interval, rewritten atomically
with progress reported), per-row timings, the check that a checkpoint was trained under the
config it is resumed with, and (for the DAPG family) the torch checkpoint files train/final.pt
and train/checkpoint.pt with their save/resume branches. The SAC family keeps its own
checkpoint directories (rrl_bench.algos.sac.checkpoint: SB3 models and replay buffers).
"""
from __future__ import annotations

import json
import time
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Callable, Iterator

from rrl_bench.core.context import RunContext
from rrl_bench.util.files import atomic_path


def config_record(cfg) -> dict:
    """A config dataclass as a checkpoint stores it (JSON types: tuples become lists)."""
    return json.loads(json.dumps(asdict(cfg)))


def check_config(path: Path, saved: dict | None, cfg, family: str) -> None:
    """A run id does not hash the algorithm's config: refuse to continue a checkpoint trained
    under another one (older checkpoints carry none and are taken as they are)."""
    if saved is None:
        return
    changed = {k: (saved.get(k), v) for k, v in config_record(cfg).items() if saved.get(k) != v}
    if changed:
        diff = ", ".join(f"{k} {a} -> {b}" for k, (a, b) in sorted(changed.items()))
        raise ValueError(f"{path} was trained under another {family} config ({diff}); "
                         f"remove {path.parent} to train this run again")


def deltas(now: dict, before: dict, keys=None, suffix: str = "") -> dict:
    """Per-row seconds from cumulative clocks: now - before, rounded as curves store them."""
    return {f"{k}{suffix}": round(now[k] - before.get(k, 0.0), 4) for k in (now if keys is None else keys)}


class Curve:
    """The learning curve: rows kept in memory, rewritten to train/curve.csv on each new row,
    and the run's progress reported as (phase, done, total)."""

    def __init__(self, ctx: RunContext, total: int, rows: list[dict] | None = None, phase: str = "train"):
        self.ctx, self.total, self.phase = ctx, total, phase
        self.rows = [] if rows is None else rows  # shared with the caller's state where it saves them itself

    def resume(self, n_rows: int) -> None:
        """Keep the first n_rows on disk: the ones the checkpoint being resumed had seen."""
        self.rows[:] = self.ctx.read_curve()[:n_rows]

    def last(self, key: str, default):
        return self.rows[-1][key] if self.rows else default

    def add(self, row: dict, done: int) -> None:
        self.rows.append(row)
        self.ctx.write_curve(self.rows)
        self.ctx.progress(self.phase, done, self.total)

    def __len__(self) -> int:
        return len(self.rows)


def _torch_save(path: Path, obj) -> None:
    import torch  # here, not at the top: config modules import this one and must stay light

    with atomic_path(path) as tmp:
        torch.save(obj, tmp)


class IterationLoop:
    """A fixed number of iterations with periodic checkpoints (the DAPG family).

    train/final.pt (present: training finished) and train/checkpoint.pt (the latest periodic
    one) hold whatever dict `snapshot(iteration, curve_len)` returns; the loop needs the keys
    "iteration", "curve_len" and "config" in it. Each checkpoint is written atomically.
    """

    def __init__(self, ctx: RunContext, iterations: int, checkpoint_every: int,
                 check: Callable[[Path, dict], None], snapshot: Callable[[int, int], dict]):
        self.ctx, self.iterations, self.every = ctx, iterations, checkpoint_every
        self.check, self.snapshot = check, snapshot
        self.final_path, self.ckpt_path = ctx.train_dir / "final.pt", ctx.train_dir / "checkpoint.pt"
        self.curve = Curve(ctx, iterations)
        self.start = 0
        self._t0, self._before, self._clocks, self._laps = 0.0, {}, None, {}

    def _load(self, path: Path) -> dict | None:
        if not path.exists():
            return None
        import torch

        state = torch.load(path, weights_only=True)
        self.check(path, state)
        return state

    def finished(self) -> dict | None:
        """The final checkpoint's state, if training already finished."""
        return self._load(self.final_path)

    def resume(self) -> dict | None:
        """The latest periodic checkpoint's state (None: start from scratch); the curve is cut back
        to the rows it had seen, so iterations after it are redone and logged once."""
        state = self._load(self.ckpt_path)
        if state is not None:
            self.start = int(state["iteration"])
            self.curve.resume(int(state["curve_len"]))
        return state

    def checkpoint(self, iteration: int) -> None:
        _torch_save(self.ckpt_path, self.snapshot(iteration, len(self.curve)))

    def iterations_left(self, clocks: Callable[[], dict] | None = None) -> Iterator[int]:
        """k = start .. iterations-1, each with its clock started; `clocks` gives cumulative
        seconds (a sampler's), reported per iteration by seconds()."""
        self._clocks = clocks
        for k in range(self.start, self.iterations):
            self._t0, self._laps = time.perf_counter(), {}
            self._before = clocks() if clocks else {}
            yield k

    @contextmanager
    def timed(self, name: str):
        t = time.perf_counter()
        yield
        self._laps[name] = round(time.perf_counter() - t, 4)

    def seconds(self) -> dict:
        """This iteration's timings: clock deltas, timed() laps, then the whole iteration."""
        clocks = deltas(self._clocks(), self._before) if self._clocks else {}
        return {**clocks, **self._laps, "iteration_s": round(time.perf_counter() - self._t0, 4)}

    def end_iteration(self, k: int, row: dict) -> None:
        """Log iteration k's curve row, and checkpoint every `checkpoint_every` and at the last."""
        self.curve.add(row, k + 1)
        if (k + 1) % self.every == 0 or k + 1 == self.iterations:
            self.checkpoint(k + 1)

    def finish(self) -> None:
        _torch_save(self.final_path, self.snapshot(self.iterations, len(self.curve)))
