"""The paper's claims as a table: the measured figures, their 95% intervals and a verdict.

"RRL" is the RRL-family row present on a task: RRL(EfficientNet-Lite0) where it was run,
else RRL (ImageNet weights are preferred over random ones when both were run). Claims (a)-(d)
are checked on success tasks (Adroit), per task and profile; (e) on any task.

Every figure is a mean over training seeds with its 95% bootstrap interval
(stats.bootstrap_mean, seed 0: the same input always gives the same intervals and verdicts).
A difference d between two methods is paired: seed s of one with seed s of the other, and
evaluation episodes by their episode seed (every method is evaluated on the same ones), over
the seeds and episodes both have; [lo, hi] is its interval. A method "struggles" on a task
when the upper end of its clean-success interval is below STRUGGLE (20%).

  (a) RRL approaches DAPG(State) (Fig. 4): d = RRL - DAPG(State), clean success points.
      holds if lo >= -MARGIN (RRL within 10 points or better); does not hold if hi < -MARGIN;
      cannot tell otherwise, or when DAPG(State) itself struggles.
  (b) NPG(State) without demonstrations struggles (Fig. 4): NPG(State) clean success and
      d = DAPG(State) - NPG(State). holds if NPG(State) struggles and lo > 0; does not hold if
      NPG(State)'s interval lies at or above 20% (lo >= STRUGGLE); cannot tell otherwise.
  (c) RRL beats RRL(VAE) (Fig. 7): d = RRL - RRL(VAE), clean success.
      holds if lo > 0; does not hold if hi < 0; cannot tell otherwise.
  (d) RRL's success drops less than FERM's under each visual distractor (Fig. 5), one row per
      distractor: d = (RRL[c] - RRL[clean]) - (FERM[c] - FERM[clean]), paired as above
      (positive: RRL loses less). holds if lo > 0; does not hold if hi < 0; cannot tell
      otherwise, or when RRL or FERM struggles on clean (a policy that never succeeds has
      nothing to lose).
  (e) FERM costs more compute per sample than RRL (Fig. 5), two rows per task:
      seconds: d = FERM - RRL training seconds per env step without simulate and render
      (cost.py's learning seconds, the paper's compute), paired by seed; holds if lo > 0,
      does not hold if hi < 0, cannot tell otherwise.
      FLOPs: training FLOPs per env step (a count, no interval; RRL: the frozen encoder's
      forward per frame x cameras; FERM: every SAC and CURL update plus acting, counted by
      the trainer): holds if FERM's > RRL's, does not hold if lower, cannot tell if equal;
      not measured when a run recorded no FLOPs.
  Overall, per claim, over its measured rows: holds if every row holds; does not hold if any
  row does not hold; cannot tell otherwise; not measured when no row was (methods missing).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.report.aggregate import CLEAN, GroupKey, _matrix, episode_scores, group_key, usable_runs
from rrl_bench.report.cost import RunCost
from rrl_bench.report.stats import REPS, Estimate, bootstrap_mean

HOLDS, FAILS, UNCLEAR, UNMEASURED = "holds", "does not hold", "cannot tell at this scale", "not measured"
VERDICTS = (HOLDS, FAILS, UNCLEAR, UNMEASURED)
RRL_PREFERENCE = ("RRL(EfficientNet-Lite0)", "RRL")
MARGIN = 10.0  # (a): "approaches" = within this many success points
STRUGGLE = 20.0  # clean success (%) below which a method struggles
VISUAL_DISTRACTORS = ("light-position", "light-direction", "object-color", "random-object")
DAPG, NPG, VAE, FERM = "DAPG(State)", "NPG(State)", "RRL(VAE)", "FERM"

CLAIMS = {  # id: (statement, paper figure)
    "a": ("RRL approaches DAPG(State) on clean success", "Fig. 4"),
    "b": ("NPG(State) without demonstrations struggles", "Fig. 4"),
    "c": ("RRL beats RRL(VAE)", "Fig. 7"),
    "d": ("RRL's success drops less than FERM's under each visual distractor", "Fig. 5"),
    "e": ("FERM costs more compute per sample than RRL", "Fig. 5"),
}
RULES = {
    "a": f"d = RRL - DAPG(State) clean success; holds if lo >= -{MARGIN:g}, does not hold if hi < -{MARGIN:g}; "
         "cannot tell otherwise or when DAPG(State) struggles",
    "b": f"holds if NPG(State) clean success hi < {STRUGGLE:g}% and DAPG(State) - NPG(State) lo > 0; does not hold "
         f"if NPG(State) lo >= {STRUGGLE:g}%",
    "c": "d = RRL - RRL(VAE) clean success; holds if lo > 0, does not hold if hi < 0",
    "d": "per distractor, d = RRL's (condition - clean) minus FERM's; holds if lo > 0, does not hold if hi < 0; "
         f"cannot tell when RRL or FERM struggles on clean (hi < {STRUGGLE:g}%)",
    "e": "d = FERM - RRL training seconds per env step (no simulate/render); holds if lo > 0, does not hold if "
         "hi < 0; FLOPs per env step compared as counts",
}
OVERALL = "overall"


@dataclass(frozen=True)
class ClaimRow:
    claim: str  # "a".."e"
    scope: str  # a task (with its profile when several), or OVERALL
    condition: str
    measure: str  # what the figures are
    figures: tuple[tuple[str, object], ...]  # (label, Estimate | number | None)
    verdict: str
    note: str = ""
    unit: str = ""  # "" | " ms" | " FLOPs"; how `text` prints the figures
    part: str = ""  # what tells rows of one task apart: the distractor (d), "seconds" or "FLOPs" (e)

    @property
    def text(self) -> str:
        if self.scope == OVERALL:
            n = dict(self.figures)
            return (f"holds on {n['holds']} of {n['of rows']} rows, does not hold on {n['does not hold']}, "
                    f"cannot tell on {n['cannot tell']}") if n else "-"
        return "; ".join(f"{label} {_show(v, self.unit)}" for label, v in self.figures)

    def to_dict(self) -> dict:
        statement, paper = CLAIMS[self.claim]
        out = {"claim": self.claim, "statement": statement, "paper": paper, "scope": self.scope,
               "condition": self.condition, "part": self.part, "measure": self.measure, "verdict": self.verdict,
               "note": self.note, "text": self.text,
               "figures": {k: (v.to_dict() if isinstance(v, Estimate) else v) for k, v in self.figures}}
        if self.scope == OVERALL:
            out["rule"] = RULES[self.claim]
        return out


def _show(v, unit: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, Estimate):
        f = (lambda x: f"{x:.3g}") if unit else (lambda x: f"{x:.1f}")
        body = f(v.mean) if v.ci_over == "none" else f"{f(v.mean)} [{f(v.ci_low)}, {f(v.ci_high)}]"
        return body + unit
    if isinstance(v, float):
        return f"{v:.3g}{unit}"
    return str(v)


# -- inputs -----------------------------------------------------------------------------------
PerSeed = dict[int, dict[int, float]]  # training seed -> {evaluation episode seed: score}


@dataclass(frozen=True)
class _Group:
    key: GroupKey
    runs: dict[int, dict]  # seed -> run

    def scores(self, cond: str) -> PerSeed:
        return {s: episode_scores(r["conditions"][cond]) for s, r in sorted(self.runs.items())
                if cond in r["conditions"]}

    def metric(self) -> str | None:
        return next((c["metric"] for r in self.runs.values() for c in r["conditions"].values()), None)


def _preference(key: GroupKey) -> tuple:
    """Within a task, profile and method: ImageNet weights first, random ones last."""
    return (key.task, key.profile, key.method, key.weights == "random", key.weights != "imagenet", key.weights,
            key.encoder)


def _scopes(results: dict) -> dict[tuple[str, str], dict[str, _Group]]:
    """(task, profile) -> {method: its preferred group}."""
    runs, _ = usable_runs(results)
    by: dict[GroupKey, dict[int, dict]] = {}
    for r in runs:
        by.setdefault(group_key(r), {})[int(r["seed"])] = r
    out: dict[tuple[str, str], dict[str, _Group]] = {}
    for key in sorted(by, key=_preference):
        out.setdefault((key.task, key.profile), {}).setdefault(key.method, _Group(key, by[key]))
    return dict(sorted(out.items()))


def _estimate(per_seed: PerSeed, reps: int) -> Estimate | None:
    if not per_seed:
        return None
    m = _matrix([per_seed[s] for s in sorted(per_seed)])
    return bootstrap_mean(m, reps, seed=0) if m.shape[1] else None


def _minus(a: PerSeed, b: PerSeed) -> PerSeed:
    """a - b paired by training seed and episode seed, over what both have."""
    return {s: {e: a[s][e] - b[s][e] for e in a[s] if e in b[s]} for s in sorted(set(a) & set(b))}


def _struggles(e: Estimate) -> bool:
    return e.ci_high < STRUGGLE


def _sign(d: Estimate, threshold: float = 0.0, inclusive: bool = False) -> str:
    """holds above the threshold with the whole interval, does not hold below it, else cannot tell."""
    if d.ci_low > threshold or (inclusive and d.ci_low >= threshold):
        return HOLDS
    if d.ci_high < threshold:
        return FAILS
    return UNCLEAR


def _pairing(d: Estimate) -> str:
    return (f"{d.n_seeds} seed(s) paired, {d.n_episodes} episodes each"
            + (" (one seed: the interval covers evaluation noise only)" if d.ci_over == "episodes" else ""))


# -- the claims ---------------------------------------------------------------------------------
def _rrl(groups: dict[str, _Group]) -> _Group | None:
    return next((groups[m] for m in RRL_PREFERENCE if m in groups), None)


def _label(g: _Group) -> str:
    return g.key.method_label


def _clean_pair(claim, scope, a: _Group, b: _Group, reps, rule) -> ClaimRow | None:
    ea, eb = _estimate(a.scores(CLEAN), reps), _estimate(b.scores(CLEAN), reps)
    d = _estimate(_minus(a.scores(CLEAN), b.scores(CLEAN)), reps)
    if ea is None or eb is None or d is None:
        return None
    verdict, note = rule(ea, eb, d)
    return ClaimRow(claim, scope, CLEAN, f"{_label(a)} - {_label(b)}, clean success (points)",
                    ((_label(a), ea), (_label(b), eb), ("difference", d)), verdict,
                    "; ".join(x for x in (note, _pairing(d)) if x))


def _rule_a(rrl: Estimate, dapg: Estimate, d: Estimate) -> tuple[str, str]:
    if _struggles(dapg):
        return UNCLEAR, f"DAPG(State) itself struggles (< {STRUGGLE:g}%): nothing to approach at this budget"
    return _sign(d, -MARGIN, inclusive=True), f"approaches = within {MARGIN:g} points or better"


def _rule_b(dapg: Estimate, npg: Estimate, d: Estimate) -> tuple[str, str]:
    if npg.ci_low >= STRUGGLE:
        return FAILS, f"NPG(State) reaches {STRUGGLE:g}% or more"
    if _struggles(npg) and d.ci_low > 0:
        return HOLDS, f"NPG(State) below {STRUGGLE:g}%, DAPG(State) clearly above it"
    if _struggles(npg):
        return UNCLEAR, "NPG(State) struggles, but so does DAPG(State) (no clear gap): the two cannot be told apart here"
    return UNCLEAR, f"NPG(State)'s interval straddles {STRUGGLE:g}%"


def _rule_c(rrl: Estimate, vae: Estimate, d: Estimate) -> tuple[str, str]:
    return _sign(d), ""


def _drops(scope, rrl: _Group, ferm: _Group, reps) -> list[ClaimRow]:
    rows = []
    rc, fc = rrl.scores(CLEAN), ferm.scores(CLEAN)
    erc, efc = _estimate(rc, reps), _estimate(fc, reps)
    if erc is None or efc is None:
        return rows
    for cond in VISUAL_DISTRACTORS:
        r_drop, f_drop = _minus(rrl.scores(cond), rc), _minus(ferm.scores(cond), fc)
        er, ef = _estimate(r_drop, reps), _estimate(f_drop, reps)
        d = _estimate(_minus(r_drop, f_drop), reps)
        if er is None or ef is None or d is None:
            continue
        weak = [_label(g) for g, e in ((rrl, erc), (ferm, efc)) if _struggles(e)]
        verdict = UNCLEAR if weak else _sign(d)
        note = (f"{' and '.join(weak)} struggle(s) on clean: nothing to lose; " if weak else "") + \
            f"clean: {_label(rrl)} {_show(erc, '')}, {_label(ferm)} {_show(efc, '')}; {_pairing(d)}"
        rows.append(ClaimRow("d", scope, cond, f"change from clean (points); difference > 0: {_label(rrl)} loses less",
                             ((f"{_label(rrl)} change", er), (f"{_label(ferm)} change", ef), ("difference", d)),
                             verdict, note, part=cond))
    return rows


def _cost(scope, rrl: _Group, ferm: _Group, costs: list[RunCost], reps) -> list[ClaimRow]:
    def mine(g: _Group) -> dict[int, RunCost]:
        k = g.key
        return {c.seed: c for c in costs if (c.task, c.method, c.encoder, c.weights, c.profile) ==
                (k.task, k.method, k.encoder, k.weights, k.profile) and c.env_steps > 0 and c.train_phases_s}

    cr, cf = mine(rrl), mine(ferm)
    if not cr or not cf:
        return []
    ms = {lab: {s: {0: 1000.0 * c.learning_s / c.env_steps} for s, c in cs.items()} for lab, cs in
          ((_label(rrl), cr), (_label(ferm), cf))}
    er, ef = _estimate(ms[_label(rrl)], reps), _estimate(ms[_label(ferm)], reps)
    rows = []
    d = _estimate(_minus(ms[_label(ferm)], ms[_label(rrl)]), reps)
    if d is not None:
        every = {lab: np.mean([1000.0 * c.train_total_s / c.env_steps for c in cs.values()])
                 for lab, cs in ((_label(rrl), cr), (_label(ferm), cf))}
        ratio = f"FERM/RRL {ef.mean / er.mean:.3g}x; " if er.mean > 0 else ""
        rows.append(ClaimRow("e", scope, "", "training ms per env step, without simulate and render",
                             ((_label(ferm), ef), (_label(rrl), er), ("difference", d)), _sign(d),
                             ratio + "with simulate and render: "
                             + ", ".join(f"{k} {v:.3g} ms" for k, v in every.items())
                             + f"; {d.n_seeds} seed(s) paired", " ms", "seconds"))
    fl = {lab: _flops_per_step(cs) for lab, cs in ((_label(rrl), cr), (_label(ferm), cf))}
    fr, ff = fl[_label(rrl)], fl[_label(ferm)]
    if fr is None or ff is None:
        missing = [lab for lab, v in fl.items() if v is None]
        verdict, note = UNMEASURED, f"{' and '.join(missing)}: no training FLOPs recorded in the run's provenance"
    else:
        verdict = HOLDS if ff > fr else FAILS if ff < fr else UNCLEAR
        note = f"FERM/RRL {ff / fr:.3g}x" if fr else ""
        recounted = [lab for lab, cs in ((_label(rrl), cr), (_label(ferm), cf)) if any(c.flops_recounted for c in cs.values())]
        if recounted:
            note += f"; {' and '.join(recounted)} counted after training (scripts/recount_sac_flops.py)"
    rows.append(ClaimRow("e", scope, "", "training FLOPs per env step (RRL: encoder forward per frame x cameras; "
                         "FERM: SAC and CURL updates + acting)",
                         ((_label(ferm), ff), (_label(rrl), fr)), verdict, note, " FLOPs", "FLOPs"))
    return rows


def _flops_per_step(cs: dict[int, RunCost]) -> float | None:
    vals = [c.total_flops / c.env_steps for c in cs.values() if c.total_flops and c.env_steps]
    return float(np.mean(vals)) if vals and len(vals) == len(cs) else None


def _overall(claim: str, rows: list[ClaimRow], rrl_names: list[str], missing: dict[str, list[str]]) -> ClaimRow:
    measured = [r for r in rows if r.verdict != UNMEASURED]
    counts = {v: sum(r.verdict == v for r in measured) for v in (HOLDS, FAILS, UNCLEAR)}
    if not measured:
        verdict = UNMEASURED
    elif counts[HOLDS] == len(measured):
        verdict = HOLDS
    elif counts[FAILS]:
        verdict = FAILS
    else:
        verdict = UNCLEAR
    figures = (("holds", counts[HOLDS]), ("does not hold", counts[FAILS]), ("cannot tell", counts[UNCLEAR]),
               ("of rows", len(measured)))
    notes = []
    if rrl_names and claim != "b":
        notes.append("RRL = " + ", ".join(rrl_names))
    for what, scopes in missing.items():
        notes.append(f"not measured on {', '.join(scopes)}: {what}")
    return ClaimRow(claim, OVERALL, "", "rows by verdict", figures if measured else (), verdict, "; ".join(notes))


def check_claims(results: dict, costs: list[RunCost], reps: int = REPS) -> list[ClaimRow]:
    """Overall row first, then one row per task (and distractor / measure), for claims a-e."""
    scopes = _scopes(results)
    profiles = {p for _, p in scopes}
    per: dict[str, list[ClaimRow]] = {c: [] for c in CLAIMS}
    missing: dict[str, dict[str, list[str]]] = {c: {} for c in CLAIMS}
    rrl_names: dict[str, list[str]] = {c: [] for c in CLAIMS}
    needs = {"a": ("RRL", DAPG), "b": (DAPG, NPG), "c": ("RRL", VAE), "d": ("RRL", FERM), "e": ("RRL", FERM)}
    for (task, profile), groups in scopes.items():
        scope = f"{task} [{profile}]" if len(profiles) > 1 else task
        rrl = _rrl(groups)
        success = any(g.metric() == "success" for g in groups.values())
        for claim, methods in needs.items():
            if claim != "e" and not success:
                continue
            got = {m: (rrl if m == "RRL" else groups.get(m)) for m in methods}
            absent = [("RRL(EfficientNet-Lite0) or RRL" if m == "RRL" else m) for m, g in got.items() if g is None]
            if absent:
                missing[claim].setdefault(" and ".join(absent) + " missing", []).append(scope)
                continue
            a, b = (got[m] for m in methods)
            if rrl is not None and "RRL" in methods and _label(rrl) not in rrl_names[claim]:
                rrl_names[claim].append(_label(rrl))
            if claim == "a":
                rows = [_clean_pair("a", scope, a, b, reps, _rule_a)]
            elif claim == "b":
                rows = [_clean_pair("b", scope, a, b, reps, _rule_b)]
            elif claim == "c":
                rows = [_clean_pair("c", scope, a, b, reps, _rule_c)]
            elif claim == "d":
                rows = _drops(scope, a, b, reps)
                done = {r.condition for r in rows}
                gone = [c for c in VISUAL_DISTRACTORS if c not in done]
                if gone:
                    missing[claim].setdefault(f"{', '.join(gone)} not evaluated for both", []).append(scope)
            else:
                rows = _cost(scope, a, b, costs, reps)
                if not rows:
                    missing[claim].setdefault("no training cost recorded", []).append(scope)
            per[claim] += [r for r in rows if r is not None]
    out = []
    for claim in CLAIMS:
        out.append(_overall(claim, per[claim], rrl_names[claim], missing[claim]))
        out += per[claim]
    return out
