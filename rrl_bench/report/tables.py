"""The report's tables, built once from the summary and rendered by html.py and markdown.py."""
from __future__ import annotations

from dataclasses import dataclass

from rrl_bench.perturb import get_condition
from rrl_bench.report.cost import PROJECT_STEPS, shared_build_s


@dataclass(frozen=True)
class Table:
    id: str
    title: str
    note: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


def method_label(row: dict) -> str:
    w = row["weights"]
    return row["method"] if w in ("none", "imagenet", "task-trained") else f"{row['method']} [{w}]"


def fmt(x, digits: int = 1) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def interval(row: dict, digits: int = 1) -> str:
    if row["ci_over"] == "none":
        return f"{fmt(row['mean'], digits)}"
    return f"{fmt(row['mean'], digits)} [{fmt(row['ci_low'], digits)}, {fmt(row['ci_high'], digits)}]"


def _by_condition(rows: list[dict], conditions: list[str], digits: int = 1, text: str | None = None) -> tuple[tuple, tuple]:
    keyed: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        keyed.setdefault((r["task"], method_label(r), r["metric"]), {})[r["condition"]] = r
    conds = [c for c in conditions if any(c in v for v in keyed.values())]
    out = []
    for (task, label, metric), cells in keyed.items():
        seeds = max(c["n_seeds"] for c in cells.values())
        out.append((task, label, "success %" if metric == "success" else "return", str(seeds),
                    *((cells[c][text] if text else interval(cells[c], digits)) if c in cells else "-"
                      for c in conds)))
    return ("task", "method", "metric", "seeds", *conds), tuple(out)


def scores_table(summary: dict) -> Table:
    header, rows = _by_condition(summary["scores"], summary["conditions"])
    eps = summary.get("eval_episodes")
    eps = " or ".join(map(str, eps)) + " (by suite)" if isinstance(eps, list) else eps
    return Table("scores", "Scores", "Mean over seeds [95% two-stage bootstrap interval: seeds, then episodes "
                 f"within each]; success in % of evaluation episodes, return for DMC; {eps} episodes per condition.",
                 header, rows)


def robustness_table(summary: dict) -> Table:
    shares = {(r["task"], method_label(r), r["condition"]): r for r in summary.get("retained") or []}
    cells = []
    for r in summary["robustness"]:
        share = shares.get((r["task"], method_label(r), r["condition"]))
        cells.append({**r, "_text": interval(r) + (f"; keeps {interval(share, 0)}%" if share else "")})
    header, rows = _by_condition(cells, summary["conditions"], text="_text")
    return Table("robustness", "Robustness (score under condition minus clean)",
                 "Change from clean, paired by training seed and evaluation episode (negative is a loss), "
                 "[95% two-stage bootstrap interval]; 'keeps': the score under the condition as a share of "
                 "clean, shown only where clean success is at least 20% (or the clean return positive): a "
                 "policy that never succeeds has nothing to keep. Absolute scores: the Scores table.", header, rows)


def iqm_table(summary: dict) -> Table:
    rows = tuple((method_label(r), r["condition"], interval(r, 3), r.get("task_set", "common"),
                  ", ".join(r["tasks"]), str(r["n_seeds"]), r["ci_over"]) for r in summary["iqm"])
    return Table("iqm", "Suite IQM (normalised score)",
                 "Interquartile mean over task x seed scores (success/100, DMC return/1000), 95% stratified "
                 "two-stage bootstrap (strata: tasks). 'common': the tasks on which the method was evaluated "
                 "under every condition, so its rows compare conditions on one task set; 'clean, all tasks': "
                 "clean over every task the method has.",
                 ("method", "condition", "IQM [95% CI]", "task set", "tasks", "seeds/task", "resampled"), rows)


def sweep_table(summary: dict) -> Table:
    strengths = sorted({p["strength"] for r in summary["sweeps"] for p in r["points"]})
    rows = []
    for r in summary["sweeps"]:
        at = {p["strength"]: p for p in r["points"]}
        area = r.get("normalised_area")
        rows.append((r["task"], method_label(r), r["factor"], r["reference"], r["half_score"],
                     interval(area, 2) if area else "-", *(interval(at[s]) if s in at else "-" for s in strengths)))
    return Table("sweeps", "Severity sweeps",
                 "Score at each strength (0: the reference, the factor at strength 0 or else clean; 1: the "
                 "factor's hard ranges), mean over seeds [95% two-stage bootstrap interval], the same evaluation episodes at "
                 "every level. 'half at' is the strength where the score, linear between levels, first falls to "
                 "half the reference score. 'area': the area under the curve over the reference score times the "
                 "strengths' span (1: no loss at any level), with its interval, where the reference is informative.",
                 ("task", "method", "factor", "reference", "half at", "area", *(f"@{s:g}" for s in strengths)),
                 tuple(rows))


