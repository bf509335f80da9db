"""Preflight: a condition a task cannot take stops the suite before any training."""
from __future__ import annotations

import pytest

from rrl_bench.perturb import dynamics
from rrl_bench.run.preflight import check_conditions_apply
from rrl_bench.run.suites import load_suite


def _suite(tmp_path, task, conditions):
    path = tmp_path / "s.toml"
    path.write_text(f'name = "s"\nprofile = "smoke"\ntasks = ["{task}"]\nmethods = ["random"]\nseeds = [0]\n'
                    f"conditions = {conditions!r}\n".replace("'", '"'))
    return load_suite(str(path))


def test_a_task_that_cannot_take_a_condition_is_one_line_before_training(tmp_path, monkeypatch):
    check_conditions_apply(_suite(tmp_path, "adroit/door", ["clean", "object-size@hard", "moving-background"]))
    monkeypatch.setattr(dynamics, "size_units", lambda model, task: [])  # as if door's objects were meshes
    with pytest.raises(ValueError) as exc:
        check_conditions_apply(_suite(tmp_path, "adroit/door", ["clean", "light-position+object-size"]))
    assert str(exc.value).startswith("suite 's', condition 'light-position+object-size': object-size: adroit/door")
    assert "\n" not in str(exc.value)


@pytest.mark.ci
def test_object_size_on_a_task_of_meshes_is_refused_by_the_cli(tmp_path):
    from click.testing import CliRunner

    from rrl_bench.cli import main

    suite = _suite(tmp_path, "robosuite/pick-place-can", ["clean", "object-size"])
    out = CliRunner().invoke(main, ["run", "--suite", suite.path, "--store", str(tmp_path / "S"), "--workers", "1"])
    assert out.exit_code != 0 and "no task object made of primitive geoms" in out.output
    assert not (tmp_path / "S" / "_store").exists()
