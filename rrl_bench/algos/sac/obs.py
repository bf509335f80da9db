"""What the SAC-family networks see, built the same way in training and in evaluation.

ObservationView turns TaskEnv observations (each key stacked over envs) into the
method's observation dict:
  pixels   -> "pixels": uint8 (k * n_cams * 3, S, S), the last k frames of every camera,
              resized to the stored frame size S, channels first
  features -> "features": float32 (k * n_cams * D,), frozen-encoder features of the last
              k frames (each frame encoded once, all envs and cameras in one call)
  proprio, state -> float32 vectors, not stacked
A new episode starts with its first frame repeated k times (as RAD's frame stack).

SacTrainEnv is the gymnasium env SB3 collects from: one TaskEnv seen through a view,
with reset seeds drawn from the run's own stream (episode i of a run always gets the
same seed, also after a resume) and per-episode return and goal counts for the curve.
"""
from __future__ import annotations

import copy
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from rrl_bench.util import seeding

STACK_KEYS = ("pixels", "features")
VECTOR_KEYS = ("proprio", "state")


def resize_frames(pixels: np.ndarray, size: int) -> np.ndarray:
    """uint8 (n, n_cams, H, W, 3) -> uint8 (n, n_cams * 3, size, size), antialiased."""
    n, cams, h, w, _ = pixels.shape
    x = torch.from_numpy(np.ascontiguousarray(pixels)).reshape(n * cams, h, w, 3).permute(0, 3, 1, 2)
    if (h, w) != (size, size):
        x = F.interpolate(x.float(), size=(size, size), mode="bilinear", align_corners=False, antialias=True)
        x = x.round_().clamp_(0, 255).to(torch.uint8)
    return x.reshape(n, cams * 3, size, size).numpy()


class ObservationView:
    def __init__(self, keys: tuple[str, ...], raw_space: spaces.Dict, frame_stack: int = 3,
                 frame_size: int | None = None, encoder=None):
        unknown = [k for k in keys if k not in STACK_KEYS + VECTOR_KEYS]
        if unknown:
            raise ValueError(f"unknown observation keys {unknown}; allowed: {STACK_KEYS + VECTOR_KEYS}")
        stacked = [k for k in keys if k in STACK_KEYS]
        if len(stacked) > 1:
            raise ValueError(f"at most one of {STACK_KEYS} per method, got {stacked}")
        self.stack_key = stacked[0] if stacked else None
        if (self.stack_key == "features") != (encoder is not None):
            raise ValueError("'features' observations need a frozen encoder, and only they do")
        if self.stack_key == "pixels" and not frame_size:
            raise ValueError("'pixels' observations need a frame_size")
        self.vector_keys = tuple(k for k in keys if k in VECTOR_KEYS)
        self.frame_stack, self.frame_size, self.encoder = int(frame_stack), frame_size, encoder
        self.needs_pixels = self.stack_key is not None
        shapes = {}
        if self.stack_key == "pixels":
            n_cams = raw_space["pixels"].shape[0]
            self.item_shape = (n_cams * 3, frame_size, frame_size)
            shapes["pixels"] = spaces.Box(0, 255, (self.frame_stack * n_cams * 3, frame_size, frame_size), np.uint8)
        elif self.stack_key == "features":
            n_cams = raw_space["pixels"].shape[0]
            self.item_shape = (n_cams * encoder.feature_dim,)
            shapes["features"] = spaces.Box(-np.inf, np.inf, (self.frame_stack * self.item_shape[0],), np.float32)
        for k in self.vector_keys:
            shapes[k] = spaces.Box(-np.inf, np.inf, raw_space[k].shape, np.float32)
        self.space = spaces.Dict(shapes)
        self.seconds = {"encode": 0.0}
        self._stack: np.ndarray | None = None  # (n, k, *item_shape)

    def reset(self) -> None:
        """Forget the frame stacks: the next observe() starts new episodes."""
        self._stack = None

    def fork(self) -> "ObservationView":
        """A view with its own (empty) frame stacks, sharing the encoder and the timers."""
        other = copy.copy(self)
        other._stack = None
        return other

    def prepare(self, raw: dict[str, np.ndarray]) -> np.ndarray:
        """One stack item per env: resized frames or frozen features, (n, *item_shape)."""
        t0 = time.perf_counter()
        if self.stack_key == "pixels":
            item = resize_frames(raw["pixels"], self.frame_size)
        else:
            pixels = raw["pixels"]
            item = self.encoder.encode(pixels).reshape(len(pixels), -1).astype(np.float32, copy=False)
        self.seconds["encode"] += time.perf_counter() - t0
        return item

    def observe(self, raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = {}
        if self.stack_key is not None:
            item = self.prepare(raw)
            if self._stack is None or len(self._stack) != len(item):
                self._stack = np.repeat(item[:, None], self.frame_stack, axis=1)
            else:
                self._stack = np.concatenate([self._stack[:, 1:], item[:, None]], axis=1)
            n = len(item)
            out[self.stack_key] = self._stack.reshape(n, self.frame_stack * self.item_shape[0], *self.item_shape[1:])
        for k in self.vector_keys:
            out[k] = np.asarray(raw[k], dtype=np.float32)
        return out


class SacTrainEnv(gym.Env):
    """One TaskEnv through an ObservationView, as a gymnasium env for SB3."""

    metadata = {"render_modes": []}

    def __init__(self, task_env, view: ObservationView, run_seed: int, episode: int = 0):
        self.task_env, self.view, self.run_seed = task_env, view, int(run_seed)
        self.episode = int(episode)  # index of the next episode in this run's seed stream
        self.observation_space = view.space
        self.action_space = task_env.action_space
        self.finished: list[dict] = []  # episodes ended since the caller last drained this
        self._ret, self._goals, self._len = 0.0, 0, 0

    def _single(self, raw: dict) -> dict:
        return {k: v[0] for k, v in self.view.observe({k: v[None] for k, v in raw.items()}).items()}

    def reset(self, *, seed=None, options=None):
        # SB3 passes its own seeds; the run's stream decides instead, so a resume continues it.
        episode_seed = seeding.episode_seed(self.run_seed, self.episode, "sac-train")
        self.episode += 1
        raw, info = self.task_env.reset(seed=episode_seed)
        self.view.reset()
        self._ret, self._goals, self._len = 0.0, 0, 0
        return self._single(raw), info

    def step(self, action):
        raw, reward, terminated, truncated, info = self.task_env.step(action)
        self._ret += float(reward)
        self._goals += bool(info["success"])
        self._len += 1
        if terminated or truncated:
            self.finished.append({"return": self._ret, "goal_steps": self._goals, "length": self._len})
        return self._single(raw), float(reward), bool(terminated), bool(truncated), info

    @property
    def seconds(self) -> dict:
        return {**self.task_env.seconds, **self.view.seconds}

    def close(self):
        self.task_env.close()
