"""Evaluation: fixed seeds, deterministic actions, several envs stepped in lockstep.

Every method sees the same episode seeds (drawn from EVAL_BASE_SEED), so under a visual
condition two methods face exactly the same lights, colours and objects.
"""
from __future__ import annotations

import time

import numpy as np

from rrl_bench import seeding
from rrl_bench.profiles import EVAL_BASE_SEED, Profile
from rrl_bench.tasks import make
from rrl_bench.tasks.spec import TaskSpec


def eval_seeds(n_episodes: int) -> list[int]:
    return [seeding.episode_seed(EVAL_BASE_SEED, i, "eval") for i in range(n_episodes)]


def stack_obs(obs_list: list[dict]) -> dict[str, np.ndarray]:
    return {k: np.stack([o[k] for o in obs_list]) for k in obs_list[0]}


def episode_success(task: TaskSpec, goal_steps: int) -> bool:
    """The paper's rule: success if the goal flag held for more than `success_steps` steps."""
    return task.metric == "success" and goal_steps > (task.success_steps or 0)


def evaluate(agent, task: TaskSpec, condition: str, n_episodes: int, profile: Profile, *,
             max_envs: int = 4, progress=lambda done, total: None) -> dict:
    seeds = eval_seeds(n_episodes)
    n_envs = min(max_envs, n_episodes)
    envs = [make(task.id, condition, image_size=profile.image_size, pixels=agent.needs_pixels,
                 shadow_size=profile.shadow_size, horizon=profile.horizon(task.horizon)) for _ in range(n_envs)]
    episodes, t_act, t0 = [], 0.0, time.perf_counter()
    try:
        for start in range(0, n_episodes, n_envs):
            batch = seeds[start:start + n_envs]
            active = envs[:len(batch)]
            resets = [env.reset(seed=s) for env, s in zip(active, batch)]
            obs = [o for o, _ in resets]
            returns, goals, length = np.zeros(len(batch)), np.zeros(len(batch), int), 0
            if hasattr(agent, "reset"):  # per-episode agent state (frame stacks, random streams)
                agent.reset(batch)
            done = False
            while not done:
                t1 = time.perf_counter()
                actions = agent.act(stack_obs(obs))
                t_act += time.perf_counter() - t1
                obs = []
                for i, env in enumerate(active):
                    o, r, terminated, truncated, info = env.step(actions[i])
                    obs.append(o)
                    returns[i] += r
                    goals[i] += bool(info["success"])
                    done = terminated or truncated  # same horizon for every env: they end together
                length += 1
            for i, (seed, (_, info)) in enumerate(zip(batch, resets)):
                episodes.append({"seed": seed, "return": float(returns[i]), "goal_steps": int(goals[i]),
                                 "success": episode_success(task, int(goals[i])), "length": length,
                                 "condition_params": info["condition_params"]})
            progress(len(episodes), n_episodes)
    finally:
        seconds = {"simulate": sum(e.seconds["simulate"] for e in envs),
                   "render": sum(e.seconds["render"] for e in envs), "act": t_act}
        for env in envs:
            env.close()
    return {
        "condition": condition, "n_episodes": n_episodes, "metric": task.metric,
        "success_rate": 100.0 * float(np.mean([e["success"] for e in episodes])),
        "mean_return": float(np.mean([e["return"] for e in episodes])),
        "episodes": episodes,
        "seconds": {**seconds, "total": time.perf_counter() - t0},
    }


def score(summary: dict) -> float:
    """The headline number: success % for success tasks, mean return for DMC."""
    return summary["success_rate"] if summary["metric"] == "success" else summary["mean_return"]
