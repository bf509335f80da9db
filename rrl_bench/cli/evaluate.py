"""`rrl-bench evaluate`: evaluate kept policies (policy.safetensors) under any conditions, no retraining.

Records go through rrl_bench.run.runner.evaluate_into_store, so they are the ones `run` would
write (same episode seeds); a condition a run already has is kept as stored (`--verify`
evaluates it again and compares).
"""
from __future__ import annotations

import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import click

from rrl_bench.cli.errors import InputError, or_fail

DEFAULT_EPISODES = 25


def _conditions(text: str) -> list[str]:
    from rrl_bench.perturb import get_condition

    items = [c.strip() for c in text.split(",") if c.strip()]
    if not items:
        raise ValueError("--conditions: give at least one condition id")
    for c in items:
        get_condition(c)  # unknown names and severities: one line
    return list(dict.fromkeys(items))


def _spec_of_dir(run_dir: Path, meta: dict):
    """The run's spec from its spec.json, else the one its policy file records."""
    from rrl_bench.core.store import RunSpec
    from rrl_bench.run.policies import spec_of
    from rrl_bench.util.files import read_json

    path = run_dir / "spec.json"
    if not path.exists():
        return spec_of(meta)
    return RunSpec(**{k: v for k, v in read_json(path).items() if k in RunSpec.__dataclass_fields__})


def _stored_episodes(store, spec) -> int | None:
    """The episode count of the run's stored records, when they agree on one."""
    from rrl_bench.util.files import read_json

    eval_dir = store.run_dir(spec) / "eval"
    counts = {read_json(p).get("n_episodes") for p in eval_dir.glob("*.json")} if eval_dir.is_dir() else set()
    return counts.pop() if len(counts) == 1 else None


def _same(again: dict, record: dict) -> bool:
    """What a fresh evaluation gives equals the stored record (episodes, returns, success,
    condition parameters), timings and the sampler layout aside: a layout moves envs between
    processes, not results (tested in tests/algos/dapg/test_sampler_layouts.py), and the store's
    own stamps are not compared."""
    keys = [k for k in again if k not in ("seconds", "sampler")]
    return all(k in record for k in keys) and {k: again[k] for k in keys} == {k: record[k] for k in keys}


