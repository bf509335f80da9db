"""`rrl-bench bench render --conditions`: what each factor costs, in one command."""
from __future__ import annotations

import json

from click.testing import CliRunner

from rrl_bench.cli import main


def test_condition_costs_per_family_name_the_render_and_physics_each_family_pays():
    args = ["bench", "render", "--task", "dmc/cartpole-swingup", "--conditions", "moving-object,object-size",
            "--steps", "3", "--image-size", "16", "--json"]
    out = CliRunner().invoke(main, args)
    assert out.exit_code == 0, out.output
    dmc = json.loads(out.output[out.output.index("{"):])["families"]["dmc"]
    assert set(dmc["reset_ms"]) == {"clean", "moving-object", "object-size"}  # clean always, as the baseline
    assert "moving-object" in dmc["render_ms"] and "object-size" not in dmc["render_ms"]  # visual: a frame
    assert set(dmc["physics_ms"]) == {"clean", "object-size"}  # dynamics: a physics step
    assert all(v > 0 for v in dmc["physics_ms"].values())
    bad = CliRunner().invoke(main, ["bench", "render", "--task", "dmc/cartpole-swingup", "--conditions", "fog"])
    assert bad.exit_code == 2 and "unknown condition 'fog'" in bad.output
