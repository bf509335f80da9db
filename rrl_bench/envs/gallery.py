"""The distractor gallery: one PNG grid per task, rows = conditions, columns = samples.

Like the paper's Figure 12 (transposed): every row is one condition, every column one
episode seed, the same seeds in every row, so a column shows one initial state under
each condition. With `steps`, the columns are control steps of one episode instead (zero
actions), which is how the moving factors show their motion. Multi-camera tasks show their
cameras side by side in each cell.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rrl_bench.util import seeding

DEFAULT_CONDITIONS = ("clean", "light-position", "light-direction", "light-intensity", "light-color", "object-color",
                      "random-object", "camera-pose", "camera-fov", "texture", "all-visual", "moving-light",
                      "camera-jitter", "moving-object", "moving-background")
LABEL_WIDTH = 170
HEADER = 18
GAP = 2


def sample_seeds(seed: int, n: int) -> list[int]:
    return [seeding.episode_seed(seed, i, "gallery") for i in range(n)]


def render_rows(task_id: str, conditions, n: int = 4, size: int = 128, seed: int = 0, steps=None):
    """Frames[row][col] (n_cams, H, W, 3) and the sampled parameters of every cell; with
    `steps`, the columns are those control steps of the first seed's episode."""
    from rrl_bench.envs.factory import make

    seeds = sample_seeds(seed, 1 if steps else n)
    frames, params = [], []
    for cid in conditions:
        env = make(task_id, condition=cid, image_size=size)
        try:
            row, prow = [], []
            if steps:
                row, info = _episode_frames(env, seeds[0], steps)
                prow.append({"seed": seeds[0], "steps": list(steps), "params": info["condition_params"]})
            for s in ([] if steps else seeds):
                obs, info = env.reset(seed=s)
                row.append(obs["pixels"])
                prow.append({"seed": s, "params": info["condition_params"]})
            frames.append(row)
            params.append({"condition": env.condition.id, "cells": prow})
        finally:
            env.close()
    return frames, params, seeds


def _episode_frames(env, seed: int, steps) -> tuple[list, dict]:
    obs, info = env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape)
    row, t = [], 0
    for want in steps:
        while t < want:
            obs, *_ = env.step(zero)
            t += 1
        row.append(obs["pixels"])
    return row, info


def compose(frames, labels, headers) -> np.ndarray:
    """One uint8 image: a label column, a header row, and the cells."""
    from PIL import Image, ImageDraw

    cell = [np.concatenate(list(f), axis=1) for f in frames[0]]
    ch, cw = cell[0].shape[:2]
    rows, cols = len(frames), len(frames[0])
    width = LABEL_WIDTH + cols * (cw + GAP)
    height = HEADER + rows * (ch + GAP)
    canvas = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for c, text in enumerate(headers):
        draw.text((LABEL_WIDTH + c * (cw + GAP) + 4, 3), text, fill=(0, 0, 0))
    for r, (row, label) in enumerate(zip(frames, labels)):
        y = HEADER + r * (ch + GAP)
        draw.text((6, y + ch // 2 - 6), label, fill=(0, 0, 0))
        for c, f in enumerate(row):
            canvas.paste(Image.fromarray(np.concatenate(list(f), axis=1)), (LABEL_WIDTH + c * (cw + GAP), y))
    return np.asarray(canvas)


def preview(task_id: str, out_dir, conditions=DEFAULT_CONDITIONS, n: int = 4, size: int = 128,
            seed: int = 0, steps=None) -> tuple[Path, Path]:
    """Write `<out_dir>/<task>.png` (the grid) and `<task>.json` (each cell's parameters);
    with `steps` (ascending control steps), one episode per row, a column per step."""
    from PIL import Image

    from rrl_bench.perturb import get_condition

    conditions = [get_condition(c).id for c in conditions]  # fail before rendering anything
    if steps and (steps[0] < 0 or any(b <= a for a, b in zip(steps, steps[1:]))):
        raise ValueError(f"steps must ascend from 0, got {list(steps)}")
    frames, params, seeds = render_rows(task_id, conditions, n=n, size=size, seed=seed, steps=steps)
    image = compose(frames, conditions, [f"step {t}" for t in steps] if steps else [f"seed {s}" for s in seeds])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = task_id.replace("/", "_")
    stem += "_steps" if steps else ""
    png, meta = out / f"{stem}.png", out / f"{stem}.json"
    Image.fromarray(image).save(png)
    meta.write_text(json.dumps({"task": task_id, "seed": seed, "n": n, "size": size, "seeds": seeds,
                                "rows": params}, indent=1))
    return png, meta
