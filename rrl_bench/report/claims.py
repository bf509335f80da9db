"""The paper's claims as a table: the measured figures, their 95% intervals and a verdict.

"RRL" is the RRL-family row present on a task: RRL(EfficientNet-Lite0) where it was run,
else RRL (ImageNet weights are preferred over random ones when both were run). Claims (a)-(d)
are checked on success tasks (Adroit), per task, profile and demonstration setting (a task's
`... human demos` methods form their own scope, "adroit/door (human demos)"); (e) on any task.

Every figure is a mean over training seeds with its 95% two-stage bootstrap interval
(stats.bootstrap_mean, seed 0: the same input always gives the same intervals and verdicts).
A difference d between two methods is paired: seed s of one with seed s of the other, and
evaluation episodes by their episode seed (every method is evaluated on the same ones), over
the seeds and episodes both have; [lo, hi] is its interval.

Each task row has a verdict and says whether it is informative, i.e. whether its gate passes.
A method "learns" on a task when its clean success (mean) is at least STRUGGLE (20%); a row
that compares methods is uninformative when the methods it needs do not learn (there is
nothing to approach, beat or lose). Every row shows each method's env samples and training
seconds and says when they are unequal (more than 5% apart).

  (a) RRL approaches DAPG(State) (Fig. 4, at equal samples): d = RRL - DAPG(State), clean
      success points. holds if lo >= -MARGIN (RRL within 10 points or better); does not hold
      if hi < -MARGIN; cannot tell otherwise. Compared with DAPG(State, equal samples) where
      it was run; the full-budget DAPG(State) row is the upper reference. Informative only at
      equal samples (a gap at 13x the samples is a budget verdict) and when DAPG(State) learns.
  (b) NPG(State) without demonstrations struggles (Fig. 4): holds if NPG(State)'s clean
      success interval lies below STRUGGLE (hi < 20%), does not hold if at or above it (lo >=
      20%), cannot tell otherwise. Beside it: "demonstrations help", DAPG(State) - NPG(State).
  (c) RRL beats RRL(VAE) (Fig. 7): d = RRL - RRL(VAE), clean success; holds if lo > 0, does
      not hold if hi < 0. Uninformative when neither learns.
  (d) RRL's success drops less than FERM's under each visual distractor (Fig. 5), one row per
      distractor: d = (RRL[c] - RRL[clean]) - (FERM[c] - FERM[clean]), paired as above
      (positive: RRL loses less); holds if lo > 0, does not hold if hi < 0. Uninformative when
      RRL or FERM does not learn (a policy that never succeeds has nothing to lose).
  (e) FERM costs more compute per sample than RRL (Fig. 5), two rows per task:
      seconds: d = FERM - RRL training seconds per env step without simulate and render
      (cost.py's learning seconds, the paper's compute), paired by seed; holds if lo > 0,
      does not hold if hi < 0. FLOPs: training FLOPs per env step (a count, no interval;
      RRL: the frozen encoder's forward per frame x cameras; FERM: every SAC and CURL update
      plus acting, counted by the trainer): holds if FERM's > RRL's, does not hold if lower;
      not measured when a run recorded no FLOPs. Per-sample costs: informative at any budget.
  Overall, per claim, over its informative rows: holds if every informative row holds (and
  there is one); does not hold if any informative row does not hold; cannot tell when none
  is informative or some cannot tell; not measured when no row was (methods missing).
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
EQUAL_BUDGET = 1.05  # two runs' env samples are equal when within this ratio
VISUAL_DISTRACTORS = ("light-position", "light-direction", "object-color", "random-object")
DAPG, DAPG_EQUAL, NPG, VAE, FERM = "DAPG(State)", "DAPG(State, equal samples)", "NPG(State)", "RRL(VAE)", "FERM"
HUMAN = "human demos"  # a demonstration setting with its own scope (the paper's literal door setting)

CLAIMS = {  # id: (statement, paper figure)
    "a": ("RRL approaches DAPG(State) on clean success", "Fig. 4"),
    "b": ("NPG(State) without demonstrations struggles", "Fig. 4"),
    "c": ("RRL beats RRL(VAE)", "Fig. 7"),
    "d": ("RRL's success drops less than FERM's under each visual distractor", "Fig. 5"),
    "e": ("FERM costs more compute per sample than RRL", "Fig. 5"),
}
RULES = {
    "a": f"d = RRL - DAPG(State) clean success at equal samples; holds if lo >= -{MARGIN:g}, does not hold if "
         f"hi < -{MARGIN:g}; informative when the samples are equal and DAPG(State) learns (>= {STRUGGLE:g}%)",
    "b": f"holds if NPG(State) clean success hi < {STRUGGLE:g}%, does not hold if lo >= {STRUGGLE:g}%; "
         "DAPG(State) - NPG(State) shown beside it",
    "c": f"d = RRL - RRL(VAE) clean success; holds if lo > 0, does not hold if hi < 0; informative when either "
         f"learns (>= {STRUGGLE:g}%)",
    "d": "per distractor, d = RRL's (condition - clean) minus FERM's; holds if lo > 0, does not hold if hi < 0; "
         f"informative when both learn (clean >= {STRUGGLE:g}%)",
    "e": "d = FERM - RRL training seconds per env step (no simulate/render); holds if lo > 0, does not hold if "
         "hi < 0; FLOPs per env step compared as counts",
}
OVERALL = "overall"


@dataclass(frozen=True)
class ClaimRow:
    claim: str  # "a".."e"
    scope: str  # a task (with its profile when several, and its demo setting), or OVERALL
    condition: str
    measure: str  # what the figures are
    figures: tuple[tuple[str, object], ...]  # (label, Estimate | number | None)
    verdict: str
    note: str = ""
    unit: str = ""  # "" | " ms" | " FLOPs"; how `text` prints the figures
    part: str = ""  # what tells rows of one task apart: the distractor (d), "seconds"/"FLOPs" (e), the budget (a)
    informative: bool = True
    why_not: str = ""  # why the row is uninformative
    budgets: tuple[tuple[str, float | None, float | None], ...] = ()  # (method, env samples, training s), means

    @property
    def text(self) -> str:
        if self.scope == OVERALL:
            n = dict(self.figures)
            if not n:
                return "-"
            out = f"holds on {n['holds']} of {n['informative']} informative rows"
            if n["does not hold"] or n["cannot tell"]:
                out += f", does not hold on {n['does not hold']}, cannot tell on {n['cannot tell']}"
            return out + (f" ({n['uninformative']} uninformative)" if n["uninformative"] else "")
        return "; ".join(f"{label} {show_estimate(v, self.unit)}" for label, v in self.figures)

    def to_dict(self) -> dict:
        statement, paper = CLAIMS[self.claim]
        out = {"claim": self.claim, "statement": statement, "paper": paper, "scope": self.scope,
               "condition": self.condition, "part": self.part, "measure": self.measure, "verdict": self.verdict,
               "informative": self.informative, "why_not": self.why_not, "note": self.note, "text": self.text,
               "figures": {k: (v.to_dict() if isinstance(v, Estimate) else v) for k, v in self.figures},
               "budgets": {m: {"env_samples": s, "train_s": t} for m, s, t in self.budgets}}
        if self.scope == OVERALL:
            out["rule"] = RULES[self.claim]
        return out


def show_estimate(v, unit: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, Estimate):
        f = (lambda x: f"{x:.3g}") if unit else (lambda x: f"{x:.1f}")
        body = f(v.mean) if not v.has_interval else f"{f(v.mean)} [{f(v.ci_low)}, {f(v.ci_high)}]"
        return body + unit
    if isinstance(v, float):
        return f"{v:.3g}{unit}"
    return str(v)


def _count(x: float) -> str:
    return f"{x / 1e6:.3g}M" if x >= 1e6 else f"{x / 1e3:.3g}k" if x >= 1e3 else f"{x:.0f}"


# -- inputs -----------------------------------------------------------------------------------
PerSeed = dict[int, dict[int, float]]  # training seed -> {evaluation episode seed: score}


@dataclass(frozen=True)
class _Group:
    key: GroupKey
    runs: dict[int, dict]  # seed -> run
    costs: tuple[RunCost, ...] = ()

    def scores(self, cond: str) -> PerSeed:
        return {s: episode_scores(r["conditions"][cond]) for s, r in sorted(self.runs.items())
                if cond in r["conditions"]}

    def metric(self) -> str | None:
        return next((c["metric"] for r in self.runs.values() for c in r["conditions"].values()), None)

    def budget(self) -> tuple[float | None, float | None]:
        """Mean env samples and training seconds over the group's runs (None where not recorded)."""
        done = [c for c in self.costs if c.env_steps > 0]
        if not done:
            return None, None
        return float(np.mean([c.env_steps for c in done])), float(np.mean([c.train_total_s for c in done]))