def _sci(x) -> str:
    return "-" if not x else f"{x:.3g}"


def _mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None


def cost_table(summary: dict) -> Table:
    groups: dict[tuple, list[dict]] = {}
    for c in summary["cost"]:
        groups.setdefault((c["task"], method_label(c)), []).append(c)
    rows = []
    for (task, label), runs in groups.items():
        phase_names = sorted({k for c in runs for k in c["train_phases_s"]})
        phases = {k: _mean([c["train_phases_s"].get(k, 0.0) for c in runs]) for k in phase_names}
        shown = ", ".join(f"{k} {v:.1f}" for k, v in sorted(phases.items(), key=lambda kv: -kv[1]) if v >= 0.05)
        stepped = [c for c in runs if c["env_steps"]]
        h4 = _mean([c["projected_4m_learning_s"] / 3600 for c in stepped])
        h4_all = _mean([sum(c["projected_4m_s"].values()) / 3600 for c in stepped])
        rows.append((task, label, str(len(runs)), fmt(_mean([c["env_steps"] for c in runs]), 0),
                     fmt(shared_build_s(runs)),
                     fmt(_mean([c["train_total_s"] for c in runs])), shown or "-",
                     fmt(_mean([c["eval_s"].get("total") for c in runs])), _sci(runs[0]["flops_per_frame"]),
                     _sci(_mean([c["total_flops"] for c in runs])), fmt(h4, 2), fmt(h4_all, 2),
                     ", ".join(sorted({c["device"] for c in runs}))))
    return Table("cost", "Compute cost (mean per run)",
                 f"Seconds measured on this machine, mean over the seeds of each row (per-run values in results.json); "
                 f"'h @{PROJECT_STEPS / 1e6:g}M' projects training linearly to {PROJECT_STEPS / 1e6:g}M env steps: "
                 "'learning' leaves out simulate and render as the paper does, 'all' keeps them. 'encoder build s': "
                 "an encoder trained for the benchmark (RRL(VAE): collecting frames and training the VAE), built once "
                 "per task and shared by its runs, not counted in 'train s'. FLOPs: one encoder forward pass per "
                 "frame, and over training (env steps x cameras).",
                 ("task", "method", "runs", "env steps", "encoder build s", "train s", "train s per phase", "eval s",
                  "FLOPs/frame", "FLOPs total", f"h @{PROJECT_STEPS / 1e6:g}M learning",
                  f"h @{PROJECT_STEPS / 1e6:g}M all", "device"),
                 tuple(rows))


def claims_table(summary: dict) -> Table:
    from rrl_bench.report.claims import CLAIMS, MARGIN, OVERALL, STRUGGLE

    rows = []
    for c in summary.get("claims") or []:
        statement, paper = CLAIMS[c["claim"]]
        overall = c["scope"] == OVERALL
        informative = "" if overall else ("yes" if c.get("informative", True) else f"no: {c.get('why_not')}")
        rows.append((f"({c['claim']}) {statement}" if overall else f"({c['claim']})", paper if overall else "",
                     c["scope"] + (f", {c['part']}" if c.get("part") else ""),
                     c["text"] or "-", c["verdict"], informative,
                     "; ".join(x for x in (c["note"], f"rule: {c['rule']}" if overall else "") if x)))
    return Table("claims", "The paper's claims at this scale",
                 "Measured: mean over seeds [95% two-stage bootstrap interval: seeds, then episodes]; a difference "
                 "is paired by training seed and evaluation episode; 'struggles' = clean success interval below "
                 f"{STRUGGLE:g}%, 'learns' = clean success at least {STRUGGLE:g}%, 'approaches' = within {MARGIN:g} "
                 "points. A row is informative when the methods it compares learn (and, for (a), at equal samples); "
                 "the overall verdict counts informative rows only. Every row gives both methods' env samples and "
                 "training seconds, and says UNEQUAL where they differ. RRL is RRL(EfficientNet-Lite0) where run, "
                 "else RRL (the paper: ResNet34). Our setting differs from the paper's in encoder, demonstrations and "
                 f"budget (profile {summary['profile']}; the paper: Table II, 4M+ samples); rules per verdict in "
                 "rrl_bench/report/claims.py.",
                 ("claim", "paper", "scope", "measured [95% CI]", "verdict", "informative", "note"), tuple(rows))


