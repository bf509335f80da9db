"""Scores per task x method x condition, robustness against clean, suite-level IQM.

Runs are grouped by GroupKey, which carries the encoder, its weights and the profile:
runs that differ in any of them are never pooled (a random-weight RRL and an ImageNet
RRL are two rows, as are a smoke and a quick run of the same method).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.report.stats import Estimate, bootstrap_mean, stratified_iqm

CLEAN = "clean"
# Scale that maps a task's score to [0, 1] for the IQM: success is a percentage; DMC
# returns are bounded by 1000 (1 per step over 1000 steps). Other return tasks are left out.
_RETURN_SCALE = {"dmc": 1000.0}


@dataclass(frozen=True, order=True)
class GroupKey:
    task: str
    method: str
    encoder: str  # "none" for state methods
    weights: str  # "none" | "imagenet" | "random" | path
    profile: str

    def to_dict(self) -> dict:
        return {"task": self.task, "method": self.method, "encoder": self.encoder, "weights": self.weights,
                "profile": self.profile}

    @property
    def method_label(self) -> str:
        """The method as a figure legend shows it, with its weights where they matter."""
        return self.method if self.weights in ("none", "imagenet", "task-trained") else f"{self.method} [{self.weights}]"


@dataclass(frozen=True)
class ScoreRow:
    key: GroupKey
    condition: str
    metric: str  # "success" (percent) | "return"
    estimate: Estimate
    per_seed: tuple[tuple[int, float], ...]

    def to_dict(self) -> dict:
        return {**self.key.to_dict(), "condition": self.condition, "metric": self.metric,
                **self.estimate.to_dict(), "per_seed": {str(s): v for s, v in self.per_seed}}


@dataclass(frozen=True)
class IqmRow:
    method: str
    encoder: str
    weights: str
    profile: str
    condition: str
    tasks: tuple[str, ...]
    estimate: Estimate

    def to_dict(self) -> dict:
        return {"method": self.method, "encoder": self.encoder, "weights": self.weights, "profile": self.profile,
                "condition": self.condition, "tasks": list(self.tasks), **self.estimate.to_dict()}


@dataclass(frozen=True)
class Aggregate:
    scores: tuple[ScoreRow, ...]
    robustness: tuple[ScoreRow, ...]  # estimate = score under condition - score clean, paired
    iqm: tuple[IqmRow, ...]  # normalised to [0, 1]
    excluded: tuple[str, ...]  # runs left out (not done, or not evaluated), with why


def group_key(run: dict) -> GroupKey:
    prov = run.get("provenance") or {}
    encoder = prov.get("encoder") or _registry_encoder(run["method"]) or "none"
    from rrl_bench.encoders.weights import weights_label  # old RRL(VAE) records read the suite's "imagenet"

    weights = weights_label(_registry_encoder(run["method"]), run["encoder_weights"])
    return GroupKey(run["task"], run["method"], str(encoder), weights, str(run["profile"]))


def _registry_encoder(method: str) -> str | None:
    from rrl_bench.core.methods import METHODS

    spec = METHODS.get(method)
    return spec.encoder if spec else None


def episode_scores(summary: dict) -> dict[int, float]:
    """{eval episode seed: score} of one condition; a record without episodes gives its score alone."""
    eps = summary.get("episodes") or []
    if not eps:
        return {-1: float(summary["score"])}
    if summary["metric"] == "success":
        return {int(e["seed"]): 100.0 * bool(e["success"]) for e in eps}
    return {int(e["seed"]): float(e["return"]) for e in eps}


def _matrix(per_seed: list[dict[int, float]]) -> np.ndarray:
    """(n_seeds, n_episodes) over the episode seeds every training seed was evaluated on."""
    common = set(per_seed[0]).intersection(*per_seed[1:])
    order = [s for s in per_seed[0] if s in common]
    return np.array([[p[s] for s in order] for p in per_seed], dtype=float)


def usable_runs(results: dict) -> tuple[list[dict], list[str]]:
    runs, excluded = [], []
    for run in results["runs"]:
        label = f"{run['task']} {run['method']} seed {run['seed']}"
        if run.get("status") != "done":
            excluded.append(f"{label}: status {run.get('status')}")
        elif not run["conditions"]:
            excluded.append(f"{label}: not evaluated")
        else:
            runs.append(run)
    return runs, excluded


def aggregate(results: dict, reps: int = 2000, seed: int = 0) -> Aggregate:
    runs, excluded = usable_runs(results)
    groups: dict[GroupKey, list[dict]] = {}
    for run in runs:
        groups.setdefault(group_key(run), []).append(run)
    scores, robust = [], []
    matrices: dict[tuple[GroupKey, str], np.ndarray] = {}
    for key in sorted(groups):
        members = sorted(groups[key], key=lambda r: r["seed"])
        conditions = [c for c in results["conditions"] if all(c in r["conditions"] for r in members)]
        excluded += [f"{key.task} {key.method} {c}: not evaluated on every seed" for c in results["conditions"]
                     if c not in conditions and any(c in r["conditions"] for r in members)]
        for cond in conditions:
            metric = members[0]["conditions"][cond]["metric"]
            per = [episode_scores(r["conditions"][cond]) for r in members]
            m = _matrix(per)
            if m.shape[1] == 0:
                excluded.append(f"{key.task} {key.method} {cond}: seeds share no evaluation episode")
                continue
            matrices[(key, cond)] = m
            per_seed = tuple((int(r["seed"]), float(row.mean())) for r, row in zip(members, m))
            scores.append(ScoreRow(key, cond, metric, bootstrap_mean(m, reps, seed=seed), per_seed))
            if cond != CLEAN and CLEAN in conditions:
                clean = [episode_scores(r["conditions"][CLEAN]) for r in members]
                d = _matrix([{s: p[s] - c[s] for s in p if s in c} for p, c in zip(per, clean)])  # paired by episode seed
                if d.shape[1]:
                    per_d = tuple((int(r["seed"]), float(row.mean())) for r, row in zip(members, d))
                    robust.append(ScoreRow(key, cond, metric, bootstrap_mean(d, reps, seed=seed), per_d))
    iqm_rows = _iqm_rows(scores, matrices, list(results["conditions"]), reps, seed)
    return Aggregate(tuple(scores), tuple(robust), tuple(iqm_rows), tuple(excluded))


def normaliser(task: str, metric: str) -> float | None:
    if metric == "success":
        return 100.0
    return _RETURN_SCALE.get(task.split("/")[0])


def _iqm_rows(scores: list[ScoreRow], matrices: dict, conditions: list[str], reps: int, seed: int) -> list[IqmRow]:
    buckets: dict[tuple, list[ScoreRow]] = {}
    for row in scores:
        if normaliser(row.key.task, row.metric):
            k = row.key
            buckets.setdefault((k.method, k.encoder, k.weights, k.profile, row.condition), []).append(row)
    out = []
    order = {c: i for i, c in enumerate(conditions)}
    for (method, encoder, weights, profile, cond), rows in sorted(buckets.items(),
                                                                  key=lambda kv: (*kv[0][:4], order[kv[0][4]])):
        strata = [matrices[(r.key, cond)] / normaliser(r.key.task, r.metric) for r in rows]
        est = stratified_iqm(strata, reps, seed=seed)
        out.append(IqmRow(method, encoder, weights, profile, cond, tuple(r.key.task for r in rows), est))
    return out
