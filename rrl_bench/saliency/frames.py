"""The frames the maps are computed on: the evaluation seeds, a short zero-action rollout.

Every condition replays the same episodes: reset with the evaluation seeds (the ones every
method is scored on, rrl_bench.run.evaluate.eval_seeds), then zero actions (for Adroit the
middle of every actuator's range). Visual conditions never change physics, so frame k of
episode i shows the same robot and object state under every condition; only the lights,
colours and injected objects differ. Each frame comes with its segmentation masks.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.saliency.masks import Segmenter, object_geoms, robot_geoms
from rrl_bench.envs.factory import make
from rrl_bench.tasks.spec import TaskSpec


@dataclass
class Frames:
    """F frames of one condition, in (episode, step) order."""

    seeds: list[int]  # per frame
    steps: list[int]  # per frame
    pixels: np.ndarray  # (F, n_cams, H, W, 3) uint8
    masks: np.ndarray  # (F, n_cams, 3, H, W) bool: object, robot, either
    proprio: np.ndarray  # (F, P) float32
    params: list[dict]  # the condition's sampled parameters, per frame's episode


def collect(task: TaskSpec, condition: str, seeds: list[int], steps: tuple[int, ...], image_size: int,
            shadow_size: int) -> Frames:
    env = make(task.id, condition=condition, image_size=image_size, shadow_size=shadow_size)
    model = env.sim.model
    seg = Segmenter(model, image_size, object_geoms(model, task), robot_geoms(model))
    cameras = [model.camera(name).id for name in task.cameras]
    out = Frames([], [], [], [], [], [])
    try:
        zero = np.zeros(env.action_space.shape)
        for seed in seeds:
            obs, info = env.reset(seed=seed)
            for t in range(max(steps) + 1):
                if t > 0:
                    obs, *_ = env.step(zero)
                if t in steps:
                    masks = np.stack([seg.masks(env.sim.data, cam) for cam in cameras])
                    out.seeds.append(int(seed))
                    out.steps.append(t)
                    out.pixels.append(obs["pixels"])
                    out.masks.append(np.concatenate([masks, masks.any(axis=1, keepdims=True)], axis=1))
                    out.proprio.append(obs["proprio"])
                    out.params.append(info["condition_params"])
    finally:
        seg.close()
        env.close()
    return Frames(out.seeds, out.steps, np.stack(out.pixels), np.stack(out.masks), np.stack(out.proprio), out.params)
