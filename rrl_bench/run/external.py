"""A policy trained elsewhere, evaluated as the reference runs are (`rrl-bench evaluate --policy module:factory`).

`factory()` returns an object with `act(obs) -> action` for one observation dict, as
`rrl_bench.make` returns it (`pixels` (cameras, H, W, 3) uint8, `proprio`, `state`); optionally
`reset()` (called at the start of every episode: a stateful policy gets one instance per
lockstep env), `act_batch(obs) -> actions` (a dict of stacked observations, one row per env)
and `needs_pixels = False` (no frames rendered). Actions are checked: a wrong shape, a NaN or
an exception inside the policy stops the evaluation with one line naming the episode seed and
the step; nothing is written for that condition.

Kept in a run store (`--store DIR`), an external policy is a run like the others: its records
under _store/<run-id>/eval/, and DIR/external-<profile>/results.json over every external
policy in the store, which `rrl-bench report` and `rrl-bench leaderboard add` read. Its run id
hashes the reference, the factory module's source and the policy's optional `identity` string
(say, its checkpoint's sha256): a policy whose code or declared weights change is a new run,
and its old records stay. Rows are unofficial: the suite cannot see what weights it loads.
"""
from __future__ import annotations

import hashlib
import importlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import rrl_bench
from rrl_bench.core.methods import EXTERNAL_PREFIX
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.run.runner import collect
from rrl_bench.util.files import atomic_write_json, read_json

__all__ = ["EXTERNAL_PREFIX", "ExternalAgent", "ExternalPolicyError", "load_factory", "external_spec",
           "external_results"]


class ExternalPolicyError(RuntimeError):
    """The policy could not be loaded, or misbehaved during an episode (one line)."""


def load_factory(ref: str):
    """`package.module:function`, importable from the current directory first (as `python -m`)."""
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise ExternalPolicyError(f"--policy {ref!r}: give a policy file or module:factory")
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001  (the user's module: any error is theirs, said in one line)
        raise ExternalPolicyError(f"--policy {ref}: cannot import {module_name} ({type(exc).__name__}: {exc})") from None
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise ExternalPolicyError(f"--policy {ref}: {module_name} has no callable {attr!r}")
    return factory


class ExternalAgent:
    """The evaluator's agent interface (needs_pixels, episodes(seeds) -> act) over a user's policy."""

    def __init__(self, ref: str, action_shape: tuple[int, ...]):
        self.ref, self.factory = ref, load_factory(ref)
        self.action_shape = tuple(action_shape)
        self._instances = [self._build()]
        self.needs_pixels = bool(getattr(self._instances[0], "needs_pixels", True))
        self.stateful = callable(getattr(self._instances[0], "reset", None))

    def _build(self):
        try:
            policy = self.factory()
        except Exception as exc:  # noqa: BLE001
            raise ExternalPolicyError(f"{self.ref}: the factory raised {type(exc).__name__}: {exc}") from None
        if not callable(getattr(policy, "act", None)) and not callable(getattr(policy, "act_batch", None)):
            raise ExternalPolicyError(f"{self.ref}: the factory's object has no act(obs) method")
        return policy

    def _policy(self, i: int):
        while len(self._instances) <= i:
            self._instances.append(self._build())
        return self._instances[i]

    def episodes(self, seeds: list[int]):
        """The act function of one lockstep batch of episodes (seeds in env order)."""
        policies = [self._policy(i) if self.stateful else self._instances[0] for i in range(len(seeds))]
        step = [0]
        if self.stateful:
            for seed, p in zip(seeds, policies):
                self._call(seed, 0, p.reset)

        def act(obs: dict) -> np.ndarray:
            t = step[0]
            step[0] += 1
            first = policies[0]
            if not self.stateful and callable(getattr(first, "act_batch", None)):
                out = self._call(seeds[0], t, first.act_batch, obs)
                actions = self._check(np.asarray(out, dtype=np.float64), seeds, t, batch=len(seeds))
            else:
                rows = [self._check(np.asarray(self._call(s, t, p.act, {k: v[i] for k, v in obs.items()}),
                                               dtype=np.float64), [s], t)
                        for i, (s, p) in enumerate(zip(seeds, policies))]
                actions = np.stack(rows)
            return actions
        return act

    def _call(self, seed: int, t: int, fn, *args):
        try:
            return fn(*args)
        except ExternalPolicyError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise ExternalPolicyError(f"{self.ref} raised at episode seed {seed}, step {t}: "
                                      f"{type(exc).__name__}: {exc}") from None

    def _check(self, action: np.ndarray, seeds: list[int], t: int, batch: int | None = None) -> np.ndarray:
        want = (batch, *self.action_shape) if batch else self.action_shape
        where = f"episode seed {seeds[0]}" + (f" (batch of {batch})" if batch else "") + f", step {t}"
        if action.shape != want:
            raise ExternalPolicyError(f"{self.ref}: action of shape {action.shape} at {where}; the task takes {want}")
        if not np.all(np.isfinite(action)):
            raise ExternalPolicyError(f"{self.ref}: non-finite action at {where}")
        return action


# -- in a run store -------------------------------------------------------------------------
def policy_identity(agent: ExternalAgent) -> dict:
    """What names an external policy: its reference, its module's source by hash, its declared identity."""
    module = sys.modules.get(agent.ref.partition(":")[0])
    source = getattr(module, "__file__", None)
    declared = getattr(agent._instances[0], "identity", None)
    return {"ref": agent.ref, "module_file": source,
            "module_sha256": hashlib.sha256(Path(source).read_bytes()).hexdigest() if source else None,
            "declared_identity": None if declared is None else str(declared)}


def external_spec(agent: ExternalAgent, task: str, profile: str) -> tuple[RunSpec, dict]:
    identity = policy_identity(agent)
    digest = hashlib.sha256(json.dumps({"task": task, "profile": profile, **{k: v for k, v in identity.items()
                                                                           if k != "module_file"}},
                                       sort_keys=True).encode()).hexdigest()[:16]
    return RunSpec(task, EXTERNAL_PREFIX + agent.ref, 0, profile, "none", rrl_bench.__version__, digest), identity


def begin_external(store: RunStore, spec: RunSpec, identity: dict) -> None:
    store.begin(spec, {"external_policy": identity, "task": spec.task, "profile": spec.profile})
    if not (store.run_dir(spec) / "provenance.json").exists():
        atomic_write_json(store.run_dir(spec) / "provenance.json", {"external_policy": identity})
    store.set_status(spec, "done", evaluated=time.time(), executor="evaluate --policy")


def external_results(store: RunStore, profile: str) -> Path:
    """<store>/external-<profile>/results.json over every external policy's run in the store,
    each with every condition any of them was evaluated under."""
    specs = []
    for spec_path in sorted((store.root / "_store").glob("*/spec.json")):
        fields = read_json(spec_path)
        if str(fields.get("method", "")).startswith(EXTERNAL_PREFIX) and fields.get("profile") == profile:
            specs.append(RunSpec(**{k: v for k, v in fields.items() if k in RunSpec.__dataclass_fields__}))
    conditions = sorted({p.stem for s in specs for p in (store.run_dir(s) / "eval").glob("*.json")},
                        key=lambda c: (c != "clean", c))
    results = {"suite": "external", "suite_id": f"external-{profile}", "profile": profile,
               "conditions": conditions, "encoder_weights": "none", "failures": {},
               "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
               "provenance": {"code_version": rrl_bench.__version__},
               "runs": [collect(store, s, conditions) for s in specs]}
    out = store.suite_dir(f"external-{profile}") / "results.json"
    atomic_write_json(out, results)
    return out
