"""Test-only methods that misbehave, importable by Ray workers (tests/ is put on their PYTHONPATH).

A monkeypatch does not cross into a worker process, so the faults live in trainers that
workers import: they keep their state in the run's train/ directory, as real trainers keep
checkpoints there.
"""
from __future__ import annotations

import os
import time

from rrl_bench.algos.random_policy import RandomAgent
from rrl_bench.algos.random_policy import train as train_random
from rrl_bench.core.methods import METHODS, MethodSpec
from rrl_bench.run.trainers import TRAINERS

ALGORITHM = "ray-test"
BEHAVIOURS = {
    "crash-once": "the worker process dies on the first attempt, after writing a checkpoint",
    "crash-always": "the worker process dies on every attempt",
    "always-fail": "the trainer raises every time",
    "wait-for-release": "trains until train/release exists (for Ctrl-C tests)",
}


def register() -> None:
    """Worker setup hook and test fixture: add the test methods to the registry."""
    TRAINERS[ALGORITHM] = __name__
    for name, desc in BEHAVIOURS.items():
        METHODS[name] = MethodSpec(name, desc, ALGORITHM, ("state",), options=(("behaviour", name),))


def unregister() -> None:
    TRAINERS.pop(ALGORITHM, None)
    for name in BEHAVIOURS:
        METHODS.pop(name, None)


class ResumedAgent(RandomAgent):
    resumed_from = None

    def provenance(self) -> dict:
        return {**super().provenance(), "resumed_from_step": self.resumed_from, "trainer_pid": os.getpid()}


def train(ctx):
    behaviour = ctx.method.option("behaviour")
    ckpt = ctx.train_dir / "checkpoint"
    if behaviour == "always-fail":
        raise RuntimeError("boom: this run always fails")
    if behaviour == "crash-always":
        os._exit(3)
    if behaviour == "crash-once" and not ckpt.exists():
        ckpt.write_text("7")  # "step 7" reached before the crash
        os._exit(3)
    if behaviour == "wait-for-release":
        (ctx.train_dir / "pid").write_text(str(os.getpid()))
        deadline = time.time() + 60
        while not (ctx.train_dir / "release").exists():
            if time.time() > deadline:
                raise TimeoutError("never released")
            time.sleep(0.05)
    base = train_random(ctx)
    agent = ResumedAgent(base.low, base.high, base.seed)
    agent.resumed_from = int(ckpt.read_text()) if ckpt.exists() else None
    return agent
