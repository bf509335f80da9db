"""The report's results.json: everything the tables show, as data, with its provenance.

This is also the format of a CI baseline (reports/baselines/*.json) and what `compare`
and `leaderboard add` read; both also accept a raw suite results.json and aggregate it.
"""
from __future__ import annotations

from rrl_bench.report.ablation import ablation_rows
from rrl_bench.report.aggregate import Aggregate, aggregate
from rrl_bench.report.claims import check_claims
from rrl_bench.report.cost import RunCost, suite_costs
from rrl_bench.report.sweeps import sweep_rows
from rrl_bench.report.stats import METHOD

KIND = "rrl-bench-summary"
SCHEMA = 1


def unofficial_reasons(results: dict) -> list[str]:
    """Why these numbers must not pass as results; [] when they may."""
    from rrl_bench.core.profiles import PROFILES

    reasons = []
    for prof in sorted({r["profile"] for r in results["runs"]} | set(results.get("profiles") or [results["profile"]])):
        p = PROFILES.get(prof)
        if p is None:
            reasons.append(f"unknown profile {prof!r}")
        elif not p.official:
            reasons.append(f"profile {prof!r}: {p.description}")
    if any(r["encoder_weights"] == "random" for r in results["runs"]):
        reasons.append("random encoder weights (stand-in for ImageNet weights that were not available)")
    return reasons


def build(results: dict, store_root, reps: int = 2000) -> tuple[dict, Aggregate, list[RunCost]]:
    agg = aggregate(results, reps=reps)
    costs = suite_costs(results, store_root)
    reasons = unofficial_reasons(results)
    prov = results.get("provenance") or {}
    summary = {
        "kind": KIND, "schema": SCHEMA,
        "suite": results["suite"], "suite_id": results["suite_id"], "profile": results["profile"],
        "official": not reasons, "unofficial_reasons": reasons,
        "conditions": list(results["conditions"]), "eval_episodes": results.get("eval_episodes"),
        "seeds": sorted({int(r["seed"]) for r in results["runs"]}),
        "tasks": sorted({r["task"] for r in results["runs"]}),
        "methods": list(dict.fromkeys(r["method"] for r in results["runs"])),
        "encoder_weights": sorted({r["encoder_weights"] for r in results["runs"]}),
        "provenance": prov, "code_version": prov.get("code_version"), "created": results.get("created"),
        "wall_seconds": results.get("wall_seconds"),
        "runs_executed": results.get("runs_executed"), "n_runs": len(results["runs"]),
        "bootstrap": {"reps": reps, "alpha": 0.05, "method": METHOD},
        "scores": [r.to_dict() for r in agg.scores],
        "robustness": [r.to_dict() for r in agg.robustness],
        "retained": [r.to_dict() for r in agg.retained],
        "iqm": [r.to_dict() for r in agg.iqm],
        "sweeps": [r.to_dict() for r in sweep_rows(agg)],
        "cost": [c.to_dict() for c in costs],
        "excluded": list(agg.excluded), "failures": dict(results.get("failures") or {}),
        "sources": list(results.get("sources") or []),
        "claims": [c.to_dict() for c in check_claims(results, costs, reps=reps)],
        "ablations": [a.to_dict() for a in ablation_rows(results, costs, reps=reps)],
    }
    return summary, agg, costs


def is_summary(data: dict) -> bool:
    return data.get("kind") == KIND
