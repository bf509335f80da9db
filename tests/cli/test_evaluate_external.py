"""`rrl-bench evaluate --policy module:factory`: a policy trained elsewhere, under the suite's seeds."""
import json
import sys
import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main

REPO = Path(__file__).resolve().parents[2]
DOOR_POLICY = REPO / "reports/reference/_store/f79c823e32435186/policy.safetensors"

BAD = textwrap.dedent('''
    import numpy as np

    class Policy:
        needs_pixels = False

        def __init__(self, how):
            self.how, self.t = how, 0

        def reset(self):
            self.t = 0

        def act(self, obs):
            self.t += 1
            if self.how == "shape":
                return np.zeros(7)
            if self.how == "nan" and self.t == 3:
                return np.full(1, np.nan)
            if self.how == "raise" and self.t == 2:
                raise RuntimeError("boom")
            return np.zeros(1)

    def wrong_shape():
        return Policy("shape")

    def nan_actions():
        return Policy("nan")

    def raises():
        return Policy("raise")

    def fine():
        return Policy("fine")
''')


@pytest.fixture()
def policies(tmp_path, monkeypatch):
    (tmp_path / "user_policies.py").write_text(BAD)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "user_policies", raising=False)  # another test's copy
    return tmp_path


def _evaluate(*args):
    return CliRunner().invoke(main, ["evaluate", *args])


@pytest.mark.skipif(not DOOR_POLICY.exists(), reason="reference policy not checked in")
def test_external_policy_gives_the_built_in_evaluators_numbers(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)  # examples/ resolves from the current directory, as `python -m` would
    ext, own = tmp_path / "ext.json", tmp_path / "own.json"
    conds = "clean,sensor-noise"
    r1 = _evaluate("--policy", "examples.external_policy:door_expert", "--task", "adroit/door",
                   "--conditions", conds, "--episodes", "2", "--out", str(ext))
    r2 = _evaluate("--policy", str(DOOR_POLICY), "--conditions", conds, "--episodes", "2", "--out", str(own))
    assert r1.exit_code == 0 and r2.exit_code == 0, r1.output + r2.output
    a, b = json.loads(ext.read_text())["records"], json.loads(own.read_text())["records"]
    for c in ("clean", "sensor-noise"):
        assert [(e["seed"], e["return"], e["success"]) for e in a[c]["episodes"]] == \
            [(e["seed"], e["return"], e["success"]) for e in b[c]["episodes"]]
        assert a[c]["condition_key"] == b[c]["condition_key"]


@pytest.mark.parametrize("factory, message", [
    ("wrong_shape", "action of shape (7,) at episode seed"),
    ("nan_actions", "non-finite action at episode seed"),
    ("raises", "raised at episode seed"),
])
def test_a_misbehaving_policy_is_one_line_naming_episode_and_step(policies, tmp_path, factory, message):
    out = tmp_path / "rows.json"
    res = _evaluate("--policy", f"user_policies:{factory}", "--task", "dmc/cartpole-swingup", "--profile", "smoke",
                    "--conditions", "clean", "--episodes", "2", "--out", str(out))
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and ", step " in lines[0], res.output
    assert not out.exists()  # nothing written


def test_a_stateful_policy_runs_and_bad_references_are_one_line(policies):
    ok = _evaluate("--policy", "user_policies:fine", "--task", "dmc/cartpole-swingup", "--profile", "smoke",
                   "--conditions", "clean", "--episodes", "2")
    assert ok.exit_code == 0 and "external:user_policies:fine" in ok.output, ok.output
    for args, message in ((["--policy", "no_such_module:f", "--task", "dmc/cartpole-swingup"], "cannot import"),
                          (["--policy", "user_policies:missing", "--task", "dmc/cartpole-swingup"], "no callable"),
                          (["--policy", "user_policies:fine"], "needs --task")):
        res = _evaluate(*args, "--conditions", "clean", "--episodes", "1")
        assert res.exit_code == 2 and message in res.output and len(res.output.strip().splitlines()) == 1, res.output


def test_an_external_policy_kept_in_a_store_gets_results_a_report_and_unofficial_rows(policies, tmp_path):
    store = tmp_path / "store"
    args = ["--policy", "user_policies:fine", "--task", "dmc/cartpole-swingup", "--profile", "smoke",
            "--episodes", "2", "--store", str(store)]
    first = _evaluate(*args, "--conditions", "clean")
    assert first.exit_code == 0, first.output
    results = store / "external-smoke" / "results.json"
    [run] = json.loads(results.read_text())["runs"]
    assert run["method"] == "external:user_policies:fine" and run["status"] == "done"
    assert set(run["conditions"]) == {"clean"}
    [clean] = store.glob("_store/*/eval/clean.json")
    before = clean.stat().st_mtime_ns
    more = _evaluate(*args, "--conditions", "clean,sensor-noise")
    assert more.exit_code == 0 and "clean: " in more.output and "(stored" in more.output, more.output
    assert clean.stat().st_mtime_ns == before, "a stored condition is kept, not evaluated again"
    assert set(json.loads(results.read_text())["runs"][0]["conditions"]) == {"clean", "sensor-noise"}
    summary = store / "external-smoke" / "report" / "results.json"
    assert (summary.parent / "report.md").exists()

    board = tmp_path / "leaderboard.csv"
    refused = CliRunner().invoke(main, ["leaderboard", "add", str(summary), "--file", str(board)])
    assert refused.exit_code != 0 and "external policy" in refused.output and not board.exists()
    added = CliRunner().invoke(main, ["leaderboard", "add", str(summary), "--file", str(board), "--allow-unofficial"])
    assert added.exit_code == 0, added.output
    rows = board.read_text().splitlines()[1:]
    assert len(rows) == 2 and all(r.endswith(",rrl-bench-unofficial") and ",external:user_policies:fine," in r
                                  for r in rows)

    # the policy's code changes: another run, and the old one's records stay
    (policies / "user_policies.py").write_text(BAD + "\n# retrained\n")
    again = _evaluate(*args, "--conditions", "clean")
    assert again.exit_code == 0 and "(evaluated" in again.output, again.output
    assert len(list(store.glob("_store/*/spec.json"))) == 2 and clean.stat().st_mtime_ns == before
    assert len(json.loads(results.read_text())["runs"]) == 2
