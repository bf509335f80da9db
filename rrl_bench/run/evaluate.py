"""Evaluation: fixed seeds, deterministic actions, several envs stepped in lockstep.

Every method sees the same episode seeds (drawn from EVAL_BASE_SEED), so under a visual
condition two methods face exactly the same lights, colours and objects.
"""
from __future__ import annotations

import time

import numpy as np

from rrl_bench.core.conditions import eval_seeds as _eval_seeds
from rrl_bench.core.context import env_kwargs
from rrl_bench.envs.lockstep import Layout, choose_layout, pool_for, run_chunks
from rrl_bench.core.profiles import Profile
from rrl_bench.tasks.spec import TaskSpec, episode_success


def eval_seeds(n_episodes: int) -> list[int]:
    return _eval_seeds(n_episodes)  # one definition: condition keys hash these seeds


def stack_obs(obs_list: list[dict]) -> dict[str, np.ndarray]:
    return {k: np.stack([o[k] for o in obs_list]) for k in obs_list[0]}


def evaluate(agent, task: TaskSpec, condition: str, n_episodes: int, profile: Profile, *,
             max_envs: int = 4, progress=lambda done, total: None, layout: Layout | None = None,
             cores: int | None = None, sampler: str | None = None) -> dict:
    """Mean-action episodes from the fixed eval seeds, `max_envs` in lockstep.

    layout: where envs live (envs.lockstep). Without one: for pixel agents the run's sampler
    override, else the default for `cores` (the run's share; None: every core); the simple
    layout in the driver for state agents.

    Agents with per-episode state (the SAC family's frame stacks) give each batch of episodes
    its own act function through `agent.episodes(seeds)`, so batches may interleave; for the
    others `agent.act` depends on its input alone.
    """
    seeds = eval_seeds(n_episodes)
    n_envs = min(max_envs, n_episodes)
    if layout is None:
        layout = choose_layout(pixels=agent.needs_pixels, frames=n_episodes * profile.horizon(task.horizon),
                               chunks=-(-n_episodes // n_envs), cores=cores, override=sampler)
        if not agent.needs_pixels:
            layout = Layout("simple", 0, None, "default")
    make_kwargs = env_kwargs(task, profile, condition, agent.needs_pixels)  # the task's default reward
    finished, t_act, t0 = [0], [0.0], time.perf_counter()

    def chunk(batch: list[int]):
        resets = yield ("reset", batch)
        obs = [o for o, _ in resets]
        returns, goals, length = np.zeros(len(batch)), np.zeros(len(batch), int), 0
        act = agent.episodes(batch) if hasattr(agent, "episodes") else agent.act
        done = False
        while not done:
            t1 = time.perf_counter()
            actions = act(stack_obs(obs))
            t_act[0] += time.perf_counter() - t1
            results = yield ("step", actions[:len(batch)])
            obs = []
            for i, (o, r, terminated, truncated, success) in enumerate(results):
                obs.append(o)
                returns[i] += r
                goals[i] += bool(success)
                done = terminated or truncated  # same horizon for every env: they end together
            length += 1
        out = [{"seed": seed, "return": float(returns[i]), "goal_steps": int(goals[i]),
                "success": episode_success(task, int(goals[i])), "length": length,
                "condition_params": info["condition_params"]} for i, (seed, (_, info)) in enumerate(zip(batch, resets))]
        finished[0] += len(out)
        progress(finished[0], n_episodes)
        return out

    pool = pool_for(layout, make_kwargs, n_envs)
    try:
        parts = run_chunks(pool, (chunk(seeds[s:s + n_envs]) for s in range(0, n_episodes, n_envs)))
        episodes = [e for part in parts for e in part]  # in seed order, whatever the layout
    finally:
        env_seconds = pool.seconds() if not pool.closed else []
        seconds = {"simulate": sum(e["simulate"] for e in env_seconds),
                   "render": sum(e["render"] for e in env_seconds), "act": t_act[0]}
        pool.close()
    return {
        "condition": condition, "n_episodes": n_episodes, "metric": task.metric,
        "success_rate": 100.0 * float(np.mean([e["success"] for e in episodes])),
        "mean_return": float(np.mean([e["return"] for e in episodes])),
        "episodes": episodes,
        "seconds": {**seconds, "total": time.perf_counter() - t0},
        "sampler": layout.describe(n_envs),
    }


def score(summary: dict) -> float:
    """The headline number: success % for success tasks, mean return for DMC."""
    return summary["success_rate"] if summary["metric"] == "success" else summary["mean_return"]