def split_setting(method: str) -> tuple[str, str]:
    """'DAPG(State, human demos)' -> ('DAPG(State)', 'human demos'); 'FERM(human demos)' -> ('FERM', ...)."""
    if f", {HUMAN})" in method:
        return method.replace(f", {HUMAN})", ")"), HUMAN
    if method.endswith(f"({HUMAN})"):
        return method[: -len(f"({HUMAN})")], HUMAN
    return method, ""


def _preference(key: GroupKey) -> tuple:
    """Within a task, profile and method: ImageNet weights first, random ones last."""
    return (key.task, key.profile, key.method, key.weights == "random", key.weights != "imagenet", key.weights,
            key.encoder)


def method_scopes(results: dict, costs: list[RunCost]) -> dict[tuple[str, str, str], dict[str, _Group]]:
    """(task, profile, setting) -> {base method: its preferred group}. Methods without demos
    (NPG(State)) belong to every setting of their task."""
    runs, _ = usable_runs(results)
    by: dict[GroupKey, dict[int, dict]] = {}
    for r in runs:
        by.setdefault(group_key(r), {})[int(r["seed"])] = r
    cost_of: dict[tuple, list[RunCost]] = {}
    for c in costs:
        cost_of.setdefault((c.task, c.method, c.encoder, c.weights, c.profile), []).append(c)
    settings: dict[tuple[str, str], set[str]] = {}
    for key in by:
        settings.setdefault((key.task, key.profile), {""}).add(split_setting(key.method)[1])
    out: dict[tuple[str, str, str], dict[str, _Group]] = {}
    for key in sorted(by, key=_preference):
        base, setting = split_setting(key.method)
        group = _Group(key, by[key], tuple(cost_of.get((key.task, key.method, key.encoder, key.weights,
                                                        key.profile), ())))
        shared = base == NPG  # trained without demonstrations: the same runs in every setting
        for s in (settings[(key.task, key.profile)] if shared else {setting}):
            out.setdefault((key.task, key.profile, s), {}).setdefault(base, group)
    return {k: v for k, v in sorted(out.items()) if not (k[2] and set(v) <= {NPG})}


