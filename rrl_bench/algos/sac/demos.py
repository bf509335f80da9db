"""FERM's demonstration pre-fill: recorded demo episodes, seen through the policy's own view.

Pixel methods replay each demo's recorded simulator states to frames (rrl_bench.demos
render_demos: the run's training condition, image size and shadows), resize them as
live frames are resized, and store every transition (s_t, a_t, r_t, s_t+1) in the
ordinary replay buffer -- FERM samples demos and own experience from one buffer.
Episodes are cut at the run's horizon, as live episodes are.
"""
from __future__ import annotations

import time

import numpy as np

from rrl_bench.algos.sac.buffer import FrameReplayBuffer
from rrl_bench.algos.sac.obs import ObservationView, resize_frames
from rrl_bench.demos.generate import DEMO_SEED

_FIELDS = {"proprio": "proprio", "state": "states"}


def episode_items(view: ObservationView, frames: np.ndarray | None) -> np.ndarray | None:
    """Stack items for an episode's frames (T+1, n_cams, H, W, 3), exactly as the live view makes them."""
    if view.stack_key is None:
        return None
    if view.stack_key == "pixels":
        return resize_frames(frames, view.frame_size)
    return view.encoder.encode(frames).reshape(len(frames), -1).astype(np.float32, copy=False)


def prefill(buffer: FrameReplayBuffer, view: ObservationView, demos, horizon: int, render_kwargs: dict,
            seconds: dict | None = None) -> dict:
    """Put every transition of `demos` (up to `horizon` steps per episode) into `buffer`.

    render_kwargs go to render_demos (condition, image_size, shadow_size). Returns counts.
    seconds, if given, gets the render and encode time added (for the run's cost columns).
    """
    seconds = seconds if seconds is not None else {}
    episodes = list(demos.episodes)
    lengths = [min(ep.length, horizon) for ep in episodes]
    frames_of = {}
    if view.stack_key is not None:
        from rrl_bench.demos.replay import render_demos

        t0 = time.perf_counter()
        parts: dict[int, list[np.ndarray]] = {i: [] for i in range(len(episodes))}
        for batch in render_demos(demos, **render_kwargs, episodes=list(range(len(episodes))), verify_state=False,
                                  max_steps=horizon):
            stop = min(batch.stop, lengths[batch.episode] + 1)
            if batch.start < stop:
                parts[batch.episode].append(batch.frames[:stop - batch.start])
        frames_of = {i: np.concatenate(p) for i, p in parts.items()}
        seconds["render"] = seconds.get("render", 0.0) + time.perf_counter() - t0
    added = 0
    for i, (ep, T) in enumerate(zip(episodes, lengths)):
        t0 = time.perf_counter()
        items = episode_items(view, frames_of.get(i))
        seconds["encode"] = seconds.get("encode", 0.0) + time.perf_counter() - t0
        vectors = {k: getattr(ep, _FIELDS[k])[:T + 1] for k in view.vector_keys}
        # Demo episodes end at the horizon like live ones (a time limit: bootstrapped, not terminal).
        added += buffer.add_episode(items, vectors, ep.actions[:T], ep.rewards[:T], terminated=False)
    return {"episodes": len(episodes), "transitions": added}


def load_demos(ctx, n: int):
    """The task's demo set (generated and cached beside the run store on first use)."""
    from rrl_bench.demos import get_demos

    return get_demos(ctx.task.id, n, seed=DEMO_SEED, cache_dir=ctx.store.demos_dir, source=ctx.method.demo_set)
