"""Re-evaluate a finished DAPG-family pixel run with its policy's input scale floored.

    python scripts/input_scale_probe.py RUN_DIR --floor 0.01 --conditions clean,object-color [--episodes 25]

DAPG divides each input by the demos' standard deviation (+1e-8, as GaussianMLP does). A frozen-encoder
feature that never moves on the demo frames (a ReLU channel stuck at 0) has a scale near 1e-8, so when a
distractor turns it on, the policy sees a 1e8-sized input. This probe loads the run's policy and encoder
as its evaluation does, clamps `in_scale` from below at `--floor` (0 = unchanged, the stored result),
and evaluates on the standard episode seeds at one torch thread (the reference runs' setting; other
thread counts move EfficientNet-Lite0's features by ~1e-5, enough to change some episodes). An analysis,
not a method: the stored results stay as trained.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch

from rrl_bench.algos.dapg.observations import ObservationPipeline
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.dapg.trainer import PolicyAgent
from rrl_bench.algos.features import build_feature_encoder
from rrl_bench.envs.lockstep import Layout
from rrl_bench.run.evaluate import evaluate
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.tasks import get_task


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="a finished run: <store>/_store/<run-id>")
    ap.add_argument("--floor", type=float, default=0.01)
    ap.add_argument("--conditions", default="clean,object-color")
    ap.add_argument("--episodes", type=int, default=25)
    args = ap.parse_args()
    torch.set_num_threads(1)
    spec = json.loads((args.run_dir / "spec.json").read_text())
    method, task, profile = get_method(spec["method"]), get_task(spec["task"]), PROFILES[spec["profile"]]
    if not method.encoder or method.encoder == "vae":
        raise SystemExit(f"{spec['method']}: the probe serves DAPG-family runs on a frozen ImageNet-style encoder")
    state = torch.load(args.run_dir / "train" / "final.pt", weights_only=True)["policy"]
    encoder = build_feature_encoder(method.encoder, spec["encoder_weights"], profile.image_size, "cpu", spec["seed"])
    obs_dim, act_dim = state["in_scale"].shape[0], state["log_std"].shape[0]
    policy = GaussianMLP(obs_dim, act_dim, tuple(state[k].shape[0] for k in ("net.0.bias", "net.2.bias")))
    policy.load_state_dict(state)
    tiny = int((policy.in_scale < args.floor).sum())
    with torch.no_grad():
        policy.in_scale.clamp_(min=args.floor)
    agent = PolicyAgent(policy, ObservationPipeline(method, encoder), {})
    for condition in args.conditions.split(","):
        t0 = time.perf_counter()
        res = evaluate(agent, task, condition, args.episodes, profile, max_envs=5, layout=Layout("simple", 0))
        print(json.dumps({"run": args.run_dir.name, "floor": args.floor, "inputs_floored": tiny,
                          "condition": condition, "episodes": args.episodes, "success": res["success_rate"],
                          "seconds": round(time.perf_counter() - t0)}), flush=True)


if __name__ == "__main__":
    main()