def estimate_of(per_seed: PerSeed, reps: int) -> Estimate | None:
    if not per_seed:
        return None
    m = _matrix([per_seed[s] for s in sorted(per_seed)])
    return bootstrap_mean(m, reps, seed=0) if m.shape[1] else None


def paired_minus(a: PerSeed, b: PerSeed) -> PerSeed:
    """a - b paired by training seed and episode seed, over what both have."""
    return {s: {e: a[s][e] - b[s][e] for e in a[s] if e in b[s]} for s in sorted(set(a) & set(b))}


def _struggles(e: Estimate) -> bool:
    return e.ci_high < STRUGGLE


def _learns(e: Estimate) -> bool:
    return e.mean >= STRUGGLE


def _sign(d: Estimate, threshold: float = 0.0, inclusive: bool = False) -> str:
    """holds above the threshold with the whole interval, does not hold below it, else cannot tell."""
    if d.ci_low > threshold or (inclusive and d.ci_low >= threshold):
        return HOLDS
    if d.ci_high < threshold:
        return FAILS
    return UNCLEAR


def pairing_note(d: Estimate) -> str:
    return (f"{d.n_seeds} seed(s) paired, {d.n_episodes} episodes each"
            + (" (one seed: the interval covers evaluation noise only)" if d.ci_over == "episodes" else ""))


def _label(g: _Group) -> str:
    return g.key.method_label


