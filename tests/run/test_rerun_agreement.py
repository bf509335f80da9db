"""A rerun's curve and records against the run it superseded: timing columns never count, the
first learning statistic that differs is named, and records under another key are not compared."""
import json

from rrl_bench.run.rerun_agreement import compare_runs

HEADER = "iteration,samples,success_pct,iteration_s\n"


def _run(root, rows, records=None):
    (root / "train").mkdir(parents=True)
    (root / "train" / "curve.csv").write_text(HEADER + "".join(rows))
    (root / "eval").mkdir()
    for name, (key, successes) in (records or {}).items():
        episodes = [{"seed": i, "success": s, "return": float(s)} for i, s in enumerate(successes)]
        (root / "eval" / f"{name}.json").write_text(json.dumps({"condition_key": key, "episodes": episodes}))
    return root


def test_equal_learning_statistics_reproduce_whatever_the_timings(tmp_path):
    new = _run(tmp_path / "new", ["1,4000,50.0,89.1\n", "2,8000,75.0,90.3\n"], {"clean": ("k", [1, 0, 1])})
    old = _run(tmp_path / "old", ["1,4000,50.0,120.7\n", "2,8000,75.0,131.0\n"], {"clean": ("k", [1, 0, 1])})
    agreement = compare_runs(new, old)
    assert agreement.reproduces
    assert agreement.summary() == "curve equal in all 2 rows outside timing; 1 evaluation record(s) equal episode by episode"


def test_the_first_differing_statistic_and_the_differing_episodes_are_named(tmp_path):
    new = _run(tmp_path / "new", ["1,4000,50.0,1\n", "2,8000,70.0,1\n", "3,12000,60.0,1\n"],
               {"clean": ("k", [1, 0, 1]), "object-color": ("new-key", [0, 0, 0])})
    old = _run(tmp_path / "old", ["1,4000,50.0,1\n", "2,8000,75.0,1\n"],
               {"clean": ("k", [1, 1, 0]), "object-color": ("old-key", [1, 1, 1])})
    agreement = compare_runs(new, old)
    assert not agreement.reproduces
    assert agreement.first_difference == "row 2: success_pct 70.0 against 75.0"
    assert agreement.length_note == "3 rows against 2"
    assert agreement.records == {"clean": 2}, "a record under another condition key is not compared"


def test_a_run_without_a_curve_gives_no_verdict(tmp_path):
    new = _run(tmp_path / "new", ["1,4000,50.0,1\n"])
    (tmp_path / "old").mkdir()
    assert compare_runs(new, tmp_path / "old") is None
