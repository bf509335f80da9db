"""Replay buffer that stores every frame once; frame stacks are indices into one frame ring.

A transition (s_t, a_t, r_t, s_t+1) with frame stack k keeps k frame numbers for s_t
and k for s_t+1; consecutive transitions share k-1 (+1) frames, so each env step adds
one frame, and an episode start adds its first frame once (repeats are detected). The
frame ring holds slightly more frames than transitions (room for the episode starts),
and every sample checks that the frames it reads have not been overwritten.

Items are uint8 images (C, H, W) for pixel methods -- randomly cropped at sample time,
one crop per sample for all frames of its stack, independently for s_t and s_t+1 (RAD)
-- or float32 feature vectors for SAC+RRL. Vector keys (proprio, state) are stored per
transition. SB3's SAC reads it through `add` / `sample`, like its own buffers.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples


def random_crop(x: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    """(B, C, H, W) -> (B, C, size, size); each sample gets its own offset, shared by its channels."""
    b, c, h, w = x.shape
    tops = rng.integers(0, h - size + 1, b)
    lefts = rng.integers(0, w - size + 1, b)
    out = np.empty((b, c, size, size), x.dtype)
    for i in range(b):
        out[i] = x[i, :, tops[i]:tops[i] + size, lefts[i]:lefts[i] + size]
    return out


class FrameReplayBuffer(BaseBuffer):
    def __init__(self, buffer_size: int, observation_space: spaces.Dict, action_space: spaces.Box,
                 device="auto", n_envs: int = 1, optimize_memory_usage: bool = False,
                 handle_timeout_termination: bool = True, *, stack_key: str | None = None, frame_stack: int = 3,
                 crop_size: int | None = None, min_episode_length: int = 1, seed: int = 0):
        super().__init__(buffer_size, observation_space, action_space, device=device, n_envs=n_envs)
        if optimize_memory_usage:
            raise ValueError("FrameReplayBuffer shares frames by construction; optimize_memory_usage does not apply")
        self.stack_key, self.k = stack_key, int(frame_stack)
        self.handle_timeout_termination = handle_timeout_termination
        self.vector_keys = tuple(key for key in observation_space.spaces if key != stack_key)
        n = buffer_size
        if stack_key is not None:
            space = observation_space[stack_key]
            if space.shape[0] % self.k:
                raise ValueError(f"{stack_key} has {space.shape[0]} rows, not a multiple of frame_stack {self.k}")
            self.item_shape = (space.shape[0] // self.k, *space.shape[1:])
            self.is_image = len(self.item_shape) == 3
            self.crop_size = crop_size if self.is_image else None
            # Each transition adds one frame; each episode start at most k more.
            starts = math.ceil(n / max(1, int(min_episode_length))) + n_envs + 1
            self.frame_capacity = n + self.k * starts
            self.frames = np.zeros((self.frame_capacity, *self.item_shape), space.dtype)  # pages commit on write
            self.obs_frames = np.zeros((n, self.k), np.int64)  # frame serial numbers, not slots
            self.next_frames = np.zeros((n, self.k), np.int64)
        self.frames_written = 0
        self.vectors = {key: np.zeros((n, *observation_space[key].shape), np.float32) for key in self.vector_keys}
        self.next_vectors = {key: np.zeros_like(v) for key, v in self.vectors.items()}
        self.actions = np.zeros((n, self.action_dim), np.float32)
        self.rewards = np.zeros(n, np.float32)
        self.dones = np.zeros(n, np.float32)  # true terminations only: time limits still bootstrap
        self._open: list[list[int] | None] = [None] * n_envs  # each env's current stack (frame serials)
        self.rng = np.random.default_rng(seed)

    # -- writing -------------------------------------------------------------------------
    def _push(self, item: np.ndarray) -> int:
        serial = self.frames_written
        self.frames[serial % self.frame_capacity] = item
        self.frames_written += 1
        return serial

    def _push_stack(self, stacked: np.ndarray) -> list[int]:
        """Store the distinct frames of a first observation; repeats reuse the previous frame."""
        items = stacked.reshape(self.k, *self.item_shape)
        serials = [self._push(items[0])]
        for j in range(1, self.k):
            same = np.array_equal(items[j], items[j - 1])
            serials.append(serials[-1] if same else self._push(items[j]))
        return serials

    def _newest(self, stacked: np.ndarray) -> np.ndarray:
        return stacked.reshape(self.k, *self.item_shape)[-1]

    def _append(self, obs_serials, next_serials, vec, next_vec, action, reward, done) -> None:
        p = self.pos
        if self.stack_key is not None:
            self.obs_frames[p], self.next_frames[p] = obs_serials, next_serials
        for key in self.vector_keys:
            self.vectors[key][p], self.next_vectors[key][p] = vec[key], next_vec[key]
        self.actions[p], self.rewards[p], self.dones[p] = action, reward, done
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full, self.pos = True, 0

    def add(self, obs: dict, next_obs: dict, action: np.ndarray, reward: np.ndarray, done: np.ndarray,
            infos: list[dict]) -> None:
        """SB3's call, one row per env; next_obs is the terminal observation where an episode ended."""
        action = np.asarray(action).reshape(self.n_envs, self.action_dim)
        for e in range(self.n_envs):
            cur = nxt = None
            if self.stack_key is not None:
                cur = self._open[e]
                if cur is None:
                    cur = self._push_stack(obs[self.stack_key][e])
                nxt = cur[1:] + [self._push(self._newest(next_obs[self.stack_key][e]))]
            timeout = self.handle_timeout_termination and infos[e].get("TimeLimit.truncated", False)
            self._append(cur, nxt, {k: obs[k][e] for k in self.vector_keys},
                         {k: next_obs[k][e] for k in self.vector_keys}, action[e], reward[e],
                         float(done[e]) * (1.0 - float(timeout)))
            self._open[e] = None if done[e] else nxt

    def end_episodes(self) -> None:
        """The next add() starts new episodes (after a resume, or when envs were reset outside SB3)."""
        self._open = [None] * self.n_envs

    def add_episode(self, items: np.ndarray, vectors: dict[str, np.ndarray], actions: np.ndarray,
                    rewards: np.ndarray, terminated: bool = False) -> int:
        """A whole recorded episode (demos): items (T+1, *item_shape), vectors (T+1, d), actions (T, A).

        Frames are stored once; stacks repeat the first frame at the start, exactly as a
        live episode's. Returns the number of transitions added.
        """
        T = len(actions)
        if self.stack_key is not None and len(items) != T + 1:
            raise ValueError(f"episode has {len(items)} frames for {T} actions; need T + 1")
        serials = [self._push(item) for item in items] if self.stack_key is not None else None
        for t in range(T):
            obs_s = nxt_s = None
            if serials is not None:
                obs_s = [serials[max(0, t - j)] for j in range(self.k - 1, -1, -1)]
                nxt_s = [serials[max(0, t + 1 - j)] for j in range(self.k - 1, -1, -1)]
            done = float(terminated and t == T - 1)
            self._append(obs_s, nxt_s, {k: vectors[k][t] for k in self.vector_keys},
                         {k: vectors[k][t + 1] for k in self.vector_keys}, actions[t], rewards[t], done)
        return T

    # -- reading -------------------------------------------------------------------------
    def size(self) -> int:
        return self.buffer_size if self.full else self.pos

    def gather(self, serials: np.ndarray) -> np.ndarray:
        """Frame serials (B, k) -> stacked items (B, k * item0, ...)."""
        oldest = self.frames_written - self.frame_capacity
        if serials.size and serials.min() < oldest:
            raise RuntimeError(f"frame {serials.min()} was overwritten (oldest kept: {oldest}); "
                               "episodes shorter than min_episode_length?")
        x = self.frames[serials % self.frame_capacity]
        return x.reshape(len(serials), self.k * self.item_shape[0], *self.item_shape[1:])

    def _stacks(self, serials: np.ndarray, crop: bool) -> np.ndarray:
        x = self.gather(serials)
        if crop and self.crop_size is not None:
            x = random_crop(x, self.crop_size, self.rng)
        return x

    def sample(self, batch_size: int, env=None) -> DictReplayBufferSamples:
        idx = self.rng.integers(0, self.size(), batch_size)
        obs = {k: self.to_torch(v[idx]) for k, v in self.vectors.items()}
        nxt = {k: self.to_torch(v[idx]) for k, v in self.next_vectors.items()}
        if self.stack_key is not None:
            # uint8 stays uint8 until the policy's preprocessing (4x less to move to a GPU)
            obs[self.stack_key] = torch.from_numpy(self._stacks(self.obs_frames[idx], True)).to(self.device)
            nxt[self.stack_key] = torch.from_numpy(self._stacks(self.next_frames[idx], True)).to(self.device)
        return DictReplayBufferSamples(
            observations=obs, actions=self.to_torch(self.actions[idx]), next_observations=nxt,
            dones=self.to_torch(self.dones[idx, None]), rewards=self.to_torch(self.rewards[idx, None]))

    def _get_samples(self, batch_inds, env=None):  # BaseBuffer's abstract hook; sample() is self-contained
        raise NotImplementedError

    def sample_pairs(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Two independent random crops of the same observation stacks, float in [0, 1] (CURL)."""
        if self.stack_key is None or not self.is_image:
            raise ValueError("contrastive pairs need image observations")
        stacks = self.gather(self.obs_frames[self.rng.integers(0, self.size(), batch_size)])
        a, p = (random_crop(stacks, self.crop_size, self.rng) for _ in range(2))
        return (torch.from_numpy(a).to(self.device).float().div_(255.0),
                torch.from_numpy(p).to(self.device).float().div_(255.0))

    # -- memory and persistence ----------------------------------------------------------
    @staticmethod
    def bytes_per_transition(item_shape: tuple[int, ...], dtype=np.uint8) -> int:
        """Frame bytes one stored transition costs (one frame; stacks are indices)."""
        return int(np.prod(item_shape)) * np.dtype(dtype).itemsize

    def nbytes(self) -> int:
        arrays = [self.actions, self.rewards, self.dones, *self.vectors.values(), *self.next_vectors.values()]
        if self.stack_key is not None:
            arrays += [self.frames, self.obs_frames, self.next_frames]
        return int(sum(a.nbytes for a in arrays))

    def save(self, path: str | os.PathLike) -> None:
        """Write the filled part to `path` (a new directory; the caller renames it into place)."""
        path = Path(path)
        path.mkdir(parents=True)
        n = self.size()
        arrays = {"actions": self.actions[:n], "rewards": self.rewards[:n], "dones": self.dones[:n]}
        for k in self.vector_keys:
            arrays[f"vec.{k}"], arrays[f"next.{k}"] = self.vectors[k][:n], self.next_vectors[k][:n]
        if self.stack_key is not None:
            arrays["obs_frames"], arrays["next_frames"] = self.obs_frames[:n], self.next_frames[:n]
            arrays["frames"] = self.frames[:min(self.frames_written, self.frame_capacity)]
        for name, arr in arrays.items():
            np.save(path / f"{name}.npy", arr)
        meta = {"pos": self.pos, "full": self.full, "frames_written": self.frames_written,
                "frame_capacity": self.frame_capacity if self.stack_key is not None else 0,
                "buffer_size": self.buffer_size, "rng": self.rng.bit_generator.state}
        (path / "meta.json").write_text(json.dumps(meta))

    def load(self, path: str | os.PathLike) -> None:
        path = Path(path)
        meta = json.loads((path / "meta.json").read_text())
        if meta["buffer_size"] != self.buffer_size or (
                self.stack_key is not None and meta["frame_capacity"] != self.frame_capacity):
            raise ValueError(f"{path}: buffer was saved with another capacity; cannot resume into this one")
        targets = {"actions": self.actions, "rewards": self.rewards, "dones": self.dones}
        for k in self.vector_keys:
            targets[f"vec.{k}"], targets[f"next.{k}"] = self.vectors[k], self.next_vectors[k]
        if self.stack_key is not None:
            targets.update(obs_frames=self.obs_frames, next_frames=self.next_frames, frames=self.frames)
        for name, dst in targets.items():
            src = np.load(path / f"{name}.npy", mmap_mode="r")
            dst[:len(src)] = src
        self.pos, self.full, self.frames_written = meta["pos"], meta["full"], meta["frames_written"]
        self.rng.bit_generator.state = meta["rng"]
        self.end_episodes()
