"""Joining several results files into one report: union of runs, per-task conditions, provenance."""
import json
import shutil

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.report import write_report
from rrl_bench.report.load import ReportInputError, join, load_sources, suite_dirs

from .synth import make_suite

DOOR = dict(suite="door", tasks=("adroit/door",), methods=("RRL", "FERM", "DAPG(State)"),
            conditions=("clean", "light-position", "object-color"))
PEN = dict(suite="pen", tasks=("adroit/pen",), methods=("RRL", "DAPG(State)"), conditions=("clean",))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The checked-in reference layout: <root>/<suite-id>/results.json beside <root>/_store/."""
    root = tmp_path_factory.mktemp("reference")
    make_suite(root, profile="quick", seed=1, **DOOR)
    make_suite(root, profile="quick", seed=2, **PEN)
    return root


@pytest.fixture(scope="module")
def joined(reference):
    out = reference / "report"
    write_report([reference / "door-quick", reference / "pen-quick"], out, gallery=False, reps=200, name="reference")
    return json.loads((out / "results.json").read_text()), out


def test_joined_report_is_one_report_with_every_run(joined):
    summary, out = joined
    assert summary["suite_id"] == "reference-quick" and summary["n_runs"] == 3 * 3 + 2 * 3
    assert summary["tasks"] == ["adroit/door", "adroit/pen"] and summary["official"]
    assert summary["conditions"] == ["clean", "light-position", "object-color"]
    assert {p.name for p in out.iterdir()} >= {"index.html", "report.md", "results.json", "headline.png", "figures"}
    assert (out / "headline.png").stat().st_size > 10_000


def test_each_task_shows_only_the_conditions_it_was_evaluated_on(joined):
    summary, out = joined
    conds = {t: {s["condition"] for s in summary["scores"] if s["task"] == t} for t in summary["tasks"]}
    assert conds == {"adroit/door": {"clean", "light-position", "object-color"}, "adroit/pen": {"clean"}}
    assert {r["task"] for r in summary["robustness"]} == {"adroit/door"}
    assert not summary["excluded"]
    md = (out / "report.md").read_text()
    assert md.count("| adroit/pen | RRL | success % | 3 | ") == 1
    line = next(ln for ln in md.splitlines() if ln.startswith("| adroit/pen | RRL | success % | 3 | "))
    assert line.rstrip(" |").endswith("| - | -")  # no score under the distractors pen was not evaluated on


def test_curves_and_costs_are_read_from_each_source_store(tmp_path):
    a, b = make_suite(tmp_path / "a", **DOOR), make_suite(tmp_path / "b", **PEN)  # two different store roots
    results, root = join(load_sources([a, b]))
    from rrl_bench.report.summary import build

    summary, _, costs = build(results, root, reps=200)
    assert len(costs) == 15 and all(c.env_steps > 0 and c.train_total_s > 0 for c in costs)
    html = write_report([a.parent, b.parent], tmp_path / "out", gallery=False, reps=200).read_text()
    assert 'data-figure="learning-curves"' in html and 'data-figure="headline"' in html


def test_provenance_lists_each_source_relative_to_the_report(joined):
    summary, out = joined
    assert [s["path"] for s in summary["sources"]] == ["../door-quick/results.json", "../pen-quick/results.json"]
    assert [s["suite_id"] for s in summary["sources"]] == ["door-quick", "pen-quick"]
    assert all((out / s["path"]).is_file() for s in summary["sources"])
    md = (out / "report.md").read_text()
    assert "**source 1**: ../door-quick/results.json: door-quick, 9 runs" in md and "**source 2**" in md


def _copy_suite(src, dst, edit):
    data = json.loads((src / "results.json").read_text())
    edit(data)
    dst.mkdir()
    (dst / "results.json").write_text(json.dumps(data))
    return dst


def test_the_same_run_twice_is_kept_once_and_its_conditions_merge(reference, tmp_path):
    root = tmp_path / "ref"
    shutil.copytree(reference, root, ignore=shutil.ignore_patterns("report"))

    def clean_only(data):
        data["suite"], data["suite_id"], data["conditions"] = "door-clean", "door-clean-quick", ["clean"]
        for r in data["runs"]:
            r["conditions"] = {"clean": r["conditions"]["clean"]}

    _copy_suite(root / "door-quick", root / "door-clean-quick", clean_only)
    results, _ = join(load_sources([root / "door-clean-quick", root / "door-quick"]))
    assert len(results["runs"]) == 9 and len({r["run_id"] for r in results["runs"]}) == 9
    assert all(set(r["conditions"]) == {"clean", "light-position", "object-color"} for r in results["runs"])
    assert len(load_sources([root / "door-quick", root / "door-quick" / "results.json"])) == 1  # same file once


def test_a_record_stale_in_one_suite_and_not_asked_for_in_another_joins_and_stays_stale(reference, tmp_path):
    root = tmp_path / "ref"
    shutil.copytree(reference, root, ignore=shutil.ignore_patterns("report"))

    def stale_object_color(data):  # a suite asking for object-color finds its record made under another definition
        for r in data["runs"]:
            del r["conditions"]["object-color"]
            r["stale"] = ["object-color"]

    def clean_only(data):  # a suite that does not ask for it finds nothing stale
        data["suite"], data["suite_id"], data["conditions"] = "door-clean", "door-clean-quick", ["clean"]
        for r in data["runs"]:
            r["conditions"] = {"clean": r["conditions"]["clean"]}

    _copy_suite(root / "door-quick", root / "door-stale-quick", stale_object_color)
    _copy_suite(root / "door-quick", root / "door-clean-quick", clean_only)
    results, _ = join(load_sources([root / "door-stale-quick", root / "door-clean-quick"]))
    assert len(results["runs"]) == 9
    assert all(r["stale"] == ["object-color"] and "object-color" not in r["conditions"] for r in results["runs"])


def test_conflicting_duplicates_are_an_error_naming_the_run(reference, tmp_path):
    def tamper(data):
        data["suite_id"] = "door2-quick"
        data["runs"][0]["conditions"]["clean"]["episodes"][0]["success"] ^= True

    _copy_suite(reference / "door-quick", reference.parent / "door2-quick", tamper)
    run_id = json.loads((reference / "door-quick" / "results.json").read_text())["runs"][0]["run_id"]
    with pytest.raises(ReportInputError, match=f"run {run_id} .* differs between .*: evaluation under clean"):
        join(load_sources([reference / "door-quick", reference.parent / "door2-quick"]))
    res = CliRunner().invoke(main, ["report", str(reference / "door-quick"), str(reference.parent / "door2-quick"),
                                    "--out", str(tmp_path / "x"), "--no-gallery"])
    assert res.exit_code == 2 and run_id in res.output and not (tmp_path / "x").exists()


def test_report_command_joins_paths_and_a_whole_store(reference, joined, tmp_path):
    args = ["--no-gallery", "--reps", "200"]
    res = CliRunner().invoke(main, ["report", str(reference / "door-quick"), str(reference / "pen-quick"), *args])
    assert res.exit_code == 2 and "--out" in res.output
    res = CliRunner().invoke(main, ["report", str(reference / "door-quick"), str(reference / "pen-quick"),
                                    "--out", str(tmp_path / "two"), *args])
    assert res.exit_code == 0, res.output
    # the store holds a report folder (a summary, not a suite): --join takes the two suites only
    assert [d.name for d in suite_dirs(reference)] == ["door-quick", "pen-quick"]
    res = CliRunner().invoke(main, ["report", str(reference), "--join", "--out", str(tmp_path / "all"), *args])
    assert res.exit_code == 0, res.output
    a = json.loads((tmp_path / "two" / "results.json").read_text())
    b = json.loads((tmp_path / "all" / "results.json").read_text())
    assert a["scores"] == b["scores"] == joined[0]["scores"] and a["claims"] == b["claims"] == joined[0]["claims"]


def test_a_single_suite_report_is_unchanged_by_joining(reference, tmp_path):
    single = write_report(reference / "door-quick", tmp_path / "one", gallery=False, reps=200)
    summary = json.loads((single.parent / "results.json").read_text())
    assert summary["suite_id"] == "door-quick" and len(summary["sources"]) == 1
    assert summary["sources"][0]["path"].endswith("door-quick/results.json")
