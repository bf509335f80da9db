"""Can behaviour cloning imitate a task's demos? BC closed-loop success, before any DAPG run.

    rrl-bench demos bc-probe --task adroit/hammer          # the set runs use, paper's BC, 20 seeds
    python -m rrl_bench.algos.dapg.bc_probe --task adroit/door --demos 25 --episodes 10
    python -m rrl_bench.algos.dapg.bc_probe --task adroit/hammer --noise 0,0.1:0.9,0.2:0.5 --epochs 5,50 --bc-seeds 0,1

For each action-noise scale (0 = clean expert rollouts; see generate.py on DART noise) it
builds the demo set with get_demos, trains the DAPG warm start on it (rrl_bench.algos.dapg.bc:
GaussianMLP (256, 256) on the state obs, MSE, batch 32, lr 1e-3) for each epoch count (5 is
the paper's), and rolls the policy's mean action out on `--episodes` fresh reset seeds
(never a demo's), for each BC seed. Success is the task's metric (goal steps >
task.success_steps); the BC rate pools the episodes of all BC seeds.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch

import rrl_bench
from rrl_bench.util import seeding
from rrl_bench.algos.dapg.bc import behaviour_clone
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.demos.format import DemoSet
from rrl_bench.demos.generate import NO_NOISE, ActionNoise, default_cache_dir, get_demos
from rrl_bench.tasks import get_task


def train_bc(demos: DemoSet, epochs: int, seed: int = 0, hidden=(256, 256)) -> GaussianMLP:
    obs = np.concatenate([ep.states[:-1] for ep in demos.episodes]).astype(np.float32)
    act = np.concatenate([ep.actions for ep in demos.episodes]).astype(np.float32)
    policy = GaussianMLP(obs.shape[1], act.shape[1], hidden, seed=seed)
    behaviour_clone(policy, obs, act, epochs=epochs, seed=seed)
    return policy


def evaluate(policy: GaussianMLP, task_id: str, episodes: int, seed: int = 0) -> list[int]:
    """Goal steps of each mean-action episode; reset seeds come from their own stream."""
    env = rrl_bench.make(task_id, pixels=False)
    goal_steps = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seeding.episode_seed(seed, i, "bc-probe-eval"))
        steps = 0
        for _ in range(env.horizon):
            action = policy.act(obs["state"][None].astype(np.float32), rng=None)[0]
            obs, _, terminated, truncated, info = env.step(action)
            steps += bool(info["success"])
            if terminated or truncated:
                break
        goal_steps.append(steps)
    return goal_steps


def probe_demoset(demos: DemoSet, episodes: int = 20, epochs: int = 5, bc_seeds=(0,), seed: int = 0) -> dict:
    """BC (the paper's settings) on `demos`, rolled out on `episodes` fixed reset seeds per BC seed."""
    task = get_task(demos.task_id)
    t0 = time.perf_counter()
    per_seed = [evaluate(train_bc(demos, epochs, s), task.id, episodes, seed) for s in bc_seeds]
    wins = [[g > (task.success_steps or 0) for g in steps] for steps in per_seed]
    return {"task": task.id, "demos": demos.provenance(), "demo_success": demos.success_rate(task.success_steps or 0),
            "epochs": epochs, "episodes": episodes, "bc_seeds": list(bc_seeds), "success_rate": float(np.mean(wins)),
            "solved_per_seed": [int(sum(w)) for w in wins], "goal_steps": per_seed,
            "seconds": round(time.perf_counter() - t0, 1)}


def probe(task_id: str, n_demos: int, episodes: int, noises, epochs_list, bc_seeds=(0,), seed: int = 0,
          cache_dir=None, max_attempts: int | None = None):
    """One row per (noise, epochs): expert and BC success rates."""
    success_steps = get_task(task_id).success_steps
    rows = []
    for noise in noises:
        demos = get_demos(task_id, n_demos, seed, cache_dir, noise=noise, max_attempts=max_attempts)
        m = demos.metadata
        for epochs in epochs_list:
            per_seed = [evaluate(train_bc(demos, epochs, s), task_id, episodes, seed) for s in bc_seeds]
            wins = [[g > success_steps for g in steps] for steps in per_seed]
            rows.append({"noise": noise.scale, "corr": noise.corr, "expert": m["expert_success_rate"],
                         "attempts": m["attempts"], "gen_s_per_ep": m["seconds_per_episode"], "epochs": epochs,
                         "bc": float(np.mean(wins)), "bc_per_seed": [int(sum(w)) for w in wins],
                         "bc_goal_steps": per_seed})
            print(_fmt(rows[-1], episodes), flush=True)
    return rows


def _fmt(r: dict, episodes: int) -> str:
    return (f"noise {r['noise']:.2f} corr {r['corr']:.2f} | expert {r['expert']:4.0%} ({r['attempts']} attempts, "
            f"{r['gen_s_per_ep']:.2f} s/ep) | BC {r['epochs']:3d} epochs: {r['bc']:4.0%} "
            f"(per BC seed {', '.join(f'{k}/{episodes}' for k in r['bc_per_seed'])})")


def _noise(spec: str, corr: float) -> ActionNoise:
    """'scale' or 'scale:corr'."""
    scale, _, c = spec.partition(":")
    return ActionNoise(float(scale), float(c) if c else corr) if float(scale) > 0 else NO_NOISE


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", required=True)
    parser.add_argument("--demos", type=int, default=25)
    parser.add_argument("--episodes", type=int, default=10, help="BC evaluation episodes")
    parser.add_argument("--noise", default="0,0.1", help="comma-separated scale[:corr] (0 = clean expert)")
    parser.add_argument("--corr", type=float, default=0.9, help="noise correlation where --noise gives none")
    parser.add_argument("--epochs", default="5,50", help="comma-separated BC epoch counts (5 = paper)")
    parser.add_argument("--bc-seeds", default="0", help="comma-separated BC (network init, batch order) seeds")
    parser.add_argument("--seed", type=int, default=0, help="demo set and evaluation seed")
    parser.add_argument("--max-attempts", type=int, default=None, help="generation attempts (default 4n+10)")
    parser.add_argument("--cache-dir", default=None, help=f"demo cache (default {default_cache_dir()})")
    args = parser.parse_args(argv)
    # batch-32 updates are overhead-bound: extra threads only contend (6x slower on 2 shared cores)
    torch.set_num_threads(1)
    noises = [_noise(s, args.corr) for s in args.noise.split(",")]
    print(f"{args.task}: {args.demos} demos, BC evaluated on {args.episodes} episodes (mean actions)")
    probe(args.task, args.demos, args.episodes, noises, [int(e) for e in args.epochs.split(",")],
          [int(s) for s in args.bc_seeds.split(",")], args.seed, args.cache_dir, args.max_attempts)


if __name__ == "__main__":
    main()
