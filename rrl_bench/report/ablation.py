"""Ablations: a method variant beside the method it changes, per task and condition.

A variant is a built-in method that changes one thing of another (VARIANTS) or a method
defined from a base (a suite's [[method]] table, MethodSpec.base). Where both were run on a
task, each condition gets a row, on the training seeds both have: clean, the two methods' clean success and the variant's clean
cost (variant - reference); every other condition, each method's change from its own clean
(condition - clean) and the drop the variant removes, d = variant's change - reference's
change (positive: the variant loses less), with the share of the reference's drop that d is.
Every difference is paired as the claims pair them (training seed with training seed,
evaluation episode with evaluation episode, over what both have; claims.py), with its 95%
two-stage bootstrap interval; the share is a ratio of means, without one.
"""
from __future__ import annotations

from dataclasses import dataclass

from rrl_bench.report.aggregate import CLEAN
from rrl_bench.report.claims import estimate_of, method_scopes, paired_minus, pairing_note, show_estimate
from rrl_bench.report.cost import RunCost
from rrl_bench.report.stats import REPS, Estimate

# variant -> (reference, what the variant changes)
VARIANTS = {
    "RRL(EfficientNet-Lite0, floored scale)": ("RRL(EfficientNet-Lite0)", "the policy's input scale floored at 0.01"),
}


@dataclass(frozen=True)
class AblationRow:
    task: str
    variant: str
    reference: str
    change: str  # what the variant changes
    condition: str
    reference_value: Estimate  # clean: success; else: change from clean
    variant_value: Estimate
    difference: Estimate  # clean: variant - reference; else: variant's change - reference's
    share: float | None  # of the reference's drop, removed by the variant (None: no drop)
    pairing: str

    def to_dict(self) -> dict:
        return {"task": self.task, "variant": self.variant, "reference": self.reference, "change": self.change,
                "condition": self.condition, "reference_value": self.reference_value.to_dict(),
                "variant_value": self.variant_value.to_dict(), "difference": self.difference.to_dict(),
                "share": self.share, "pairing": self.pairing,
                "text": {k: show_estimate(getattr(self, k), "") for k in ("reference_value", "variant_value", "difference")}}


def variant_pairs(results: dict) -> dict[str, tuple[str, str]]:
    """Every variant run here whose reference is known: built-in ones and defined methods."""
    pairs = dict(VARIANTS)
    for mid, table in (results.get("defined_methods") or {}).items():
        pairs.setdefault(mid, (table["base"], table.get("description") or f"defined from {table['base']}"))
    return pairs


def _on(per_seed: dict, seeds: set) -> dict:
    return {k: x for k, x in per_seed.items() if k in seeds}


def ablation_rows(results: dict, costs: list[RunCost], reps: int = REPS) -> list[AblationRow]:
    pairs = variant_pairs(results)
    rows = []
    for (task, _profile, setting), groups in method_scopes(results, costs).items():
        for variant, (reference, change) in pairs.items():
            if variant not in groups or reference not in groups:
                continue
            v, r = groups[variant], groups[reference]
            seeds = set(v.runs) & set(r.runs)  # every figure on the seeds both have: the columns match d
            vc, rc = _on(v.scores(CLEAN), seeds), _on(r.scores(CLEAN), seeds)
            label = task + (f" ({setting})" if setting else "")
            ev, er, d = estimate_of(vc, reps), estimate_of(rc, reps), estimate_of(paired_minus(vc, rc), reps)
            if ev is None or er is None or d is None:
                continue
            rows.append(AblationRow(label, variant, reference, change, CLEAN, er, ev, d, None, pairing_note(d)))
            for cond in (c for c in results["conditions"] if c != CLEAN):
                r_drop, v_drop = paired_minus(_on(r.scores(cond), seeds), rc), paired_minus(_on(v.scores(cond), seeds), vc)
                er, ev, d = estimate_of(r_drop, reps), estimate_of(v_drop, reps), estimate_of(paired_minus(v_drop, r_drop), reps)
                if er is None or ev is None or d is None:
                    continue
                share = d.mean / -er.mean if er.mean < 0 else None
                rows.append(AblationRow(label, variant, reference, change, cond, er, ev, d, share, pairing_note(d)))
    return rows
