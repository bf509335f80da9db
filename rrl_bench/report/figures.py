"""The report's figures as PNG bytes (matplotlib, Agg backend: no display needed).

learning curves per task (paper Figure 4), score and robustness per condition
(Figure 5 centre/right), compute cost at 4M steps (Figure 5 left), suite-level IQM.
Each function returns None when it has nothing to draw, so the report never shows an
empty axis; the caller says in words what is missing instead.
"""
from __future__ import annotations

import io
import math
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rrl_bench.report.aggregate import CLEAN, Aggregate, GroupKey, group_key  # noqa: E402
from rrl_bench.report.cost import PROJECT_STEPS, RunCost, shared_build_s  # noqa: E402
from rrl_bench.report.load import read_curve  # noqa: E402

DPI = 100
_PHASE_ORDER = ("encode", "update", "policy", "other", "simulate", "render")


@dataclass(frozen=True)
class Figure:
    id: str
    title: str
    caption: str
    png: bytes


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def _colours(labels) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {lab: cmap(i % 10) for i, lab in enumerate(sorted(set(labels)))}


def _grid(n: int, width: float = 4.2, height: float = 3.2, page: float = 17.0):
    cols = max(1, min(n, 4, int(page // width)))  # as many panels per row as fit a page width
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _y_label(metric: str) -> str:
    return "success (%)" if metric == "success" else "return"


# -- learning curves ----------------------------------------------------------------------
def _curve_xy(rows: list[dict], metric: str):
    xcol = next((c for c in ("env_steps", "samples") if rows and c in rows[0]), None)
    ycols = ("success_pct", "success") if metric == "success" else ("mean_return", "return")
    ycol = next((c for c in ycols if rows and c in rows[0]), None)
    if not xcol or not ycol:
        return None
    x = np.array([r[xcol] for r in rows])
    y = np.array([r[ycol] for r in rows])
    ok = np.isfinite(x) & np.isfinite(y)
    return (x[ok], y[ok]) if ok.sum() >= 1 else None


def _curves_by_task(results: dict, store_root) -> tuple[dict[str, dict[GroupKey, list]], dict[str, str]]:
    by_task: dict[str, dict[GroupKey, list]] = {}
    metrics: dict[str, str] = {}
    for run in results["runs"]:
        metric = next((c["metric"] for c in run["conditions"].values()), None)
        xy = _curve_xy(read_curve(store_root, run.get("curve")), metric) if metric else None
        if xy is None:
            continue
        key = group_key(run)
        metrics[key.task] = metric
        by_task.setdefault(key.task, {}).setdefault(key, []).append(xy)
    return by_task, metrics


def _draw_curves(ax, task: str, groups: dict[GroupKey, list], metric: str, colours: dict, legend: bool = True) -> None:
    for key, curves in sorted(groups.items()):
        end = min(x[-1] for x, _ in curves)
        grid = np.linspace(min(x[0] for x, _ in curves), end, 50) if end > 0 else np.array([0.0])
        ys = np.stack([np.interp(grid, x, y) for x, y in curves])
        c = colours[key.method_label]
        few = max(len(x) for x, _ in curves) < 3  # a line needs points to be seen
        ax.plot(grid, ys.mean(0), color=c, label=f"{key.method_label} (n={len(curves)})", marker="o" if few else None,
                markevery=[0, len(grid) - 1] if few else None)
        if len(curves) > 1:
            ax.fill_between(grid, ys.min(0), ys.max(0), color=c, alpha=0.2)
    ax.set_title(task)
    if metric == "success":
        ax.set_ylim(-3, 103)
    ax.set_xlabel("env steps")
    ax.set_ylabel(_y_label(metric) + " (training rollouts)")
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=7)


def learning_curves(results: dict, store_root) -> Figure | None:
    by_task, metrics = _curves_by_task(results, store_root)
    if not by_task:
        return None
    colours = _colours(k.method_label for g in by_task.values() for k in g)
    fig, axes = _grid(len(by_task))
    for ax, task in zip(axes, sorted(by_task)):
        _draw_curves(ax, task, by_task[task], metrics[task], colours)
    fig.tight_layout()
    return Figure("learning-curves", "Learning curves",
                  "Training-rollout score against env steps per task: mean over seeds, band min to max (paper Figure 4).",
                  _png(fig))


# -- per-condition bars ---------------------------------------------------------------------
def _bar_width(rows) -> float:
    return max(4.2, 0.75 * len({r.condition for r in rows}) + 1.5)


def _draw_bars(ax, task: str, trs: list, colours: dict, zero_line: bool) -> None:
    conds = list(dict.fromkeys(r.condition for r in trs))
    methods = sorted({r.key.method_label for r in trs})
    width = 0.8 / len(methods)
    for j, m in enumerate(methods):
        mine = [r for r in trs if r.key.method_label == m]
        xs = [conds.index(r.condition) + (j - (len(methods) - 1) / 2) * width for r in mine]
        err = [[r.estimate.mean - r.estimate.ci_low for r in mine], [r.estimate.ci_high - r.estimate.mean for r in mine]]
        ax.bar(xs, [r.estimate.mean for r in mine], width, yerr=err, capsize=2, color=colours[m], label=m)
    ax.set_xticks(range(len(conds)), conds, rotation=30, ha="right", fontsize=8)
    ax.set_title(task)
    ax.set_ylabel(_y_label(trs[0].metric) + (" - clean" if zero_line else ""))
    if zero_line:
        ax.axhline(0, color="black", lw=0.8)
        if all(r.estimate.ci_low == r.estimate.ci_high == 0 for r in trs):
            ax.set_ylim(-10, 10)  # all zero: show a readable band rather than +-0.05
    elif trs[0].metric == "success":
        ax.set_ylim(0, 103)
    ax.grid(axis="y", alpha=0.3)


def _by_task(rows) -> dict[str, list]:
    by_task: dict[str, list] = {}
    for r in rows:
        by_task.setdefault(r.key.task, []).append(r)
    return by_task


def _bars(rows, title: str, fig_id: str, caption: str, zero_line: bool) -> Figure | None:
    by_task = _by_task(rows)
    if not by_task:
        return None
    colours = _colours(r.key.method_label for r in rows)
    fig, axes = _grid(len(by_task), width=_bar_width(rows))
    for ax, task in zip(axes, sorted(by_task)):
        _draw_bars(ax, task, by_task[task], colours, zero_line)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[m]) for m in colours]
    fig.legend(handles, list(colours), loc="upper center", ncol=min(len(colours), 6), fontsize=8,
               bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return Figure(fig_id, title, caption, _png(fig))


def condition_scores(agg: Aggregate) -> Figure | None:
    return _bars(agg.scores, "Score per condition", "condition-scores",
                 "Evaluation score under each condition, mean over seeds with its 95% two-stage bootstrap "
                 "interval (seeds, then episodes).", False)


def robustness(agg: Aggregate) -> Figure | None:
    """Per task, the absolute score under clean and each condition (left) beside its change from
    clean (right): a drop read alone lets a policy that never succeeds look robust."""
    drops = _by_task(agg.robustness)
    if not drops:
        return None
    colours = _colours(r.key.method_label for r in agg.robustness)
    width = _bar_width(agg.robustness) + 1
    fig, axes = plt.subplots(len(drops), 2, figsize=(2 * width, 3.3 * len(drops) + 0.4), squeeze=False)
    for row, task in zip(axes, sorted(drops)):
        keys, conds = {r.key for r in drops[task]}, {CLEAN} | {r.condition for r in drops[task]}
        absolute = [r for r in agg.scores if r.key in keys and r.condition in conds]
        _draw_bars(row[0], f"{task}: score", absolute, colours, False)
        _draw_bars(row[1], f"{task}: change from clean", drops[task], colours, True)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[m]) for m in colours]
    fig.legend(handles, list(colours), loc="upper center", ncol=min(len(colours), 6), fontsize=8,
               bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / (3.3 * len(drops) + 0.4)))
    return Figure("robustness", "Robustness",
                  "Left: score under clean and each condition; right: its change from clean (paired by seed and "
                  "evaluation episode; below zero is a loss; paper Figure 5 centre/right). 95% two-stage "
                  "bootstrap intervals (seeds, then episodes).", _png(fig))


