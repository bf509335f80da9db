"""Measure an Adroit expert: success rate and seconds per episode.

    python -m rrl_bench.demos.experts.bench_adroit --task adroit/door --episodes 20

Episode i resets the env with seed `--seed + i` and builds the expert with the same seed.
Success follows the task: more than `task.success_steps` steps with info["success"].
"""
from __future__ import annotations

import argparse
import time

import rrl_bench
from rrl_bench.demos.experts.adroit import make_adroit_expert


def run_episode(env, expert, seed: int) -> tuple[bool, int]:
    env.reset(seed=seed)
    expert.reset(env)
    goal_steps = 0
    for _ in range(env.horizon):
        _, _, terminated, truncated, info = env.step(expert.act(env))
        goal_steps += bool(info["success"])
        if terminated or truncated:
            break
    return goal_steps > env.task.success_steps, goal_steps


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", required=True)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--verbose", action="store_true", help="one line per episode")
    args = parser.parse_args(argv)
    env = rrl_bench.make(args.task, pixels=False, reward="sparse")
    wins, start = 0, time.perf_counter()
    for i in range(args.episodes):
        seed = args.seed + i
        t0 = time.perf_counter()
        ok, steps = run_episode(env, make_adroit_expert(args.task, seed), seed)
        wins += ok
        if args.verbose:
            print(f"seed {seed}: {'success' if ok else 'fail'} ({steps} goal steps, {time.perf_counter() - t0:.2f} s)")
    per_ep = (time.perf_counter() - start) / max(args.episodes, 1)
    print(f"{args.task}: success {wins}/{args.episodes} = {wins / max(args.episodes, 1):.0%}, {per_ep:.2f} s/episode")


if __name__ == "__main__":
    main()
