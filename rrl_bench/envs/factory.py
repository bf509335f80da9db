"""A task under an evaluation condition: the environment every run, demo replay and benchmark steps.

The task layer knows scenes and simulators; the perturbation layer knows conditions. This is
where the two meet, so neither imports the other's registry.
"""
from __future__ import annotations

from rrl_bench.perturb import get_condition
from rrl_bench.tasks import REWARDS, make_simulator
from rrl_bench.tasks.env import DEFAULT_SHADOW_SIZE, TaskEnv
from rrl_bench.tasks.registry import get_task


def make(task_id: str, condition: str = "clean", seed: int | None = None, *, image_size: int = 84,
         pixels: bool = True, reward: str = "sparse", shadow_size: int = DEFAULT_SHADOW_SIZE,
         horizon: int | None = None) -> TaskEnv:
    """Build task `task_id` under evaluation `condition`.

    reward: "sparse" (default, as the paper) or "dense" (Adroit dense with the palm-distance
    sign corrected; robosuite's shaped reward; Meta-World and DMC have one reward and ignore this).
    shadow_size: shadow map size in pixels; 0 turns shadows off.
    horizon: override the task's episode length (small profiles).
    seed: if given, the env is reset with it once so that `env.reset()` continues the stream.
    """
    task = get_task(task_id)
    if reward not in REWARDS:
        raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
    cond = get_condition(condition)
    sim = make_simulator(task, [lambda spec: cond.edit_spec(spec, task)], reward, horizon)
    env = TaskEnv(task, sim, cond, image_size=image_size, pixels=pixels, shadow_size=shadow_size, horizon=horizon)
    if seed is not None:
        env.reset(seed=seed)
    return env