# -- suite-level IQM --------------------------------------------------------------------------
def iqm(agg: Aggregate) -> Figure | None:
    common = [r for r in agg.iqm if r.task_set == "common"]  # each method's conditions on one task set
    if not common:
        return None
    conds = list(dict.fromkeys(r.condition for r in common))
    labels = sorted({_iqm_label(r) for r in common})
    colours = _colours(labels)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(conds) + 2), 3.4))
    width = 0.8 / len(labels)
    for j, lab in enumerate(labels):
        rows = [r for r in common if _iqm_label(r) == lab]
        xs = [conds.index(r.condition) + (j - (len(labels) - 1) / 2) * width for r in rows]
        means = [r.estimate.mean for r in rows]
        err = [[r.estimate.mean - r.estimate.ci_low for r in rows], [r.estimate.ci_high - r.estimate.mean for r in rows]]
        ax.bar(xs, means, width, yerr=err, capsize=2, color=colours[lab], label=lab)
    ax.set_xticks(range(len(conds)), conds, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("IQM of normalised score")
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return Figure("iqm", "Suite IQM",
                  "Interquartile mean over task x seed scores (success/100, DMC return/1000), per method over the "
                  "tasks it was evaluated on under every condition (one task set per method), 95% stratified "
                  "two-stage bootstrap interval (strata: tasks).", _png(fig))


def _iqm_label(r) -> str:
    return r.method if r.weights in ("none", "imagenet", "task-trained") else f"{r.method} [{r.weights}]"


# -- compute cost -------------------------------------------------------------------------------
def compute_cost(costs: list[RunCost]) -> Figure | None:
    by_method: dict[str, list[RunCost]] = {}
    for c in costs:
        if c.env_steps > 0 and c.train_phases_s:
            label = c.method if c.weights in ("none", "imagenet", "task-trained") else f"{c.method} [{c.weights}]"
            by_method.setdefault(label, []).append(c)
    if not by_method:
        return None
    methods = sorted(by_method)
    phases = [p for p in _PHASE_ORDER if any(p in c.train_phases_s for cs in by_method.values() for c in cs)]
    phases += sorted({p for cs in by_method.values() for c in cs for p in c.train_phases_s} - set(phases))
    cmap = plt.get_cmap("Set2")
    fig, ax = plt.subplots(figsize=(7.5, 0.55 * len(methods) + 1.6))
    left = np.zeros(len(methods))
    for i, phase in enumerate(phases):
        hours = np.array([np.mean([c.projected_s().get(phase, 0.0) for c in by_method[m]]) / 3600 for m in methods])
        hatch = "//" if phase in ("simulate", "render") else None
        ax.barh(methods, hours, left=left, color=cmap(i % 8), hatch=hatch, label=phase, edgecolor="white")
        left += hours
    # RRL(VAE)'s VAE is built once per task and shared by its seeds: drawn as measured, not projected
    build_h = np.array([(shared_build_s([c.to_dict() for c in by_method[m]]) or 0.0) / 3600 for m in methods])
    if build_h.any():
        ax.barh(methods, build_h, left=left, color="0.6", hatch="xx", edgecolor="white",
                label="encoder build (once per task)")
    ax.set_xlabel(f"hours per run at {PROJECT_STEPS / 1e6:g}M env steps (projected, linear)")
    ax.invert_yaxis()
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, ncol=3, loc="lower right")
    fig.tight_layout()
    return Figure("compute-cost", "Compute cost",
                  f"Training seconds per phase, measured and projected linearly to {PROJECT_STEPS / 1e6:g}M env steps, "
                  "mean over runs (paper Figure 5 left). Hatched phases (simulate, render) are left out of the "
                  "paper's compute definition."
                  + (" The grey cross-hatched segment is a trained encoder's build (RRL(VAE)'s VAE), measured once "
                     "per task and shared by its seeds, so it is not projected." if build_h.any() else ""), _png(fig))