def _budgets(*groups: _Group) -> tuple[tuple, str, bool | None]:
    """Each group's (label, samples, seconds); a sentence; whether the samples are equal (None: unknown)."""
    rows = tuple((_label(g), *g.budget()) for g in groups)
    samples = [s for _, s, _ in rows]
    if any(s is None for s in samples):
        missing = [lab for lab, s, _ in rows if s is None]
        return rows, f"budget not recorded for {', '.join(missing)}", None
    text = "samples: " + ", ".join(f"{lab} {_count(s)}" for lab, s, _ in rows)
    text += "; training: " + ", ".join(f"{lab} {t:.0f} s" for lab, _, t in rows)
    ratio = max(samples) / min(samples) if min(samples) > 0 else float("inf")
    equal = ratio <= EQUAL_BUDGET
    return rows, (text if equal else f"UNEQUAL budgets ({ratio:.3g}x samples): {text}"), equal


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _gated(verdict: str, why: str, note: str) -> tuple[str, str]:
    """An uninformative row reads "cannot tell"; what its interval alone says goes in the note."""
    if not why:
        return verdict, note
    return UNCLEAR, _join(f"the interval alone reads: {verdict}", note)


# -- the claims ---------------------------------------------------------------------------------
def _claim_a(scope, groups: dict[str, _Group], rrl: _Group, reps) -> list[ClaimRow]:
    rows = []
    partners = [(g, part) for g, part in ((groups.get(DAPG_EQUAL), "equal samples"), (groups.get(DAPG), "full budget"))
                if g is not None]
    for dapg, part in partners:
        ea, eb = estimate_of(rrl.scores(CLEAN), reps), estimate_of(dapg.scores(CLEAN), reps)
        d = estimate_of(paired_minus(rrl.scores(CLEAN), dapg.scores(CLEAN)), reps)
        if ea is None or eb is None or d is None:
            continue
        budgets, budget_note, equal = _budgets(rrl, dapg)
        why = ("" if equal else "unequal budgets: a budget verdict, not a method verdict (upper reference)"
               if equal is False else "budgets not recorded")
        if not _learns(eb):
            why = _join(why, f"{_label(dapg)} itself does not learn (< {STRUGGLE:g}%): nothing to approach")
        verdict, note = _gated(_sign(d, -MARGIN, inclusive=True), why,
                               _join(f"approaches = within {MARGIN:g} points or better", pairing_note(d), budget_note))
        rows.append(ClaimRow("a", scope, CLEAN, f"{_label(rrl)} - {_label(dapg)}, clean success (points)",
                             ((_label(rrl), ea), (_label(dapg), eb), ("difference", d)), verdict, note,
                             part=part if len(partners) > 1 else "", informative=not why, why_not=why,
                             budgets=budgets))
    return rows


def _claim_b(scope, groups: dict[str, _Group], reps) -> list[ClaimRow]:
    npg, dapg = groups[NPG], groups.get(DAPG)
    en = estimate_of(npg.scores(CLEAN), reps)
    if en is None:
        return []
    verdict = HOLDS if _struggles(en) else FAILS if en.ci_low >= STRUGGLE else UNCLEAR
    figures: tuple = ((_label(npg), en),)
    where = {HOLDS: "below", UNCLEAR: "straddles", FAILS: "at or above"}[verdict]
    note, budgets = f"NPG(State)'s interval {where} {STRUGGLE:g}%", ()
    if dapg is not None:
        ed = estimate_of(dapg.scores(CLEAN), reps)
        d = estimate_of(paired_minus(dapg.scores(CLEAN), npg.scores(CLEAN)), reps)
        if ed is not None and d is not None:
            figures += ((_label(dapg), ed), ("demonstrations help (DAPG - NPG)", d))
            budgets, budget_note, _ = _budgets(dapg, npg)
            note = _join(note, f"demonstrations help: {_sign(d)}", pairing_note(d), budget_note)
    return [ClaimRow("b", scope, CLEAN, "NPG(State) clean success (%)", figures, verdict, note, budgets=budgets)]


def _claim_c(scope, rrl: _Group, vae: _Group, reps) -> list[ClaimRow]:
    ea, eb = estimate_of(rrl.scores(CLEAN), reps), estimate_of(vae.scores(CLEAN), reps)
    d = estimate_of(paired_minus(rrl.scores(CLEAN), vae.scores(CLEAN)), reps)
    if ea is None or eb is None or d is None:
        return []
    budgets, budget_note, _ = _budgets(rrl, vae)
    why = "" if _learns(ea) or _learns(eb) else f"neither learns (< {STRUGGLE:g}%): nothing to beat"
    verdict, note = _gated(_sign(d), why, _join(pairing_note(d), budget_note))
    return [ClaimRow("c", scope, CLEAN, f"{_label(rrl)} - {_label(vae)}, clean success (points)",
                     ((_label(rrl), ea), (_label(vae), eb), ("difference", d)), verdict, note,
                     informative=not why, why_not=why, budgets=budgets)]


