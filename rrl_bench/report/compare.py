"""The CI regression gate: every baseline score against the same score now.

A score is keyed by task, method, encoder, weights, profile and condition. Verdicts:
  ok          |now - baseline| <= band, and the two 95% intervals overlap
  regression  lower than the baseline by more than the band, or intervals apart below it
  improved    the same upward; fails too unless one_sided (the baseline is then stale:
              regenerate it, see README), because an unexplained change is what CI is for
  missing     in the baseline, not now (a run failed or the grid changed): fails
  new         now, not in the baseline: reported, passes
band = max(absolute, relative x |baseline|) for the score's metric; "apart" means the gap
between the intervals exceeds 1% of the band (so identical point intervals that differ
by float noise still count as overlapping).
Exit status: 0 pass, 1 a failing verdict, 2 input that cannot be compared.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from rrl_bench.report.load import ReportInputError, check_results, read_json_file
from rrl_bench.report.summary import is_summary
from rrl_bench.report.tables import method_label

DEFAULT_TOLERANCE = ("success=5", "return=5%", "return=1")
KEY_FIELDS = ("task", "method", "encoder", "weights", "profile", "condition")
FAILING = ("regression", "improved", "missing", "metric changed")
_TOL = re.compile(r"^(?:(success|return)=)?([0-9]*\.?[0-9]+)(%?)$")


@dataclass(frozen=True)
class Band:
    absolute: float = 0.0
    relative: float = 0.0  # fraction of |baseline|

    def width(self, baseline: float) -> float:
        return max(self.absolute, self.relative * abs(baseline))


def parse_tolerance(specs) -> dict[str, Band]:
    """'[success=|return=]VALUE[%]', repeatable; a bare value applies to both metrics."""
    bands = {"success": Band(), "return": Band()}
    for spec in specs:
        m = _TOL.match(str(spec).strip())
        if not m:
            raise ValueError(f"bad tolerance {spec!r}: expected [success=|return=]NUMBER[%], e.g. 5, 10%, return=2%")
        metric, value, pct = m.group(1), float(m.group(2)), m.group(3)
        for name in ([metric] if metric else list(bands)):
            b = bands[name]
            bands[name] = Band(b.absolute, value / 100) if pct else Band(value, b.relative)
    return bands


@dataclass(frozen=True)
class Row:
    name: str
    metric: str
    baseline: dict | None
    now: dict | None
    delta: float | None
    verdict: str


def load_scores(path) -> list[dict]:
    """Score rows from a report results.json (a summary) or a suite results.json (aggregated here)."""
    data = read_json_file(Path(path))
    if is_summary(data):
        scores = data.get("scores")
        if not isinstance(scores, list) or not all(isinstance(s, dict) for s in scores):
            raise ReportInputError(f"{path}: summary without a 'scores' list")
    else:
        from rrl_bench.report.aggregate import aggregate

        check_results(data, path)
        scores = [r.to_dict() for r in aggregate(data, reps=2000).scores]
        # Success tasks are also gated on their mean return: short smoke episodes rarely
        # succeed, and a 0% that stays 0% would hide a trainer that broke.
        scores += [{**r.to_dict(), "measure": "return"} for r in aggregate(_as_returns(data), reps=2000).scores]
    need = (*KEY_FIELDS, "metric", "mean", "ci_low", "ci_high")
    for i, s in enumerate(scores):
        gone = [k for k in need if k not in s]
        if gone:
            raise ReportInputError(f"{path}: scores[{i}] lacks {', '.join(gone)}")
        if not all(isinstance(s[k], (int, float)) and not isinstance(s[k], bool) for k in ("mean", "ci_low", "ci_high")):
            raise ReportInputError(f"{path}: scores[{i}] has a non-numeric mean or interval")
    return scores


def _as_returns(results: dict) -> dict:
    """The success conditions of a suite's results, re-scored by episode return."""
    runs = []
    for run in results["runs"]:
        conds = {c: {**s, "metric": "return", "score": s["mean_return"]}
                 for c, s in (run.get("conditions") or {}).items() if s.get("metric") == "success"}
        runs.append({**run, "conditions": conds})
    return {**results, "runs": [r for r in runs if r["conditions"] or r.get("status") != "done"]}


def _key(s: dict) -> tuple:
    return (*(str(s[k]) for k in KEY_FIELDS), s.get("measure", "score"))


def _name(s: dict) -> str:
    return ", ".join([s["task"], method_label(s), s["condition"], *([] if s["profile"] == "smoke" else [s["profile"]])])


def verdict(base: dict, now: dict, band: Band, one_sided: bool = False) -> tuple[float, str]:
    delta = now["mean"] - base["mean"]
    width = band.width(base["mean"])
    gap = max(now["ci_low"] - base["ci_high"], base["ci_low"] - now["ci_high"])
    if abs(delta) <= width and gap <= 0.01 * width + 1e-12:
        return delta, "ok"
    if delta < 0 or (delta == 0 and now["ci_high"] < base["ci_low"]):
        return delta, "regression"
    return delta, "ok" if one_sided else "improved"


def compare(now_scores: list[dict], base_scores: list[dict], bands: dict[str, Band],
            one_sided: bool = False) -> list[Row]:
    now = {_key(s): s for s in now_scores}
    base = {_key(s): s for s in base_scores}
    if base and now and not set(now) & set(base):  # nothing at all now is a failure (missing), not bad input
        raise ReportInputError("no score in common with the baseline (a different suite, profile or weights?)")
    rows = []
    for k, b in base.items():
        n = now.get(k)
        if n is None:
            rows.append(Row(_name(b), b["metric"], b, None, None, "missing"))
        elif n["metric"] != b["metric"]:
            rows.append(Row(_name(b), b["metric"], b, n, None, "metric changed"))
        else:
            delta, v = verdict(b, n, bands.get(b["metric"], Band()), one_sided)
            rows.append(Row(_name(b), b["metric"], b, n, delta, v))
    rows += [Row(_name(n), n["metric"], None, n, None, "new") for k, n in now.items() if k not in base]
    return rows


def passed(rows: list[Row]) -> bool:
    return not any(r.verdict in FAILING for r in rows)


def _cell(s: dict | None) -> str:
    if s is None:
        return "-"
    return f"{s['mean']:.2f} [{s['ci_low']:.2f}, {s['ci_high']:.2f}]"


def markdown(rows: list[Row], bands: dict[str, Band]) -> str:
    from rrl_bench.report.markdown import md_table

    table = md_table(("metric", "baseline", "now", "delta", "verdict"),
                     [(f"{r.name} ({'success %' if r.metric == 'success' else 'return'})", _cell(r.baseline),
                       _cell(r.now), "-" if r.delta is None else f"{r.delta:+.2f}",
                       r.verdict if r.verdict not in FAILING else f"**{r.verdict}**") for r in rows])
    tol = "; ".join(f"{m}: max({b.absolute:g}, {100 * b.relative:g}% of baseline)" for m, b in bands.items())
    bad = sum(r.verdict in FAILING for r in rows)
    status = "PASS" if not bad else f"FAIL ({bad} of {len(rows)})"
    return f"{table}\n\ntolerance: {tol}; intervals must overlap\n{status}"
