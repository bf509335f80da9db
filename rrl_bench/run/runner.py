"""One run, top to bottom: train (or resume), evaluate each condition, record costs.

Called in-process, from a process pool worker, or from a Ray task; all three write the
same files in the run store.
"""
from __future__ import annotations

import json
import os
import platform
import time
import traceback

from rrl_bench.core.context import RunContext
from rrl_bench.run.evaluate import evaluate, score
from rrl_bench.run.policies import export_policy, load_policy, policy_path
from rrl_bench.run.shared_inputs import RadSourceInput, shared_inputs
from rrl_bench.run.trainers import trainer_for
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.conditions import eval_seeds, is_current, reads_state, stamp
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.run import segments
from rrl_bench.util.files import atomic_write_json, read_json
from rrl_bench.tasks import get_task


def run_one(spec: RunSpec, conditions: list[str], eval_episodes: int, store_root: str,
            progress=None, device: str = "cpu", threads: int | None = None, sampler: str | None = None) -> dict:
    """Train and evaluate one run; returns its result record. Finished parts are reused.

    threads: the run's CPU share, from the executor (None: not given; torch keeps its default).
    sampler: a user's sampler layout (RRL_BENCH_SAMPLER, read by the executor), else None."""
    progress = progress or (lambda label, phase, done, total: None)
    if threads:
        import torch

        torch.set_num_threads(threads)
    store = RunStore(store_root)
    before = store.status(spec)  # a finished run keeps its training record; new conditions only add evaluations
    was_done = before.get("state") == "done" and (store.run_dir(spec) / "provenance.json").exists()
    if was_done:
        _check_can_evaluate(store.run_dir(spec), spec)  # before begin(): the run stays 'done' if not
    run_dir = store.begin(spec, identity=_identity_of(spec))
    method, task, profile = get_method(spec.method), get_task(spec.task), PROFILES[spec.profile]
    sources = [n.spec for n in shared_inputs(spec) if isinstance(n, RadSourceInput)]
    ctx = RunContext(spec, method, task, profile, run_dir, device=device, threads=threads,
                     progress=lambda phase, done, total: progress(spec.label, phase, done, total),
                     rad_source=sources[0] if sources else None, sampler=sampler)
    segment = None if was_done else segments.begin(run_dir, machine(), threads)
    try:
        t0 = time.perf_counter()
        # a finished run is evaluated through its kept policy (no training file needed); else the
        # trainer resumes from its own checkpoints, or loads its final one
        kept = policy_path(run_dir)
        agent = load_policy(kept, device) if was_done and kept.is_file() else trainer_for(method)(ctx)
        train_seconds = time.perf_counter() - t0
        history = [] if segment is None else segments.end(run_dir, segment, "trained", train_seconds,
                                                          (agent.provenance() or {}).get("sampler"))
        segment = None
        export_policy(agent, run_dir, spec)  # once; also for a run trained before policies were kept
        for condition in conditions:
            evaluate_into_store(store, spec, agent, condition, eval_episodes,
                                progress=lambda d, n, c=condition: progress(spec.label, f"eval {c}", d, n),
                                cores=threads, sampler=sampler)
        if was_done:  # loaded, not trained: the training's provenance and times stand
            store.set_status(spec, "done", pid=before.get("pid"), started=before.get("started"),
                             evaluated=time.time(), error=None)
        else:
            # the torch device first: state policies and the SAC family do not name it, encoders do
            atomic_write_json(run_dir / "provenance.json", {"device": device, **agent.provenance(), "machine": machine(),
                                                            **segments.code_origin(), "segments": history})
            # last_train_seconds: this segment; train_seconds: every segment of a resumed run
            store.set_status(spec, "done", finished=time.time(), last_train_seconds=train_seconds,
                             train_seconds=round(sum(s.get("seconds") or 0.0 for s in history), 3), error=None)
    except BaseException as exc:
        if segment is not None:  # died training: the segment stays on record for the resumed run
            segments.end(run_dir, segment, "failed" if isinstance(exc, Exception) else "interrupted",
                         time.perf_counter() - t0)
        store.set_status(spec, "failed" if isinstance(exc, Exception) else "interrupted",
                         error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(limit=8))
        raise
    return collect(store, spec, conditions)


