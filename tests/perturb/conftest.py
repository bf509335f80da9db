"""Shared helpers for the perturbation tests: small images, low shadow resolution."""
from __future__ import annotations

import numpy as np
import pytest

import rrl_bench  # noqa: F401  (headless GL before mujoco)
from rrl_bench.tasks import TASKS
from rrl_bench.envs.factory import make

SIZE = 32
SHADOW = 256
VISUAL = ("light-position", "light-direction", "light-intensity", "light-color", "object-color", "random-object",
          "camera-pose", "camera-fov", "texture", "moving-light", "camera-jitter", "moving-object", "moving-background")


def build(task_id: str, condition: str = "clean", size: int = SIZE, **kw):
    return make(task_id, condition=condition, image_size=size, shadow_size=SHADOW, **kw)


class Switch:
    """One env, many conditions: every condition compiles the same model (the rig), so
    conditions can be attached to one simulator up front (each records the pristine scene)
    and swapped between episodes; the swap restores the scene the last one changed."""

    def __init__(self, env, condition_ids):
        from rrl_bench.perturb import get_condition

        self.env, self._get = env, get_condition
        self.bound = {env.condition.id: (env.condition, env.active_condition)}
        for cid in condition_ids:
            cond = get_condition(cid)
            self.bound.setdefault(cond.id, (cond, cond.attach(env.sim, env.task)))

    def use(self, cid: str):
        scene = getattr(self.env.active_condition, "scene", None)
        if scene is not None:
            scene.restore()
        self.env.condition, self.env.active_condition = self.bound[self._get(cid).id]
        return self.env


def actions(env, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    return rng.uniform(low, high, size=(n, env.action_space.shape[0]))


def rollout(env, seed: int, acts) -> dict:
    obs, info = env.reset(seed=seed)
    out = {k: [v] for k, v in obs.items()}
    out["ncon"] = [env.sim.data.ncon]
    for a in acts:
        obs, *_ = env.step(a)
        for k, v in obs.items():
            out[k].append(v)
        out["ncon"].append(env.sim.data.ncon)
    res = {k: np.array(v) for k, v in out.items()}
    res["params"] = info["condition_params"]
    return res


@pytest.fixture(params=sorted(TASKS))
def task_id(request):
    return request.param
