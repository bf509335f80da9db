"""The CI gate's exit codes and tolerance semantics on crafted results."""
import json

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.report.compare import Band, parse_tolerance, verdict


def _gate(*args):
    return CliRunner().invoke(main, ["compare", *map(str, args)])


@pytest.fixture
def baseline(suite, tmp_path):
    path = tmp_path / "baseline.json"
    res = _gate(suite, "--baseline", path, "--write-baseline")
    assert res.exit_code == 0, res.output
    return path


def _edit(path, out, fn):
    """Apply fn to the headline scores (not the extra return rows of success tasks)."""
    data = json.loads(path.read_text())
    for s in data["scores"]:
        if s.get("measure", "score") == "score":
            fn(s)
    out.write_text(json.dumps(data))
    return out


def test_same_results_pass_and_print_the_table(suite, baseline):
    res = _gate(suite, "--baseline", baseline)
    assert res.exit_code == 0, res.output
    assert res.output.startswith("| metric | baseline | now | delta | verdict |")
    assert "adroit/door, RRL, light-position, quick" in res.output and "PASS" in res.output


def test_raw_and_summary_inputs_agree(suite, baseline, tmp_path):
    # the committed baseline is a summary; `now` may be either form
    assert _gate(baseline, "--baseline", suite).exit_code == 0


def test_drop_beyond_band_is_a_regression(baseline, tmp_path):
    def drop(s):
        if s["task"] == "adroit/door" and s["method"] == "RRL" and s["condition"] == "clean":
            s.update(mean=s["mean"] - 20, ci_low=s["ci_low"] - 20, ci_high=s["ci_high"] - 20)

    now = _edit(baseline, tmp_path / "now.json", drop)
    res = _gate(now, "--baseline", baseline)
    assert res.exit_code == 1, res.output
    assert "**regression**" in res.output and "-20.00" in res.output and "FAIL (1 of" in res.output
    assert _gate(now, "--baseline", baseline, "--tolerance", "success=25").exit_code == 0


def test_small_shift_within_band_passes_but_disjoint_intervals_fail(baseline, tmp_path):
    def shift(s):
        s.update(mean=s["mean"] - 2.0)

    assert _gate(_edit(baseline, tmp_path / "a.json", shift), "--baseline", baseline).exit_code == 0

    def tighten(s):  # same 2-point shift, but intervals collapsed so they no longer overlap
        s.update(mean=s["mean"] - 2.0, ci_low=s["mean"] - 2.0, ci_high=s["mean"] - 2.0)

    base_tight = _edit(baseline, tmp_path / "b.json", lambda s: s.update(ci_low=s["mean"], ci_high=s["mean"]))
    res = _gate(_edit(baseline, tmp_path / "c.json", tighten), "--baseline", base_tight)
    assert res.exit_code == 1 and "**regression**" in res.output


def test_success_tasks_are_also_gated_on_return(baseline, tmp_path):
    def fall(s):
        if s["measure"] == "return" and s["method"] == "RRL" and s["condition"] == "clean":
            s.update(mean=s["mean"] - 50, ci_low=s["ci_low"] - 50, ci_high=s["ci_high"] - 50)

    data = json.loads(baseline.read_text())
    assert any(s.get("measure") == "return" and s["metric"] == "return" for s in data["scores"])
    for s in data["scores"]:
        s.setdefault("measure", "score")
        fall(s)
    now = tmp_path / "now.json"
    now.write_text(json.dumps(data))
    res = _gate(now, "--baseline", baseline)
    assert res.exit_code == 1 and "**regression**" in res.output


def test_rise_fails_unless_one_sided(baseline, tmp_path):
    def rise(s):
        s.update(mean=s["mean"] + 30, ci_low=s["ci_low"] + 30, ci_high=s["ci_high"] + 30)

    now = _edit(baseline, tmp_path / "now.json", rise)
    res = _gate(now, "--baseline", baseline)
    assert res.exit_code == 1 and "**improved**" in res.output
    assert _gate(now, "--baseline", baseline, "--one-sided").exit_code == 0


def test_missing_score_fails_and_new_score_passes(baseline, tmp_path):
    data = json.loads(baseline.read_text())
    fewer = tmp_path / "fewer.json"
    fewer.write_text(json.dumps({**data, "scores": data["scores"][1:]}))
    res = _gate(fewer, "--baseline", baseline)
    assert res.exit_code == 1 and "**missing**" in res.output
    res = _gate(baseline, "--baseline", fewer)
    assert res.exit_code == 0 and "| new |" in res.output


@pytest.mark.parametrize("content", ["not json", "[1, 2]", '{"kind": "rrl-bench-summary"}',
                                     '{"kind": "rrl-bench-summary", "scores": [{"task": "x"}]}',
                                     '{"suite": "s", "runs": []}'])
def test_malformed_input_exits_2(baseline, tmp_path, content):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    for args in ((bad, "--baseline", baseline), (baseline, "--baseline", bad)):
        res = _gate(*args)
        assert res.exit_code == 2, (content, res.output)
        assert "Error:" in res.output and len(res.output.strip().splitlines()) == 1


def test_missing_file_bad_tolerance_and_unrelated_baseline_exit_2(suite, baseline, tmp_path):
    assert _gate(tmp_path / "nope.json", "--baseline", baseline).exit_code == 2
    assert _gate(suite, "--baseline", baseline, "--tolerance", "five").exit_code == 2
    data = json.loads(baseline.read_text())
    for s in data["scores"]:
        s["profile"] = "paper"
    other = tmp_path / "other.json"
    other.write_text(json.dumps(data))
    res = _gate(suite, "--baseline", other)
    assert res.exit_code == 2 and "no score in common" in res.output


def test_tolerance_parsing_and_band():
    bands = parse_tolerance(["3", "return=10%"])
    assert bands["success"] == Band(3.0, 0.0) and bands["return"] == Band(3.0, 0.10)
    assert bands["return"].width(100.0) == 10.0 and bands["return"].width(-10.0) == 3.0
    base = {"mean": 50.0, "ci_low": 45.0, "ci_high": 55.0}
    assert verdict(base, {"mean": 47.0, "ci_low": 42.0, "ci_high": 52.0}, Band(5.0))[1] == "ok"
    assert verdict(base, {"mean": 44.0, "ci_low": 39.0, "ci_high": 49.0}, Band(5.0))[1] == "regression"


def test_no_scores_now_is_a_failure_not_bad_input(baseline, tmp_path):
    data = json.loads(baseline.read_text())
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps({**data, "scores": []}))
    res = _gate(empty, "--baseline", baseline)
    assert res.exit_code == 1 and res.output.count("**missing**") == len(data["scores"])