# -- headline ---------------------------------------------------------------------------------------
def headline(results: dict, store_root, agg: Aggregate) -> Figure | None:
    """One PNG for a README: learning curves per task (top row), robustness bars per task (bottom row).

    One colour per method across both rows; the robustness row holds the tasks evaluated under
    a condition other than clean. None when there is neither a curve nor a robustness row.
    """
    curves, metrics = _curves_by_task(results, store_root)
    drops = _by_task([r for r in agg.robustness if r.condition != CLEAN])
    if not curves and not drops:
        return None
    labels = [k.method_label for g in curves.values() for k in g] + [r.key.method_label for rs in drops.values()
                                                                       for r in rs]
    colours = _colours(labels)
    panel_w = [4.2] * len(curves), [_bar_width(rs) for rs in drops.values()]
    width = max(sum(panel_w[0]), sum(panel_w[1]), 6.0)
    rows = [r for r in (curves, drops) if r]
    fig = plt.figure(figsize=(width, 3.6 * len(rows) + 0.5), layout="constrained")
    subs = fig.subfigures(len(rows), 1, squeeze=False)[:, 0]
    k = 0
    if curves:
        axes = subs[k].subplots(1, len(curves), squeeze=False)[0]
        for ax, task in zip(axes, sorted(curves)):
            _draw_curves(ax, task, curves[task], metrics[task], colours, legend=False)
        subs[k].suptitle("Learning curves: training-rollout score vs env steps (mean over seeds, band min-max)",
                         fontsize=10)
        k += 1
    if drops:
        axes = subs[k].subplots(1, len(drops), squeeze=False)[0]
        for ax, task in zip(axes, sorted(drops)):
            _draw_bars(ax, task, drops[task], colours, True)
        subs[k].suptitle("Robustness: score under each condition minus clean, 95% bootstrap interval", fontsize=10)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[m]) for m in colours]
    fig.legend(handles, list(colours), loc="outside lower center", ncol=min(len(colours), 6), fontsize=8,
               frameon=False)
    return Figure("headline", "Headline: learning and robustness",
                  "Top: training-rollout score against env steps per task (paper Figure 4). Bottom: score under each "
                  "condition minus clean, paired by seed and evaluation episode, 95% bootstrap interval (Figure 5).",
                  _png(fig))


