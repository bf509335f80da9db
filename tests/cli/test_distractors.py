"""`rrl-bench distractors preview|check`: the grid image, its sidecar, one-line errors."""
from __future__ import annotations

import json

import numpy as np
from click.testing import CliRunner
from PIL import Image

from rrl_bench.cli.distractors import cli
from rrl_bench.envs.gallery import GAP, HEADER, LABEL_WIDTH


def test_preview_writes_one_grid(tmp_path):
    res = CliRunner().invoke(cli, ["preview", "--task", "dmc/cartpole-swingup", "--conditions", "clean,random-object",
                                   "--conditions", "object-color@hard", "--n", "2", "--size", "24", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    img = np.asarray(Image.open(tmp_path / "dmc_cartpole-swingup.png"))
    assert img.shape == (HEADER + 3 * (24 + GAP), LABEL_WIDTH + 2 * (24 + GAP), 3)
    meta = json.loads((tmp_path / "dmc_cartpole-swingup.json").read_text())
    assert [r["condition"] for r in meta["rows"]] == ["clean", "random-object", "object-color@hard"]
    assert len(meta["rows"][1]["cells"]) == 2 and "random_object" in meta["rows"][1]["cells"][0]["params"]
    assert meta["rows"][0]["cells"][0]["seed"] == meta["rows"][2]["cells"][0]["seed"]


def test_preview_multi_camera_cells(tmp_path):
    res = CliRunner().invoke(cli, ["preview", "--task", "adroit/relocate", "--conditions", "light-direction",
                                   "--n", "1", "--size", "16", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    img = np.asarray(Image.open(tmp_path / "adroit_relocate.png"))
    assert img.shape[1] == LABEL_WIDTH + 3 * 16 + GAP


def test_preview_steps_shows_one_episode_moving(tmp_path):
    res = CliRunner().invoke(cli, ["preview", "--task", "dmc/cartpole-swingup", "--conditions", "clean,moving-object",
                                   "--steps", "0,4,8", "--size", "24", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    img = np.asarray(Image.open(tmp_path / "dmc_cartpole-swingup_steps.png")).astype(int)
    assert img.shape == (HEADER + 2 * (24 + GAP), LABEL_WIDTH + 3 * (24 + GAP), 3)
    cell = [[img[HEADER + r * 26:HEADER + r * 26 + 24, LABEL_WIDTH + c * 26:LABEL_WIDTH + c * 26 + 24] for c in range(3)]
            for r in range(2)]
    added = [np.abs(cell[1][c] - cell[0][c]).sum() for c in range(3)]  # the object, step by step
    assert min(added) > 0 and not np.array_equal(cell[1][0] - cell[0][0], cell[1][2] - cell[0][2])
    meta = json.loads((tmp_path / "dmc_cartpole-swingup_steps.json").read_text())
    assert meta["rows"][1]["cells"][0]["steps"] == [0, 4, 8]
    for bad in ("4,2", "a,b"):
        res = CliRunner().invoke(cli, ["preview", "--task", "dmc/cartpole-swingup", "--steps", bad, "--out", str(tmp_path)])
        assert res.exit_code == 2 and "--steps: expected ascending control steps" in res.output


def test_bad_condition_or_task_is_one_line(tmp_path):
    for args in (["--task", "adroit/door", "--conditions", "fog"], ["--task", "nope/x"],
                 ["--task", "adroit/door", "--conditions", "light-position@ultra"]):
        res = CliRunner().invoke(cli, ["preview", *args, "--out", str(tmp_path)])
        assert res.exit_code == 2
        lines = [ln for ln in res.output.splitlines() if ln.startswith("Error")]
        assert len(lines) == 1, res.output
    assert not list(tmp_path.iterdir())


def test_check_command(tmp_path):
    assert CliRunner().invoke(cli, ["check"]).exit_code == 0
    bad = tmp_path / "broken.toml"
    bad.write_text('description = "x"\n[easy.light_position]\nlow = 3\n')
    res = CliRunner().invoke(cli, ["check", str(bad)])
    assert res.exit_code == 1 and "broken.toml" in res.output and len(res.output.strip().splitlines()) == 1


def test_list_distractors_shows_each_presets_ranges():
    import json

    from click.testing import CliRunner

    from rrl_bench.cli import main

    out = CliRunner().invoke(main, ["list", "distractors"])
    assert out.exit_code == 0, out.output
    assert "hard: camera_pose shift=[0, 0.1] angle=[0, 10]" in out.output
    assert "medium: texture p=0.7 patterns=[checker, gradient, noise] tint=[0.3, 1]" in out.output
    items = {i["id"]: i for i in json.loads(CliRunner().invoke(main, ["list", "distractors", "--json"]).output)}
    assert items["camera-pose"]["ranges"]["easy"] == {"camera_pose": {"shift": [0.0, 0.02], "angle": [0.0, 2.0]}}
    presets = {i: item for i, item in items.items() if "strength" in item}
    assert "random-object" in presets and all(item["strength"] for item in presets.values()), presets
