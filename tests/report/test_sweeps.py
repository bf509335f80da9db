"""Severity sweeps in the report: points per strength, the half-score strength, table and figure."""
import json

import pytest

from rrl_bench.report import write_report
from rrl_bench.report.aggregate import aggregate
from rrl_bench.report.sweeps import half_score_strength, parse_level, sweep_rows

from .synth import make_suite

LEVELS = ("object-color@0", "object-color@0.5", "object-color@1")


def test_half_score_strength_interpolates_between_levels():
    assert half_score_strength([(0, 100), (0.5, 75), (1, 25)], 100) == pytest.approx(0.75)
    assert half_score_strength([(0, 80), (0.25, 40), (1, 0)], 80) == pytest.approx(0.25)  # exactly half at a level
    assert half_score_strength([(0, 100), (0.5, 90), (1, 60)], 100) is None  # not reached
    assert half_score_strength([(0, 100), (0.5, 40), (0.75, 80), (1, 10)], 100) == pytest.approx(5 / 12)  # first fall


def test_parse_level():
    assert parse_level("light-position@0.25") == ("light-position", 0.25)
    for other in ("light-position", "light-position@hard", "clean", "a@0.5+b@0.5"):
        assert parse_level(other) is None


def _crafted(tmp_path, conditions, outcomes, episodes=4):
    """One seed, four episodes; outcomes: {method: {condition: [success per episode]}}."""
    path = make_suite(tmp_path, tasks=("adroit/door",), methods=tuple(outcomes), seeds=(0,), episodes=episodes,
                      conditions=conditions)
    results = json.loads(path.read_text())
    for run in results["runs"]:
        for cond, succ in outcomes[run["method"]].items():
            for e, s in zip(run["conditions"][cond]["episodes"], succ):
                e["success"] = bool(s)
    path.write_text(json.dumps(results))
    return path, results


OUTCOMES = {
    "RRL": {"clean": [1, 1, 1, 1], LEVELS[0]: [1, 1, 1, 1], LEVELS[1]: [1, 1, 1, 0], LEVELS[2]: [1, 0, 0, 0]},
    "DAPG(State)": {c: [1, 1, 1, 1] for c in ("clean", *LEVELS)},
    "FERM": {c: [0, 0, 0, 0] for c in ("clean", *LEVELS)},
}


def test_half_score_on_crafted_results(tmp_path):
    _, results = _crafted(tmp_path, ("clean", *LEVELS), OUTCOMES)
    rows = {r.key.method: r for r in sweep_rows(aggregate(results, reps=200))}
    assert rows["RRL"].reference == "object-color@0"
    assert [(s, e.mean) for s, e in rows["RRL"].points] == [(0.0, 100.0), (0.5, 75.0), (1.0, 25.0)]
    assert rows["RRL"].half_strength == pytest.approx(0.75) and rows["RRL"].half_text() == "0.75"
    assert rows["DAPG(State)"].half_text() == "not reached"
    assert rows["FERM"].half_text().startswith("undefined")


def test_a_reference_under_20_percent_has_no_half_score(tmp_path):
    # 1 of 10 episodes at strength 0, none after: "half at" would be one episode's noise
    outcomes = {"FERM": {"clean": [1] + [0] * 9, LEVELS[0]: [1] + [0] * 9, LEVELS[1]: [0] * 10, LEVELS[2]: [0] * 10}}
    _, results = _crafted(tmp_path, ("clean", *LEVELS), outcomes, episodes=10)
    (row,) = sweep_rows(aggregate(results, reps=200))
    assert row.reference_score == pytest.approx(10.0)
    assert not row.defined and row.half_strength is None and row.area is None


def test_clean_is_the_reference_without_a_zero_level(tmp_path):
    outcomes = {"RRL": {"clean": [1, 1, 1, 1], LEVELS[1]: [1, 1, 0, 0], LEVELS[2]: [0, 0, 0, 0]}}
    _, results = _crafted(tmp_path, ("clean", *LEVELS[1:]), outcomes)
    (row,) = sweep_rows(aggregate(results, reps=200))
    assert row.reference == "clean" and [s for s, _ in row.points] == [0.0, 0.5, 1.0]
    assert row.half_strength == pytest.approx(0.5)


def test_report_draws_the_sweep_and_tabulates_it(tmp_path):
    path, _ = _crafted(tmp_path, ("clean", *LEVELS), OUTCOMES)
    index = write_report(path.parent, gallery=False, reps=200)
    out = index.parent
    assert (out / "figures" / "sweeps.png").stat().st_size > 1000
    summary = json.loads((out / "results.json").read_text())
    assert {r["method"]: r["half_score"] for r in summary["sweeps"]} == {
        "RRL": "0.75", "DAPG(State)": "not reached", "FERM": "undefined (reference not informative)"}
    md = (out / "report.md").read_text()
    assert "## Severity sweeps" in md and "| adroit/door | RRL | object-color | object-color@0 | 0.75 |" in md


def test_normalised_area_on_crafted_results(tmp_path):
    _, results = _crafted(tmp_path, ("clean", *LEVELS), OUTCOMES)
    rows = {r.key.method: r for r in sweep_rows(aggregate(results, reps=200))}
    # RRL: 100, 75, 25 at 0, 0.5, 1: trapezoids (87.5 + 50) / 2 = 68.75 over 100 x 1
    assert rows["RRL"].area.mean == pytest.approx(0.6875)
    assert rows["RRL"].area.ci_low <= 0.6875 <= rows["RRL"].area.ci_high <= 1.0
    assert rows["DAPG(State)"].area.mean == pytest.approx(1.0)
    assert rows["FERM"].area is None  # a reference of 0% has no area to keep