def evaluate_run(store, spec, agent, conditions: list[str], episodes: int, verify: bool = False) -> list[dict]:
    """Evaluate one run's agent under each condition into the store; one row per condition."""
    from rrl_bench.core.context import sampler_from_env, threads_from_env
    from rrl_bench.core.profiles import PROFILES
    from rrl_bench.run.evaluate import evaluate, score
    from rrl_bench.run.runner import evaluate_into_store
    from rrl_bench.tasks import get_task

    rows = []
    for condition in conditions:
        path = store.eval_path(spec, condition)
        before = path.stat().st_mtime_ns if path.exists() else None
        t0 = time.perf_counter()
        record = evaluate_into_store(store, spec, agent, condition, episodes,  # the user's layout, as `run` takes it
                                     cores=threads_from_env(), sampler=sampler_from_env())
        stored = before is not None and path.stat().st_mtime_ns == before  # kept, not evaluated again
        row = {"run_id": spec.run_id, "label": spec.label, "condition": condition, "stored": stored,
               "score": score(record), "metric": record["metric"], "n_episodes": record["n_episodes"],
               "seconds": time.perf_counter() - t0}
        if verify and stored:
            again = evaluate(agent, get_task(spec.task), condition, record["n_episodes"], PROFILES[spec.profile],
                             cores=threads_from_env(), sampler=sampler_from_env())
            row["identical"] = _same(again, record)
            row["seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def _echo(row: dict) -> None:
    unit = "% success" if row["metric"] == "success" else " mean return"
    how = "stored" if row["stored"] else "evaluated"
    check = {True: ", re-evaluated: identical", False: ", re-evaluated: DIFFERS"}.get(row.get("identical"), "")
    click.echo(f"{row['label']} [{row['run_id']}] {row['condition']}: {row['score']:.3f}{unit} over "
               f"{row['n_episodes']} episodes ({how}, {row['seconds']:.1f} s{check})")


def _load(path: Path, device: str, threads: int | None):
    """The agent of a policy file and its metadata; torch runs at the thread count the run evaluated
    with unless told otherwise (sums may split differently under another count)."""
    import torch

    from rrl_bench.run.policies import load_policy, policy_meta

    meta = policy_meta(path)
    agent = load_policy(path, device=device)
    if threads or meta.get("torch_threads"):
        torch.set_num_threads(int(threads or meta["torch_threads"]))
    return agent, meta


def _update_results(store, suite, specs, conditions: list[str], encoder_weights: str) -> Path:
    """The suite's results.json with every run collected again over its old and the new conditions."""
    from rrl_bench.run.executor import run_suite
    from rrl_bench.run.runner import collect
    from rrl_bench.util.files import atomic_write_json, read_json

    out = store.suite_dir(suite.suite_id) / "results.json"
    if not out.exists():
        out = run_suite(suite, str(store.root), encoder_weights=encoder_weights, progress=False, collect_only=True)
    results = read_json(out)
    every = list(dict.fromkeys([*results.get("conditions", suite.conditions), *conditions]))
    results["conditions"] = every
    results["runs"] = [collect(store, s, every) for s in specs]
    atomic_write_json(out, results)
    return out


def _evaluate_external(ref: str, task: str | None, profile: str | None, conds: list[str], episodes: int,
                       store_dir: Path | None = None):
    """A user's policy on `task` at `profile` (default cpu: the reference runs' image size and
    horizon), through the same evaluator and episode seeds as every run; kept in `store_dir`
    (with its results.json and report) when given, else in a scratch store."""
    from rrl_bench.core.profiles import PROFILES
    from rrl_bench.core.store import RunStore
    from rrl_bench.envs.factory import make
    from rrl_bench.run.external import (ExternalAgent, ExternalPolicyError, begin_external, external_results,
                                        external_spec)
    from rrl_bench.tasks import get_task

    if task is None:
        raise InputError("--policy module:factory needs --task")
    or_fail(lambda: get_task(task))
    profile = profile or "cpu"
    if profile not in PROFILES:
        raise InputError(f"unknown profile {profile!r}; known: {', '.join(PROFILES)}")
    probe = make(task, pixels=False)
    shape = probe.action_space.shape
    probe.close()
    try:
        agent = ExternalAgent(ref, shape)
        spec, identity = external_spec(agent, task, profile)
        with tempfile.TemporaryDirectory(prefix="rrl-bench-evaluate-") as tmp:
            store = RunStore(store_dir if store_dir is not None else tmp)
            begin_external(store, spec, identity)
            rows = evaluate_run(store, spec, agent, conds, episodes)
            records = {c: json.loads(store.eval_path(spec, c).read_text()) for c in conds}
            if store_dir is not None:
                from rrl_bench.report import write_report

                results = external_results(store, profile)
                click.echo(f"results: {results}")
                click.echo(f"report: {write_report(results.parent, None, gallery=False)}")
    except ExternalPolicyError as exc:
        raise InputError(str(exc)) from None
    return rows, records


@click.command("evaluate")
@click.option("--store", "store_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="run store directory (with --run or --suite; with --policy module:factory: keep the records "
                   "there and write its external-<profile>/results.json and report)")
@click.option("--run", "run_id", default=None, help="a run id in the store (its directory under _store/)")
@click.option("--suite", "suite_name", default=None, help="every run of this suite in the store")
@click.option("--profile", default=None, help="the suite's profile, if it was run with --profile")
@click.option("--policy", "policy_ref", default=None,
              help="a policy.safetensors file, or module:factory for a policy trained elsewhere (an object "
                   "with act(obs) -> action; docs/evaluate-your-own.md); records go to a scratch store unless "
                   "--store, --out keeps them")
@click.option("--task", default=None, help="with --policy: the task (default: the one it was trained on)")
@click.option("--conditions", required=True, help="comma-separated condition ids: name, name@easy|medium|hard, "
                                                  "name@0.5, a+b")
@click.option("--episodes", type=click.IntRange(min=1), default=None,
              help=f"episodes per condition (default: the suite's eval episodes, else the run's stored "
                   f"records', else {DEFAULT_EPISODES})")
@click.option("--encoder-weights", default=None, help="with --suite: the suite's --encoder-weights "
                                                      "(default: what its results.json records, else imagenet)")
@click.option("--device", default="cpu", show_default=True, help="torch device for the policy and its encoder")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="torch threads (default: what the run evaluated with, for identical sums)")
@click.option("--verify", is_flag=True, help="evaluate stored conditions again and compare (exit 1 if any differ)")
@click.option("--out", "out_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="write the rows (and with --policy the records) as JSON")
def evaluate(store_dir, run_id, suite_name, profile, policy_ref, task, conditions, episodes, encoder_weights,
             device, threads, verify, out_file):
    """Evaluate stored policies under new conditions, with the episode seeds `run` uses.

    --store DIR --run RUN_ID | --store DIR --suite NAME | --policy FILE [--task TASK] |
    --policy module:factory --task TASK"""
    from rrl_bench.core.store import RunStore
    from rrl_bench.run.policies import POLICY_FILE, PolicyFileError, spec_of

    policy_file = external = None
    if policy_ref is not None:
        if Path(policy_ref).is_file() or ":" not in policy_ref:
            policy_file = Path(policy_ref)
        else:
            external = policy_ref
    modes = [m for m in (run_id, suite_name, policy_ref) if m is not None]
    if len(modes) != 1:
        raise InputError("give one of --run, --suite or --policy")
    if (run_id or suite_name) and store_dir is None:
        raise InputError("--run and --suite need --store")
    conds = or_fail(lambda: _conditions(conditions))
    rows, records = [], {}
    try:
        if external is not None:
            rows, records = _evaluate_external(external, task, profile, conds, episodes or DEFAULT_EPISODES,
                                               store_dir)
        elif policy_file is not None:
            agent, meta = _load(policy_file, device, threads)
            spec = spec_of(meta)
            if task and task != spec.task:  # the same policy on another task of the same spaces
                from rrl_bench.tasks import get_task

                or_fail(lambda: get_task(task))
                spec = replace(spec, task=task)
            with tempfile.TemporaryDirectory(prefix="rrl-bench-evaluate-") as tmp:
                store = RunStore(tmp)
                rows = evaluate_run(store, spec, agent, conds, episodes or DEFAULT_EPISODES)
                records = {c: json.loads(store.eval_path(spec, c).read_text()) for c in conds}
        elif run_id is not None:
            store = RunStore(store_dir)
            run_dir = store.root / "_store" / run_id
            if not run_dir.is_dir():
                raise InputError(f"no run {run_id} in {store.root}")
            agent, meta = _load(run_dir / POLICY_FILE, device, threads)
            spec = or_fail(lambda: _spec_of_dir(run_dir, meta))
            if store.run_dir(spec) != run_dir:
                raise InputError(f"run {run_id}: its spec hashes to {spec.run_id} under this code "
                                 "(an older store: `rrl-bench store migrate`)")
            rows = evaluate_run(store, spec, agent, conds, episodes or _stored_episodes(store, spec) or DEFAULT_EPISODES,
                                verify)
        else:
            from rrl_bench.run.executor import expand
            from rrl_bench.run.suites import load_suite
            from rrl_bench.util.files import read_json

            store = RunStore(store_dir)
            suite = or_fail(lambda: load_suite(suite_name, profile))
            results = store.suite_dir(suite.suite_id) / "results.json"
            weights = encoder_weights or (read_json(results).get("encoder_weights") if results.exists() else None)
            weights = weights or "imagenet"
            specs = or_fail(lambda: expand(suite, weights))
            missing = [s for s in specs if not (store.run_dir(s) / POLICY_FILE).exists()]
            for s in missing:
                click.echo(f"{s.label} [{s.run_id}]: no kept policy (not trained, or trained before policies "
                           "were kept: `rrl-bench run` writes it)", err=True)
            for s in specs:
                if s not in missing:
                    agent, _ = _load(store.run_dir(s) / POLICY_FILE, device, threads)
                    rows += evaluate_run(store, s, agent, conds, episodes or suite.eval_episodes, verify)
                    for row in rows[-len(conds):]:
                        _echo(row)
            click.echo(f"results: {_update_results(store, suite, specs, conds, weights)}")
    except PolicyFileError as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    if not suite_name:
        for row in rows:
            _echo(row)
    if out_file is not None:
        out_file.write_text(json.dumps({"rows": rows, **({"records": records} if records else {})}, indent=2))
    if any(row.get("identical") is False for row in rows):
        sys.exit(1)
    if suite_name and missing and not rows:
        sys.exit(1)