def _claim_d(scope, rrl: _Group, ferm: _Group, reps) -> list[ClaimRow]:
    rows = []
    rc, fc = rrl.scores(CLEAN), ferm.scores(CLEAN)
    erc, efc = estimate_of(rc, reps), estimate_of(fc, reps)
    if erc is None or efc is None:
        return rows
    budgets, budget_note, _ = _budgets(rrl, ferm)
    weak = [_label(g) for g, e in ((rrl, erc), (ferm, efc)) if not _learns(e)]
    why = f"{' and '.join(weak)} does not learn on clean (< {STRUGGLE:g}%): nothing to lose" if weak else ""
    for cond in VISUAL_DISTRACTORS:
        r_drop, f_drop = paired_minus(rrl.scores(cond), rc), paired_minus(ferm.scores(cond), fc)
        er, ef = estimate_of(r_drop, reps), estimate_of(f_drop, reps)
        d = estimate_of(paired_minus(r_drop, f_drop), reps)
        if er is None or ef is None or d is None:
            continue
        verdict, note = _gated(_sign(d), why, _join(f"clean: {_label(rrl)} {show_estimate(erc, '')}, {_label(ferm)} "
                                                    f"{show_estimate(efc, '')}", pairing_note(d), budget_note))
        rows.append(ClaimRow("d", scope, cond, f"change from clean (points); difference > 0: {_label(rrl)} loses less",
                             ((f"{_label(rrl)} change", er), (f"{_label(ferm)} change", ef), ("difference", d)),
                             verdict, note, part=cond, informative=not why, why_not=why, budgets=budgets))
    return rows


def _claim_e(scope, rrl: _Group, ferm: _Group, reps) -> list[ClaimRow]:
    def mine(g: _Group) -> dict[int, RunCost]:
        return {c.seed: c for c in g.costs if c.env_steps > 0 and c.train_phases_s}

    cr, cf = mine(rrl), mine(ferm)
    if not cr or not cf:
        return []
    budgets, budget_note, _ = _budgets(rrl, ferm)
    ms = {lab: {s: {0: 1000.0 * c.learning_s / c.env_steps} for s, c in cs.items()} for lab, cs in
          ((_label(rrl), cr), (_label(ferm), cf))}
    er, ef = estimate_of(ms[_label(rrl)], reps), estimate_of(ms[_label(ferm)], reps)
    rows = []
    d = estimate_of(paired_minus(ms[_label(ferm)], ms[_label(rrl)]), reps)
    if d is not None:
        every = {lab: np.mean([1000.0 * c.train_total_s / c.env_steps for c in cs.values()])
                 for lab, cs in ((_label(rrl), cr), (_label(ferm), cf))}
        ratio = f"FERM/RRL {ef.mean / er.mean:.3g}x" if er.mean > 0 else ""
        rows.append(ClaimRow("e", scope, "", "training ms per env step, without simulate and render",
                             ((_label(ferm), ef), (_label(rrl), er), ("difference", d)), _sign(d),
                             _join(ratio, "with simulate and render: "
                                   + ", ".join(f"{k} {v:.3g} ms" for k, v in every.items()),
                                   f"{d.n_seeds} seed(s) paired", budget_note), " ms", "seconds", budgets=budgets))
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
                         ((_label(ferm), ff), (_label(rrl), fr)), verdict, note, " FLOPs", "FLOPs", budgets=budgets))
    return rows


def _flops_per_step(cs: dict[int, RunCost]) -> float | None:
    vals = [c.total_flops / c.env_steps for c in cs.values() if c.total_flops and c.env_steps]
    return float(np.mean(vals)) if vals and len(vals) == len(cs) else None


def overall_verdict(rows: list[ClaimRow]) -> str:
    """The claim over its informative rows (ClaimRow.informative)."""
    measured = [r for r in rows if r.verdict != UNMEASURED]
    informative = [r for r in measured if r.informative]
    if not measured:
        return UNMEASURED
    if any(r.verdict == FAILS for r in informative):
        return FAILS
    if informative and all(r.verdict == HOLDS for r in informative):
        return HOLDS
    return UNCLEAR


