"""TaskEnv: one Gymnasium env over any Simulator, with the task's camera rig.

Observation dict: `pixels` uint8 (n_cams, H, W, 3), `proprio` float32, `state` float64.
Each frame is rendered exactly once per step (or never, with pixels=False).
"""
from __future__ import annotations

import atexit
import time
import weakref

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from rrl_bench.util import seeding
from rrl_bench.tasks.condition import BARE, TaskCondition
from rrl_bench.tasks.spec import TaskSpec

DEFAULT_SHADOW_SIZE = 1024  # chosen by measurement: see README "Render quality"


# Renderers of envs nobody closed. At interpreter exit the GL library's module globals are
# torn down before garbage collection reaches a Renderer, whose __del__ then prints a
# traceback per renderer; closing them from an atexit hook exits quietly. The hook is
# registered after the first renderer exists: atexit runs last-registered first, and
# mujoco.egl registers eglTerminate when the first context is made.
_OPEN_RENDERERS: "weakref.WeakSet[mujoco.Renderer]" = weakref.WeakSet()


_hooked = False  # the atexit hook is registered


def _track(renderer: mujoco.Renderer) -> mujoco.Renderer:
    global _hooked
    if not _hooked:
        atexit.register(_close_open_renderers)
        _hooked = True
    _OPEN_RENDERERS.add(renderer)
    return renderer


def _close_open_renderers() -> None:
    for renderer in list(_OPEN_RENDERERS):
        renderer.close()

class TaskEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"]}

    # condition: any TaskCondition (perturb.Condition in practice, paired by rrl_bench.envs.make);
    # BARE, the default, is the task as built, for code below the perturbation layer.
    def __init__(self, task: TaskSpec, sim, condition: TaskCondition = BARE, *, image_size: int = 84,
                 pixels: bool = True, shadow_size: int = DEFAULT_SHADOW_SIZE, horizon: int | None = None):
        self.task, self.sim, self.condition = task, sim, condition
        self.active_condition = condition.attach(sim, task)
        self.image_size = int(image_size)
        self.use_pixels = bool(pixels)
        self.horizon = int(horizon or task.horizon)
        self.action_space = sim.action_space
        obs_spaces = {
            "proprio": spaces.Box(-np.inf, np.inf, (sim.proprio_dim,), np.float32),
            "state": spaces.Box(-np.inf, np.inf, (sim.state_dim,), np.float64),
        }
        self._renderer = None
        if self.use_pixels:
            obs_spaces["pixels"] = spaces.Box(0, 255, (len(task.cameras), image_size, image_size, 3), np.uint8)
            self._renderer = self._make_renderer(shadow_size)
            self._camera_ids = [sim.model.camera(name).id for name in task.cameras]
        # a family may hide geom groups the way its own renderer does (robosuite: collision geoms)
        self._scene_option = getattr(sim, "scene_option", None)
        self.observation_space = spaces.Dict(obs_spaces)
        self._t = 0
        self._next_seed = None
        self._sensor_rng = None
        self.episode_params: dict = {}
        self.renders = 0  # frames rendered since construction (the render-once check counts these)
        self.seconds = {"simulate": 0.0, "render": 0.0}  # cost counters for the compute report

    def _make_renderer(self, shadow_size: int) -> mujoco.Renderer:
        model = self.sim.model
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.image_size)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.image_size)
        if shadow_size > 0:
            model.vis.quality.shadowsize = int(shadow_size)  # read when the GL context is made
        renderer = mujoco.Renderer(model, self.image_size, self.image_size)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadow_size > 0
        return _track(renderer)

    # -- Gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:  # continue a reproducible stream from the last explicit seed
            seed = self._next_seed if self._next_seed is not None else int(self.np_random.integers(2**31 - 1))
        self._next_seed = seeding.episode_seed(seed, 1, "next-reset")
        self.sim.reset(int(seed))
        self.episode_params = self.active_condition.on_reset(seeding.rng(seed, "condition", self.condition.seed_key))
        mujoco.mj_forward(self.sim.model, self.sim.data)
        self._sensor_rng = seeding.rng(seed, "sensor", self.condition.seed_key)
        self._t = 0
        info = {"success": False, "seed": int(seed), "condition": self.condition.id,
                "condition_params": self.episode_params}
        return self._observe(), info

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        t0 = time.perf_counter()
        reward, success = self.sim.step(action)
        self.seconds["simulate"] += time.perf_counter() - t0
        self._t += 1
        self.active_condition.on_step(self._t)
        truncated = self._t >= self.horizon
        return self._observe(), reward, False, truncated, {"success": success}

    def render(self):
        return self.render_pixels()

    def close(self):
        if self._renderer is not None:
            _OPEN_RENDERERS.discard(self._renderer)
            self._renderer.close()
            self._renderer = None

    # -- observation ---------------------------------------------------------------------
    def render_pixels(self) -> np.ndarray:
        t0 = time.perf_counter()
        frames = np.empty((len(self._camera_ids), self.image_size, self.image_size, 3), np.uint8)
        for i, cam in enumerate(self._camera_ids):
            self._renderer.update_scene(self.sim.data, camera=cam, scene_option=self._scene_option)
            self._renderer.render(out=frames[i])
            self.renders += 1
        self.seconds["render"] += time.perf_counter() - t0
        return frames

    def _observe(self) -> dict:
        readings = self.sim.proprio()
        proprio = np.asarray(self.active_condition.on_proprio(readings, self._sensor_rng), dtype=np.float32)
        state = self.sim.state()
        corrupted = (proprio != readings) & (self.sim.state_proprio_index >= 0)
        if corrupted.any():  # a sensor condition: the state's copies of those joints read what proprio reads
            state[self.sim.state_proprio_index[corrupted]] = proprio[corrupted]
        obs = {"proprio": proprio, "state": state}
        if self.use_pixels:
            obs["pixels"] = self.render_pixels()
        return obs
