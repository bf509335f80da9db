"""A suite that asks for saliency gets an attention-map section: numbers, PNG links, reuse on rewrite."""
import json

import torch

import rrl_bench
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.report import write_report
from rrl_bench.core.store import RunSpec
from rrl_bench.util.files import atomic_write_json

from .synth import make_suite


def _finish_rrl_run(results_path):
    """Give the synthetic RRL run what the DAPG trainer leaves behind: spec.json and train/final.pt."""
    results = json.loads(results_path.read_text())
    run = next(r for r in results["runs"] if r["method"] == "RRL")
    spec = RunSpec(run["task"], run["method"], run["seed"], run["profile"], run["encoder_weights"], run["code_version"])
    run_dir = results_path.parent.parent / "_store" / spec.run_id
    atomic_write_json(run_dir / "spec.json", json.loads(spec.canonical()))
    env = rrl_bench.make(run["task"], pixels=False)
    obs_dim, act_dim = 512 + env.observation_space["proprio"].shape[0], env.action_space.shape[0]
    env.close()
    torch.save({"policy": GaussianMLP(obs_dim, act_dim, (8,)).state_dict()}, run_dir / "train" / "final.pt")
    return results, run


def test_report_adds_attention_maps_when_the_suite_asks(tmp_path):
    path = make_suite(tmp_path / "store", profile="smoke", tasks=("adroit/door",), methods=("RRL", "DAPG(State)"),
                      seeds=(0,), conditions=("clean", "object-color", "sensor-noise"), episodes=2, weights="random")
    results, run = _finish_rrl_run(path)
    path.write_text(json.dumps({**results, "saliency": {"episodes": 1, "steps": [0]}}))
    index = write_report(path.parent, gallery=False, reps=50)
    md = (index.parent / "report.md").read_text()
    assert "## Attention maps: saliency on object and robot pixels" in md
    row = next(line for line in md.splitlines() if line.startswith("| adroit/door | RRL s0 [random] | ImageNet top-1"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[3] == "Grad-CAM" and all(0 <= float(c) <= 1 for c in cells[4:7] if c != "-")  # area, clean, color
    folder = index.parent / cells[7]
    summary = json.loads((folder / "saliency.json").read_text())
    assert summary["conditions"] == ["clean", "object-color"]  # visual conditions only
    assert summary["targets"]["policy"]["run_id"] == run["run_id"] and summary["encoder"]["weights"] == "random"
    pngs = sorted(p.relative_to(index.parent).as_posix() for p in folder.rglob("*.png"))
    assert len(pngs) == 2 and all(f"]({p})" in md for p in pngs)
    assert "data-table=\"saliency\"" in index.read_text()
    # rewriting the report reuses the maps
    stamp = (folder / "saliency.json").stat().st_mtime_ns
    write_report(path.parent, gallery=False, reps=50)
    assert (folder / "saliency.json").stat().st_mtime_ns == stamp


def test_no_section_unless_asked(tmp_path):
    path = make_suite(tmp_path / "store", profile="smoke", tasks=("adroit/door",), methods=("RRL",), seeds=(0,),
                      conditions=("clean",), episodes=2, weights="random")
    index = write_report(path.parent, gallery=False, reps=50)
    assert "Attention maps" not in (index.parent / "report.md").read_text()
    assert not (index.parent / "saliency").exists()
