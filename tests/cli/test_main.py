import json

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main


@pytest.mark.parametrize("what", ["tasks", "methods", "distractors", "profiles", "encoders"])
def test_list_json_gives_objects_with_id_and_description(what):
    out = CliRunner().invoke(main, ["list", what, "--json"])
    assert out.exit_code == 0, out.output
    items = json.loads(out.output)
    assert isinstance(items, list)
    assert all(isinstance(i["id"], str) and isinstance(i["description"], str) for i in items)
    if what == "tasks":
        assert len(items) == 16 and any("Meta-World" in i["backend"] for i in items)
        assert {i["id"] for i in items} >= {"robosuite/lift", "robosuite/door", "robosuite/stack", "robosuite/pick-place-can"}


def test_help_lists_the_commands():
    out = CliRunner().invoke(main, ["--help"])
    assert out.exit_code == 0
    for cmd in ("run", "list", "bench", "report", "compare", "leaderboard", "demos", "distractors"):
        assert cmd in out.output


@pytest.mark.ci  # ~10 s (spawns a pool); .ci/run runs it on every landing
def test_process_pool_gives_the_in_process_numbers(tmp_path):
    from rrl_bench.run.executor import run_suite
    from rrl_bench.run.suites import validate_suite

    suite = validate_suite({"name": "pool", "profile": "smoke", "tasks": ["dmc/cartpole-swingup", "mjrl/reacher"],
                            "methods": ["random"], "seeds": [0], "conditions": ["clean"]}, "mem")
    one = json.loads(run_suite(suite, str(tmp_path / "a"), workers=1, progress=False).read_text())
    two = json.loads(run_suite(suite, str(tmp_path / "b"), workers=2, progress=False).read_text())
    strip = lambda res: [(r["run_id"], r["conditions"]["clean"]["episodes"]) for r in res["runs"]]  # noqa: E731
    assert strip(one) == strip(two)
