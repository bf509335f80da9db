"""The shipped robosuite suite: validates at every profile; one method runs end to end."""
import json

import pytest

from rrl_bench.core.profiles import PROFILES
from rrl_bench.run.suites import load_suite


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_robosuite_suite_validates_at_every_profile(profile):
    suite = load_suite("robosuite", profile=profile)
    assert set(suite.tasks) == {"robosuite/lift", "robosuite/stack", "robosuite/door", "robosuite/pick-place-can"} and suite.profile == profile
    assert {"DAPG(State)", "RRL(EfficientNet-Lite0)", "FERM"} == set(suite.methods)


@pytest.mark.ci  # ~20-50 s (worker start-ups, training); .ci/run runs it on every landing
def test_dapg_state_runs_on_lift_at_the_smoke_profile(tmp_path):
    from rrl_bench.run import executor

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["robosuite/lift"]\nmethods = ["DAPG(State)"]\n'
                          'seeds = [0]\nconditions = ["clean", "object-color"]\neval_episodes = 2\n')
    out = executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False)
    (run,) = json.loads(out.read_text())["runs"]
    assert run["status"] == "done" and set(run["conditions"]) == {"clean", "object-color"}
    for result in run["conditions"].values():
        assert len(result["episodes"]) == 2
        assert all(len(e) and "success" in e for e in result["episodes"])