def _overall(claim: str, rows: list[ClaimRow], rrl_names: list[str], missing: dict[str, list[str]]) -> ClaimRow:
    measured = [r for r in rows if r.verdict != UNMEASURED]
    informative = [r for r in measured if r.informative]
    counts = {v: sum(r.verdict == v for r in informative) for v in (HOLDS, FAILS, UNCLEAR)}
    figures = (("holds", counts[HOLDS]), ("does not hold", counts[FAILS]), ("cannot tell", counts[UNCLEAR]),
               ("informative", len(informative)), ("uninformative", len(measured) - len(informative)),
               ("of rows", len(measured)))
    notes = []
    if rrl_names and claim != "b":
        notes.append("RRL = " + ", ".join(rrl_names))
    why: dict[str, list[str]] = {}
    for r in measured:
        if not r.informative:
            why.setdefault(r.why_not, []).append(r.scope + (f" {r.part}" if r.part else ""))
    notes += [f"uninformative: {', '.join(dict.fromkeys(where))} ({reason})" for reason, where in why.items()]
    unequal = [r.scope + (f" {r.part}" if r.part else "") for r in informative if "UNEQUAL" in r.note]
    if unequal and claim != "e":
        notes.append(f"informative rows at unequal budgets: {', '.join(dict.fromkeys(unequal))}")
    single = [r.scope + (f" {r.part}" if r.part else "") for r in informative
              if any(isinstance(v, Estimate) and v.n_seeds == 1 for _, v in r.figures)]
    if single:
        notes.append(f"informative rows resting on one training seed: {', '.join(dict.fromkeys(single))}")
    for what, scopes in missing.items():
        notes.append(f"not measured on {', '.join(scopes)}: {what}")
    return ClaimRow(claim, OVERALL, "", "rows by verdict", figures if measured else (), overall_verdict(rows),
                    "; ".join(notes))


def check_claims(results: dict, costs: list[RunCost], reps: int = REPS) -> list[ClaimRow]:
    """Overall row first, then one row per task (and distractor / measure), for claims a-e."""
    scopes = method_scopes(results, costs)
    profiles = {p for _, p, _ in scopes}
    per: dict[str, list[ClaimRow]] = {c: [] for c in CLAIMS}
    missing: dict[str, dict[str, list[str]]] = {c: {} for c in CLAIMS}
    rrl_names: dict[str, list[str]] = {c: [] for c in CLAIMS}
    needs = {"a": ("RRL", DAPG), "b": (NPG,), "c": ("RRL", VAE), "d": ("RRL", FERM), "e": ("RRL", FERM)}
    for (task, profile, setting), groups in scopes.items():
        scope = (f"{task} [{profile}]" if len(profiles) > 1 else task) + (f" ({setting})" if setting else "")
        rrl = next((groups[m] for m in RRL_PREFERENCE if m in groups), None)
        success = any(g.metric() == "success" for g in groups.values())
        for claim, methods in needs.items():
            if claim != "e" and not success:
                continue
            got = {m: rrl if m == "RRL" else groups.get(m) or (groups.get(DAPG_EQUAL) if m == DAPG else None)
                   for m in methods}
            absent = [("RRL(EfficientNet-Lite0) or RRL" if m == "RRL" else m) for m, g in got.items() if g is None]
            if absent:
                missing[claim].setdefault(" and ".join(absent) + " missing", []).append(scope)
                continue
            if rrl is not None and "RRL" in methods and _label(rrl) not in rrl_names[claim]:
                rrl_names[claim].append(_label(rrl))
            if claim == "a":
                rows = _claim_a(scope, groups, rrl, reps)
            elif claim == "b":
                rows = _claim_b(scope, groups, reps)
            elif claim == "c":
                rows = _claim_c(scope, rrl, groups[VAE], reps)
            elif claim == "d":
                rows = _claim_d(scope, rrl, groups[FERM], reps)
                gone = [c for c in VISUAL_DISTRACTORS if c not in {r.condition for r in rows}]
                if gone:
                    missing[claim].setdefault(f"{', '.join(gone)} not evaluated for both", []).append(scope)
            else:
                rows = _claim_e(scope, rrl, groups[FERM], reps)
                if not rows:
                    missing[claim].setdefault("no training cost recorded", []).append(scope)
            per[claim] += rows
    out = []
    for claim in CLAIMS:
        out.append(_overall(claim, per[claim], rrl_names[claim], missing[claim]))
        out += per[claim]
    return out