def evaluate_into_store(store: RunStore, spec: RunSpec, agent, condition: str, eval_episodes: int,
                        progress=lambda done, total: None, cores: int | None = None,
                        sampler: str | None = None) -> dict:
    """The run's evaluation record for one condition: the stored one if present, else a new one,
    evaluated and written atomically. `run` and `evaluate` (stored policies) both write through here."""
    path = store.eval_path(spec, condition)
    seeds = eval_seeds(eval_episodes)
    if path.exists():
        stored = read_json(path)
        # keyless records predate keys: taken as they are
        if is_current(stored, condition, eval_episodes, reads_state(spec.method)):
            return stored
        # another preset or episode count under the same id: set it aside (never deleted), evaluate again
        stale = path.parent / "stale" / f"{condition}.{stored['condition_key']}.json"
        stale.parent.mkdir(parents=True, exist_ok=True)
        os.replace(path, stale)
    summary = evaluate(agent, get_task(spec.task), condition, eval_episodes, PROFILES[spec.profile], progress=progress,
                       cores=cores, sampler=sampler)
    summary = stamp(summary, condition, seeds, reads_state(spec.method))
    atomic_write_json(path, summary)
    return summary


class NeedsRetraining(RuntimeError):
    """A finished run asked for a new condition that has neither a kept policy nor its final checkpoint."""


def _check_can_evaluate(run_dir, spec: RunSpec) -> None:
    # trainers name their final state train/final* (DAPG final.pt, the SAC family final.json);
    # without it and without a policy the trainer would silently train the run again in place
    if policy_path(run_dir).is_file() or any((run_dir / "train").glob("final*")):
        return
    raise NeedsRetraining(f"{spec.label} ({spec.run_id}) finished before policies were kept and its final checkpoint "
                          "is gone, so it cannot be evaluated under a new condition without training it again: "
                          "train it in another store and bring it in with `rrl-bench store import`")


def _identity_of(spec: RunSpec) -> dict | None:
    """The resolved inputs spec.identity hashes, for identity.json (None for a spec without one)."""
    if not spec.identity:
        return None
    from rrl_bench.run.identity import identity_hash, spec_identity

    identity = spec_identity(spec)
    # a spec derived from another run's (fixed_rad_source keeps the Fixed RAD run's hash) has no file of its own
    return identity if identity_hash(identity) == spec.identity else None


def machine() -> dict:
    """The machine a run trained on: its seconds depend on it (and, across CPUs, the last bits
    of its floats), and a suite made in pieces has runs from several."""
    import torch

    return {"cpu": cpu_model(), "cores": os.cpu_count(), "torch_threads": torch.get_num_threads(),
            "host": platform.node()}


def cpu_model() -> str:
    """The CPU's model name (Linux /proc/cpuinfo), else what platform knows."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def collect(store: RunStore, spec: RunSpec, conditions: list[str]) -> dict:
    """The result record of a run, from what is on disk."""
    run_dir = store.run_dir(spec)
    record = {"run_id": spec.run_id, **json.loads(spec.canonical()), "status": store.status(spec).get("state"),
              "conditions": {}}
    prov = run_dir / "provenance.json"
    record["provenance"] = read_json(prov) if prov.exists() else {}
    curve = run_dir / "train" / "curve.csv"
    record["curve"] = str(curve.relative_to(store.root)) if curve.exists() else None
    for c in conditions:
        path = store.eval_path(spec, c)
        if path.exists():
            summary = read_json(path)
            if not is_current(summary, c, None, reads_state(spec.method)):  # evaluation under another definition
                record.setdefault("stale", []).append(c)
                continue
            record["conditions"][c] = {"score": score(summary), **summary}
    return record
