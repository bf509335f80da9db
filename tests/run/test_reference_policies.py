"""Checked-in reference policies reproduce their checked-in evaluation records.

One kept policy per kind of agent (a state MLP, a pixel RRL agent with its frozen ImageNet
encoder, one with the task-trained VAE encoder its policy file carries, a SAC pixel agent):
the first episodes of a fresh evaluation (the first seeds of the same stream) must equal the
stored record's, episode for episode. Exact on the machine and thread count that made them;
another CPU may round a matmul differently, which over 200 steps can move a return, hence
the small tolerance on returns (success and goal steps must still match).
"""
import json
from pathlib import Path

import pytest

from rrl_bench.core.profiles import PROFILES
from rrl_bench.run.evaluate import evaluate
from rrl_bench.run.policies import load_policy, policy_meta, spec_of
from rrl_bench.tasks import get_task

STORE = Path(__file__).resolve().parents[2] / "reports/reference/_store"
RUNS = {"state MLP (door DAPG(State) s0)": "f79c823e32435186",
        "pixels + frozen encoder (door RRL(EfficientNet-Lite0) s0)": "46911bad526b9fa5",
        "pixels + task-trained VAE (door RRL(VAE) s0)": "b7d72ac4aa218808",
        "SAC on pixels, frame stack (reacher FERM s0)": "a46879638f71cb8b"}
EPISODES = 4  # one lockstep chunk, as in the stored record: a pixel agent encodes a chunk's frames as one
# batch, and another batch size may round the convolutions differently


# the pixel agents under one condition each (an episode costs ~5 s at the cpu profile): object-color
# for RRL (its draws included), light-direction for RRL(VAE) (where it loses most), clean for FERM
# (the only condition its control run has); the pixel cases, ~17-22 s each, run in .ci/run's `-m ci` step
CASES = [(RUNS["state MLP (door DAPG(State) s0)"], "clean"), (RUNS["state MLP (door DAPG(State) s0)"], "object-color"),
         pytest.param(RUNS["pixels + frozen encoder (door RRL(EfficientNet-Lite0) s0)"], "object-color",
                      marks=pytest.mark.ci),
         pytest.param(RUNS["pixels + task-trained VAE (door RRL(VAE) s0)"], "light-direction", marks=pytest.mark.ci),
         pytest.param(RUNS["SAC on pixels, frame stack (reacher FERM s0)"], "clean", marks=pytest.mark.ci)]


@pytest.mark.parametrize("run_id, condition", CASES, ids=["state clean", "state object-color", "RRL object-color",
                                                          "RRL(VAE) light-direction", "FERM clean"])
def test_a_checked_in_policy_reproduces_its_record(run_id, condition):
    if not (STORE / run_id / "eval" / f"{condition}.json").exists():
        pytest.skip(f"{run_id} was not evaluated under {condition}")
    import torch

    path = STORE / run_id / "policy.safetensors"
    if not path.exists():
        pytest.skip(f"{run_id}: no checked-in policy")
    meta = policy_meta(path)
    spec = spec_of(meta)
    torch.set_num_threads(int(meta.get("torch_threads") or 1))
    stored = json.loads((STORE / run_id / "eval" / f"{condition}.json").read_text())["episodes"][:EPISODES]
    again = evaluate(load_policy(path), get_task(spec.task), condition, EPISODES, PROFILES[spec.profile])["episodes"]
    for a, b in zip(again, stored):
        assert (a["seed"], a["success"], a["goal_steps"], a["condition_params"]) == \
            (b["seed"], b["success"], b["goal_steps"], b["condition_params"])
        assert a["return"] == pytest.approx(b["return"], rel=1e-5)
