"""`rrl-bench bench render`: per-task figures, selectable by family."""
import json

from click.testing import CliRunner

from rrl_bench.bench.render import command, measure


def test_measure_reports_positive_costs_and_the_family():
    row = measure("robosuite/lift", shadow_size=0, image_size=16, steps=2)
    assert row["family"] == "robosuite" and row["step_ms"] > 0 and row["render_ms_per_frame"] > 0


def test_family_option_selects_every_task_of_the_family():
    out = CliRunner().invoke(command, ["--family", "robosuite", "--shadow-sizes", "0", "--image-size", "16",
                                       "--steps", "1", "--json"])
    assert out.exit_code == 0, out.output
    rows = json.loads(out.output)
    assert [r["task"] for r in rows] == ["robosuite/lift", "robosuite/door", "robosuite/stack", "robosuite/pick-place-can"]
