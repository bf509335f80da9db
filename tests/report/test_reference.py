"""The checked-in reference results (reports/reference/): they load, and regenerating the report's
claims from its sources gives the verdicts the checked-in report states."""
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.report.load import join, load_results, load_sources, read_curve, suite_dirs
from rrl_bench.report.summary import build, is_summary

from .synth import make_suite

REFERENCE = Path(__file__).resolve().parents[2] / "reports" / "reference"


def _suites(root: Path) -> list[Path]:
    try:
        return suite_dirs(root)
    except ValueError:
        return []


def _reports(root: Path) -> list[Path]:
    """Report results.json files (summaries with claims and sources) under root."""
    out = []
    for p in sorted(root.glob("**/results.json")):
        data = json.loads(p.read_text())
        if is_summary(data) and data.get("sources") and "claims" in data:
            out.append(p)
    return out


def _verdicts(claims: list[dict]) -> list[tuple]:
    return [(c["claim"], c["scope"], c.get("part", ""), c["verdict"]) for c in claims]


def regenerate(report: Path) -> tuple[list[tuple], list[tuple]]:
    """(verdicts in the checked-in report, verdicts regenerated from its sources)."""
    summary = json.loads(report.read_text())
    sources = [report.parent / s["path"] for s in summary["sources"]]
    name = summary["suite"] if len(sources) > 1 else None
    results, root = join(load_sources(sources), name)
    again = build(results, root, reps=summary["bootstrap"]["reps"])[0]
    return _verdicts(summary["claims"]), _verdicts(again["claims"])


def check_suite_loads(suite: Path) -> None:
    results, root = load_results(suite)
    assert results["runs"], suite
    for run in results["runs"]:
        if run.get("status") == "done" and run.get("curve"):
            assert read_curve(root, run["curve"]), f"{suite}: {run['run_id']}'s curve {run['curve']} is missing"


def test_the_checks_work_on_a_synthetic_reference(tmp_path):
    make_suite(tmp_path, suite="door", profile="quick", tasks=("adroit/door",), seed=3,
               methods=("RRL(EfficientNet-Lite0)", "FERM", "DAPG(State)"), conditions=("clean", "light-position"))
    make_suite(tmp_path, suite="pen", profile="quick", tasks=("adroit/pen",), seed=4,
               methods=("RRL(EfficientNet-Lite0)", "DAPG(State)"), conditions=("clean",))
    res = CliRunner().invoke(main, ["report", str(tmp_path), "--join", "--name", "reference", "--out",
                                    str(tmp_path / "report"), "--no-gallery", "--reps", "300"])
    assert res.exit_code == 0, res.output
    assert [d.name for d in _suites(tmp_path)] == ["door-quick", "pen-quick"]
    for suite in _suites(tmp_path):
        check_suite_loads(suite)
    (report,) = _reports(tmp_path)
    written, again = regenerate(report)
    assert written == again and any(v[3] != "not measured" for v in written)


@pytest.mark.skipif(not _suites(REFERENCE), reason="no reference results checked in under reports/reference/ yet")
def test_reference_suites_load():
    for suite in _suites(REFERENCE):
        check_suite_loads(suite)


@pytest.mark.skipif(not _reports(REFERENCE) if REFERENCE.is_dir() else True,
                    reason="no reference report (results.json with claims) checked in yet")
def test_reference_claims_regenerate_with_the_same_verdicts():
    for report in _reports(REFERENCE):
        written, again = regenerate(report)
        assert written == again, report


def test_the_readme_states_the_checked_in_reference_results(load_script):
    """The README's tables are what scripts/reference_readme.py writes from the joined report."""
    repo = REFERENCE.parents[1]
    mod = load_script("reference_readme")
    results = json.loads((REFERENCE / "report" / "results.json").read_text())
    readme = (repo / "README.md").read_text()
    assert f"{mod.BEGIN}\n{mod.section(results)}\n{mod.END}" in readme, \
        "README's reference results are stale: run python scripts/reference_readme.py"


def test_the_store_readme_lists_every_checked_in_run(load_script):
    """reports/reference/README.md's run table is what scripts/reference_readme.py writes from the store."""
    mod = load_script("reference_readme")
    body = mod.runs_section(REFERENCE)
    assert f"{mod.RUNS_BEGIN}\n{body}\n{mod.RUNS_END}" in (REFERENCE / "README.md").read_text(), \
        "reports/reference/README.md's run table is stale: run python scripts/reference_readme.py"
    done = {d.name for d in (REFERENCE / "_store").iterdir() if (d / "status.json").exists()}
    listed = {line.split("`")[1] for line in body.splitlines() if line.startswith("| `")}
    assert listed and listed <= done
