"""Scores per task x method x condition, robustness against clean, suite-level IQM.

Runs are grouped by GroupKey, which carries the encoder, its weights and the profile:
runs that differ in any of them are never pooled (a random-weight RRL and an ImageNet
RRL are two rows, as are a smoke and a quick run of the same method).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rrl_bench.report.stats import Estimate, bootstrap_mean, statistic_interval, stratified_iqm

CLEAN = "clean"
LEARNS = 20.0  # clean success (%) from which a policy has something to lose: the retained share is shown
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
    # "common": over the tasks on which the method was evaluated under every condition, so that its
    # conditions compare on one task set; "clean, all tasks": clean over every task it has
    task_set: str = "common"

    def to_dict(self) -> dict:
        return {"method": self.method, "encoder": self.encoder, "weights": self.weights, "profile": self.profile,
                "condition": self.condition, "tasks": list(self.tasks), "task_set": self.task_set,
                **self.estimate.to_dict()}


@dataclass(frozen=True)
class Aggregate:
    scores: tuple[ScoreRow, ...]
    robustness: tuple[ScoreRow, ...]  # estimate = score under condition - score clean, paired
    iqm: tuple[IqmRow, ...]  # normalised to [0, 1]
    excluded: tuple[str, ...]  # runs left out (not done, or not evaluated), with why
    # estimate = 100 x score under condition / score clean (%), only where clean is informative
    # (success >= LEARNS, a positive return): a policy that never succeeds keeps "100%" of nothing
    retained: tuple[ScoreRow, ...] = ()
    per_episode: dict = field(default_factory=dict, compare=False, repr=False)  # (key, condition) -> {seed: {ep: score}}


def group_key(run: dict) -> GroupKey:
    prov = run.get("provenance") or {}
    encoder = prov.get("encoder") or _registry_encoder(run["method"]) or "none"
    from rrl_bench.encoders.weights import weights_label  # old RRL(VAE) records read the suite's "imagenet"

    weights = weights_label(_registry_encoder(run["method"]), run["encoder_weights"])
    return GroupKey(run["task"], run["method"], str(encoder), weights, str(run["profile"]))


def _registry_encoder(method: str) -> str | None:
    from rrl_bench.core.methods import find_method

    spec = find_method(method)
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
        excluded += [f"{label} {c}: its record is stale (evaluated under another definition of the condition; "
                     "`rrl-bench evaluate` re-evaluates a kept policy)" for c in run.get("stale") or []]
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
    scores, robust, retained = [], [], []
    matrices: dict[tuple[GroupKey, str], np.ndarray] = {}
    per_episode: dict[tuple[GroupKey, str], dict[int, dict[int, float]]] = {}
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
            per_episode[(key, cond)] = {int(r["seed"]): p for r, p in zip(members, per)}
            per_seed = tuple((int(r["seed"]), float(row.mean())) for r, row in zip(members, m))
            scores.append(ScoreRow(key, cond, metric, bootstrap_mean(m, reps, seed=seed), per_seed))
            if cond != CLEAN and CLEAN in conditions:
                clean = [episode_scores(r["conditions"][CLEAN]) for r in members]
                d = _matrix([{s: p[s] - c[s] for s in p if s in c} for p, c in zip(per, clean)])  # paired by episode seed
                if d.shape[1]:
                    per_d = tuple((int(r["seed"]), float(row.mean())) for r, row in zip(members, d))
                    robust.append(ScoreRow(key, cond, metric, bootstrap_mean(d, reps, seed=seed), per_d))
                share = retained_share(per, clean, metric, reps, seed)
                if share is not None:
                    retained.append(ScoreRow(key, cond, metric, share, ()))
    iqm_rows = _iqm_rows(scores, matrices, list(results["conditions"]), reps, seed)
    return Aggregate(tuple(scores), tuple(robust), tuple(iqm_rows), tuple(excluded), tuple(retained), per_episode)


def aligned(levels: list[list[dict[int, float]]]) -> np.ndarray:
    """(L, n_seeds, n_episodes) over the episode seeds every level of every seed has."""
    common = set.intersection(*(set(p) for per in levels for p in per))
    order = sorted(common)
    return np.array([[[p[e] for e in order] for p in per] for per in levels], dtype=float)


def informative_clean(mean: float, metric: str) -> bool:
    return mean >= LEARNS if metric == "success" else mean > 0


def retained_share(per: list[dict], clean: list[dict], metric: str, reps: int, seed: int) -> Estimate | None:
    """100 x score under the condition / clean score, paired, where clean is informative."""
    x = aligned([per, clean])
    if x.shape[2] == 0 or not informative_clean(float(x[1].mean()), metric):
        return None
    return statistic_interval(x, lambda means: 100.0 * means[:, 0] / means[:, 1], reps, seed=seed)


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
    methods = sorted({k[:4] for k in buckets})
    for m in methods:
        conds = sorted((k[4] for k in buckets if k[:4] == m), key=order.__getitem__)
        common = set.intersection(*({r.key.task for r in buckets[(*m, c)]} for c in conds))
        sets = [(c, "common", [r for r in buckets[(*m, c)] if r.key.task in common]) for c in conds]
        if CLEAN in conds and len(buckets[(*m, CLEAN)]) > len(common):  # clean also covers other tasks
            sets.append((CLEAN, "clean, all tasks", buckets[(*m, CLEAN)]))
        for cond, task_set, rows in sets:
            if not rows:
                continue
            strata = [matrices[(r.key, cond)] / normaliser(r.key.task, r.metric) for r in rows]
            est = stratified_iqm(strata, reps, seed=seed)
            out.append(IqmRow(*m, cond, tuple(r.key.task for r in rows), est, task_set))
    return out