def ablation_table(summary: dict) -> Table:
    rows = []
    for a in summary["ablations"]:
        t = a["text"]
        clean = a["condition"] == "clean"
        share = "-" if a["share"] is None else f"{100 * a['share']:.0f}%"
        rows.append((a["task"], f"{a['variant']} vs {a['reference']}", condition_label(a["condition"]),
                     t["reference_value"], t["variant_value"], t["difference"], "" if clean else share, a["pairing"]))
    changes = "; ".join(sorted({f"{a['variant']}: {a['change']}" for a in summary["ablations"]}))
    return Table("ablations", "Ablations: a variant beside the method it changes",
                 "clean rows: success of the reference and the variant, and the variant's clean cost (variant - "
                 "reference); other rows: each method's change from its own clean, and d = the variant's change - "
                 "the reference's (positive: the variant loses less), with the share of the reference's drop that d "
                 "is. Mean over seeds [95% two-stage bootstrap interval], paired by training seed and evaluation "
                 f"episode (rrl_bench/report/ablation.py). {changes}.",
                 ("task", "variant", "condition", "reference", "variant", "difference", "share of drop removed",
                  "pairing"), tuple(rows))


def _measured_claims(summary: dict) -> bool:
    return any(c["verdict"] != "not measured" for c in summary.get("claims") or [])


def condition_label(condition_id: str) -> str:
    """The id, tagged where the condition is not a static distractor: a dynamics factor changes
    the physics by design, a moving one changes every step."""
    try:
        cond = get_condition(condition_id)
    except ValueError:  # a preset since removed: the id as recorded
        return condition_id
    return condition_id + (" (dynamics)" if cond.dynamics else " (moving)" if cond.moving else "")


def provenance_rows(summary: dict) -> tuple[tuple[str, str], ...]:
    p = summary.get("provenance") or {}
    items = [("suite", f"{summary['suite']} ({summary['suite_id']})"), ("profile", summary["profile"]),
             ("status", "official" if summary["official"] else "UNOFFICIAL: " + "; ".join(summary["unofficial_reasons"])),
             ("code version", f"{p.get('code_version')} (git {p.get('git_commit') or 'unknown'})"),
             ("encoder weights", ", ".join(summary["encoder_weights"])),
             ("tasks", ", ".join(summary["tasks"])), ("methods", ", ".join(summary["methods"])),
             ("seeds", ", ".join(map(str, summary["seeds"]))), ("conditions", ", ".join(condition_label(c) for c in summary["conditions"])),
             ("evaluation episodes", str(summary.get("eval_episodes"))),
             ("device", f"{p.get('device')} on host {p.get('host')}"),
             ("software", f"python {p.get('python')}, mujoco {p.get('mujoco')}, torch {p.get('torch')}, "
                          f"numpy {p.get('numpy')}"),
             ("created", f"{summary.get('created')}; the last `rrl-bench run` took {fmt(summary.get('wall_seconds'))} s "
                         f"and executed {summary.get('runs_executed')} of {summary.get('n_runs')} runs "
                         "(the others were already done)")]
    sources = summary.get("sources") or []
    if len(sources) > 1:
        items[-1] = ("created", f"{summary.get('created')} (latest source); {len(sources)} sources joined")
        items += [(f"source {i + 1}", f"{s['path']}: {s['suite_id']}, {s['n_runs']} runs, created {s.get('created')}, "
                                      f"the last run took {fmt(s.get('wall_seconds'))} s and executed "
                                      f"{s.get('runs_executed')}; git {s.get('git_commit') or 'unknown'}, host "
                                      f"{s.get('host')}") for i, s in enumerate(sources)]
    elif sources:
        items.append(("source", sources[0]["path"]))
    if summary["failures"]:
        items.append(("failed runs", "; ".join(f"{k}: {v}" for k, v in summary["failures"].items())))
    if summary["excluded"]:
        items.append(("left out", "; ".join(summary["excluded"])))
    return tuple(items)


def all_tables(summary: dict) -> list[Table]:
    tables = [claims_table(summary)] if _measured_claims(summary) else []
    tables.append(scores_table(summary))
    if summary["robustness"]:
        tables.append(robustness_table(summary))
    if summary.get("ablations"):
        tables.append(ablation_table(summary))
    if summary.get("sweeps"):
        tables.append(sweep_table(summary))
    if summary["iqm"]:
        tables.append(iqm_table(summary))
    tables.append(cost_table(summary))
    return tables
