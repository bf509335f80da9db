"""Kept policies: every run writes policy.safetensors; `rrl-bench evaluate` reproduces its records from it alone."""
from __future__ import annotations

import json
import shutil

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.run import executor
from rrl_bench.run.policies import POLICY_FILE, PolicyFileError, load_policy, policy_meta
from rrl_bench.run.suites import load_suite

# the module trains three smoke runs (~60 s of a core); .ci/run runs it on every landing, and the
# default suite keeps tests/run/test_reference_policies.py's state-policy cases
pytestmark = pytest.mark.ci

SUITE = ('name = "kept"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\n'
         'methods = ["random", "RRL(EfficientNet-Lite0)", "FERM"]\nseeds = [0]\nconditions = ["clean"]\n'
         'eval_episodes = 2\n')


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A smoke store: the random baseline, a DAPG-family method on frozen features, a SAC-family pixel method."""
    root = tmp_path_factory.mktemp("kept")
    suite_file = root / "kept.toml"
    suite_file.write_text(SUITE)
    executor.run_suite(load_suite(str(suite_file)), str(root / "runs"), progress=False)
    return root


@pytest.fixture
def store(trained, tmp_path):
    """A private copy (tests delete records and training files)."""
    shutil.copytree(trained / "runs", tmp_path / "runs")
    shutil.copy(trained / "kept.toml", tmp_path / "kept.toml")
    return tmp_path


def _runs(root):
    return {json.loads((d / "spec.json").read_text())["method"]: d for d in (root / "runs" / "_store").iterdir()
            if (d / "spec.json").exists()}


def _without_timings(record: dict) -> dict:
    return {k: v for k, v in record.items() if k != "seconds"}


def _evaluate(*args):
    return CliRunner().invoke(main, ["evaluate", *map(str, args)])


def test_every_run_keeps_a_policy_without_training_state(trained):
    runs = _runs(trained)
    assert set(runs) == {"random", "RRL(EfficientNet-Lite0)", "FERM"}
    for method, run_dir in runs.items():
        meta = policy_meta(run_dir / POLICY_FILE)
        assert meta["run"]["method"] == method and meta["family"] in ("random", "dapg", "sac")
    # ImageNet features are rebuilt from the installed weights: only their identity is kept
    rrl = policy_meta(runs["RRL(EfficientNet-Lite0)"] / POLICY_FILE)
    assert rrl["encoder"]["name"] == "efficientnet_lite0" and len(rrl["encoder"]["weights_id"]["sha256"]) == 64
    from safetensors import safe_open

    with safe_open(str(runs["FERM"] / POLICY_FILE), "pt") as f:
        keys = list(f.keys())
    assert keys and all(k.startswith(("actor/", "action/")) for k in keys)  # no critic, optimiser or buffer
    assert not any(".encoder.head." in k for k in keys)  # the critic's projection head is training-only


@pytest.mark.parametrize("method", ["random", "RRL(EfficientNet-Lite0)", "FERM"])
def test_kept_policy_reproduces_its_records_without_training_files(store, method):
    run_dir = _runs(store)[method]
    before = json.loads((run_dir / "eval" / "clean.json").read_text())
    shutil.rmtree(run_dir / "eval")
    shutil.rmtree(run_dir / "train")  # checkpoints, curve, demo features: evaluating needs none of them
    result = _evaluate("--store", store / "runs", "--run", run_dir.name, "--conditions", "clean", "--episodes", 2)
    assert result.exit_code == 0, result.output
    after = json.loads((run_dir / "eval" / "clean.json").read_text())
    assert _without_timings(after) == _without_timings(before)  # episodes, returns, success: bit for bit
    # and a stored condition, evaluated again and compared
    result = _evaluate("--store", store / "runs", "--run", run_dir.name, "--conditions", "clean", "--verify")
    assert result.exit_code == 0 and "identical" in result.output, result.output


def test_suite_mode_adds_a_condition_to_results(store):
    result = _evaluate("--store", store / "runs", "--suite", store / "kept.toml", "--conditions", "sensor-noise@easy")
    assert result.exit_code == 0, result.output
    results = json.loads((store / "runs" / "kept-smoke" / "results.json").read_text())
    assert results["conditions"] == ["clean", "sensor-noise@easy"]
    assert all(set(r["conditions"]) == {"clean", "sensor-noise@easy"} for r in results["runs"])
    assert all(r["conditions"]["sensor-noise@easy"]["n_episodes"] == 2 for r in results["runs"])


def test_policy_file_mode_needs_no_store(store):
    path = _runs(store)["random"] / POLICY_FILE
    result = _evaluate("--policy", path, "--task", "mjrl/reacher", "--conditions", "clean", "--episodes", 2)
    assert result.exit_code == 0 and "clean" in result.output, result.output


def test_missing_and_corrupt_policy_files_are_one_line_and_exit_2(store, tmp_path):
    missing = _evaluate("--policy", tmp_path / "nope.safetensors", "--conditions", "clean")
    assert missing.exit_code == 2 and len(missing.output.strip().splitlines()) == 1, missing.output
    assert "not found" in missing.output
    good = (_runs(store)["FERM"] / POLICY_FILE).read_bytes()
    for name, data in (("garbage", b"not a policy at all"), ("truncated", good[:len(good) // 2]),
                       ("flipped", good[:-5] + bytes([good[-5] ^ 0xFF]) + good[-4:])):
        path = tmp_path / f"{name}.safetensors"
        path.write_bytes(data)
        with pytest.raises(PolicyFileError):
            load_policy(path)
        result = _evaluate("--policy", path, "--conditions", "clean")
        assert result.exit_code == 2 and len(result.output.strip().splitlines()) == 1, (name, result.output)
    run_dir = _runs(store)["random"]
    (run_dir / POLICY_FILE).unlink()
    result = _evaluate("--store", store / "runs", "--run", run_dir.name, "--conditions", "clean")
    assert result.exit_code == 2 and len(result.output.strip().splitlines()) == 1, result.output


def test_unknown_condition_is_one_line(store):
    result = _evaluate("--policy", _runs(store)["random"] / POLICY_FILE, "--conditions", "clean,no-such-thing")
    assert result.exit_code == 2 and len(result.output.strip().splitlines()) == 1, result.output


def test_a_vae_encoder_travels_in_the_file_and_acts_the_same(tmp_path):
    """RRL(VAE)'s task-trained encoder is shipped nowhere: its feature weights are in the artifact."""
    from types import SimpleNamespace

    import numpy as np
    import torch

    from rrl_bench.algos.dapg.observations import ObservationPipeline
    from rrl_bench.algos.dapg.policy import GaussianMLP
    from rrl_bench.algos.dapg.trainer import PolicyAgent
    from rrl_bench.encoders import build_encoder

    vae = build_encoder("vae", "random", seed=3)
    with torch.no_grad():  # weights no seeded init reproduces, as a trained VAE's
        for p in vae.module.parameters():
            p.add_(0.01)
    method = SimpleNamespace(id="RRL(VAE)", observations=("features", "proprio"))
    agent = PolicyAgent(GaussianMLP(512 + 3, 2, (8, 8), seed=1), ObservationPipeline(method, vae), {"config": {}})
    path = agent.export(tmp_path / POLICY_FILE, {"run": {"method": "RRL(VAE)"}})
    loaded = load_policy(path)
    rng = np.random.default_rng(0)
    obs = {"pixels": rng.integers(0, 256, (3, 1, 64, 64, 3), dtype=np.uint8),
           "proprio": rng.normal(size=(3, 3)).astype(np.float32)}
    assert np.array_equal(loaded.act(obs), agent.act(obs))
    assert loaded.provenance()["sha256"] == agent.provenance()["sha256"]
