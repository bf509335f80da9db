"""`rrl-bench saliency` end to end on tiny frames: PNGs, numbers in [0, 1], provenance, one-line errors."""
import json

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.run.evaluate import eval_seeds
from rrl_bench.core.store import RunSpec
from rrl_bench.util.files import atomic_write_json


def _invoke(*args):
    return CliRunner().invoke(main, ["saliency", *args])


def _masses(summary, target):
    return [v for c in summary["conditions"] for v in summary["summary"][c][target].values()]


def test_saliency_writes_pngs_and_object_mass_per_condition(tmp_path):
    out = tmp_path / "sal"
    res = _invoke("--task", "adroit/door", "--encoder", "resnet18", "--weights", "random",
                  "--conditions", "clean,object-color", "--episodes", "1", "--image-size", "32", "--steps", "0,2",
                  "--out", str(out))
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "saliency.json").read_text())
    assert summary["conditions"] == ["clean", "object-color"]
    assert summary["encoder"]["weights"] == "random" and summary["encoder"]["sha256"]
    assert summary["targets"]["imagenet"]["head"] == "random"
    assert summary["frames"]["seeds"] == eval_seeds(1) and summary["frames"]["steps"] == [0, 2]
    masses = _masses(summary, "imagenet")
    assert len(masses) == 4 and all(0.0 <= m <= 1.0 for m in masses)
    for cond in summary["conditions"]:
        frames = summary["per_condition"][cond]["frames"]
        assert [f["step"] for f in frames] == [0, 2]
        for f in frames:
            assert (out / f["png"]).stat().st_size > 1000
    # same seeds and zero actions: the masks (physics) agree across conditions, the maps do not have to
    areas = [[f["area"]["either"] for f in summary["per_condition"][c]["frames"]] for c in summary["conditions"]]
    assert areas[0] == areas[1]
    shift = summary["shift"]["object-color"]["imagenet"]["gradcam"]
    assert shift == pytest.approx(summary["summary"]["object-color"]["imagenet"]["gradcam"]
                                  - summary["summary"]["clean"]["imagenet"]["gradcam"])
    assert "object mass, imagenet gradcam: clean" in res.output


def _fake_run(tmp_path, action_dim=28):
    """A run directory as the DAPG trainer leaves it: spec.json and train/final.pt {"policy": state dict}."""
    import rrl_bench

    spec = RunSpec(task="adroit/door", method="RRL(ResNet18)", seed=0, profile="smoke", encoder_weights="random")
    run_dir = tmp_path / "_store" / spec.run_id
    atomic_write_json(run_dir / "spec.json", json.loads(spec.canonical()))
    env = rrl_bench.make("adroit/door", pixels=False)
    proprio, act = env.observation_space["proprio"].shape[0], env.action_space.shape[0]
    env.close()
    policy = GaussianMLP(512 + proprio, act, (8, 8), seed=1)
    with torch.no_grad():
        policy.net[-1].weight.normal_()  # the trainer's 1e-2 init would make the action nearly constant
    (run_dir / "train").mkdir(parents=True)
    torch.save({"policy": policy.state_dict(), "iteration": 1}, run_dir / "train" / "final.pt")
    return run_dir


def test_saliency_with_a_run_adds_the_policy_target(tmp_path):
    run_dir = _fake_run(tmp_path)
    out = tmp_path / "sal"
    res = _invoke("--task", "adroit/door", "--run", str(run_dir), "--conditions", "light-direction",
                  "--episodes", "1", "--steps", "0", "--action", "3", "--out", str(out))
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "saliency.json").read_text())
    assert summary["conditions"] == ["clean", "light-direction"]  # clean is always the reference
    assert summary["image_size"] == 64  # the run's profile (smoke)
    assert summary["targets"]["policy"]["method"] == "RRL(ResNet18)"
    assert summary["targets"]["policy"]["target"] == "|mean action dimension 3|"
    assert summary["encoder"]["weights"] == "random"
    # None where every Grad-CAM map is zero (no positive evidence); guided backprop always has mass
    assert all(m is None or 0.0 <= m <= 1.0 for m in _masses(summary, "policy"))
    assert all(summary["summary"][c]["policy"]["guided_backprop"] is not None for c in summary["conditions"])
    frame = summary["per_condition"]["clean"]["frames"][0]
    assert set(frame["mass"]) == {"imagenet", "policy"}
    zero = summary["per_condition"]["clean"]["zero_maps"]["policy"]["gradcam"]
    assert zero == (frame["mass"]["policy"]["gradcam"]["either"] is None)


@pytest.mark.parametrize("args, message", [
    (["--conditions", "clean,fog"], "unknown condition 'fog'"),
    (["--conditions", "clean", "--steps", "0,500"], "--steps must be"),
    (["--conditions", "clean", "--encoder", "vae"], "saliency supports"),
    (["--conditions", "clean", "--encoder", "resnet34", "--weights", "imagenet"], "ImageNet weights for resnet34"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, args, message):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "no-weights"))  # resnet34's ImageNet file is not there
    res = _invoke("--task", "adroit/door", "--image-size", "32", "--out", str(tmp_path / "x"), *args)
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0], res.output


def test_run_must_be_a_pixel_dapg_run(tmp_path):
    spec = RunSpec(task="adroit/door", method="DAPG(State)", seed=0, profile="smoke")
    run_dir = tmp_path / spec.run_id
    atomic_write_json(run_dir / "spec.json", json.loads(spec.canonical()))
    res = _invoke("--task", "adroit/door", "--run", str(run_dir), "--conditions", "clean", "--out", str(tmp_path / "x"))
    assert res.exit_code == 2 and "not a DAPG-family run on frozen ImageNet features" in res.output