# -- severity sweeps ----------------------------------------------------------------------------
def sweeps(agg: Aggregate) -> Figure | None:
    from rrl_bench.report.sweeps import sweep_rows

    rows = sweep_rows(agg)
    if not rows:
        return None
    panels: dict[tuple[str, str], list] = {}
    for r in rows:
        panels.setdefault((r.key.task, r.factor), []).append(r)
    colours = _colours(r.key.method_label for r in rows)
    fig, axes = _grid(len(panels))
    for ax, (task, factor) in zip(axes, sorted(panels)):
        for r in panels[task, factor]:
            xs = [s for s, _ in r.points]
            ys = [e.mean for _, e in r.points]
            err = [[e.mean - e.ci_low for _, e in r.points], [e.ci_high - e.mean for _, e in r.points]]
            c = colours[r.key.method_label]
            ax.errorbar(xs, ys, yerr=err, color=c, marker="o", ms=3, capsize=2, lw=1.2,
                        label=f"{r.key.method_label}: " + (f"half at {r.half_text()}" if r.half_strength is not None
                                                           else "half not reached" if r.defined else "no half (ref < 20%)"))
            if r.half_strength is not None:
                ax.axvline(r.half_strength, color=c, ls=":", lw=1)
        ax.set_title(f"{task}: {factor}", fontsize=9)
        ax.set_xlabel("strength (0: reference, 1: hard)")
        ax.set_ylabel(_y_label(panels[task, factor][0].metric))
        if panels[task, factor][0].metric == "success":
            ax.set_ylim(-3, 103)
        ax.set_xlim(-0.03, 1.03)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return Figure("sweeps", "Severity sweeps",
                  "Score against the strength of one factor, mean over seeds with its 95% bootstrap interval, the "
                  "same evaluation episodes at every level; dotted: where a method falls to half its reference "
                  "score (linear between levels).", _png(fig))


def all_figures(results: dict, store_root, agg: Aggregate, costs: list[RunCost]) -> list[Figure]:
    made = [learning_curves(results, store_root), condition_scores(agg),
            robustness(agg) if any(r.condition != CLEAN for r in agg.robustness) else None,
            sweeps(agg), iqm(agg), compute_cost(costs)]
    return [f for f in made if f is not None]
