"""`rrl-bench bench sampler`: naive loop vs lockstep sampler vs the encoder alone.

(a) naive: one env; each step renders, encodes its frame(s) one image per call, acts
(the shape of the original RRL code). (b) the lockstep sampler with N envs: one batched
encode per step. (c) the encoder alone on a batch of the same size (its limit), and
(r) rendering alone on the same envs. Same render quality everywhere; medians of repeats.
"""
from __future__ import annotations

import json
import statistics
import time

import click
import numpy as np
import torch

from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.dapg.observations import ObservationPipeline
from rrl_bench.algos.features import build_feature_encoder
from rrl_bench.algos.dapg.sampler import LockstepSampler
from rrl_bench.methods import MethodSpec
from rrl_bench.tasks import get_task, make


def _median_rate(fn, work: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        rates.append(work / (time.perf_counter() - t0))
    return statistics.median(rates)


def run_bench(task_id: str, encoder: str, weights: str, n_envs: int, workers: int, image_size: int,
              shadow_size: int, steps: int, repeats: int, device: str) -> dict:
    task = get_task(task_id)
    cams = len(task.cameras)
    enc = build_feature_encoder(encoder, weights, image_size, device)
    method = MethodSpec("bench", "", "dapg", ("features", "proprio"), encoder=encoder)
    pipeline = ObservationPipeline(method, enc)
    kwargs = dict(task_id=task_id, image_size=image_size, shadow_size=shadow_size, horizon=steps)
    env = make(**kwargs)
    obs, _ = env.reset(seed=0)
    obs_dim = enc.feature_dim * cams + obs["proprio"].shape[0]
    policy = GaussianMLP(obs_dim, env.action_space.shape[0], (256, 256))
    rng = np.random.default_rng(0)

    def naive():
        o, _ = env.reset(seed=0)
        for _ in range(steps):
            feats = [enc.encode(o["pixels"][c][None]) for c in range(cams)]  # one image per call
            x = np.concatenate([*feats, o["proprio"][None]], axis=1)
            o, *_ = env.step(policy.act(x, rng)[0])

    naive_rate = _median_rate(naive, steps, repeats)
    frames = np.stack([env.render_pixels() for _ in range(n_envs)]).reshape(-1, image_size, image_size, 3)
    encoder_rate = _median_rate(lambda: enc.encode(frames), len(frames), repeats) / cams  # samples/s
    render_rate = _median_rate(lambda: [env.render_pixels() for _ in range(n_envs)], n_envs, repeats)
    env.close()

    sampler = LockstepSampler(kwargs, n_envs, workers)
    explore = lambda x, rngs, n: policy.act(x[:n], rng)  # noqa: E731
    sampler.sample(n_envs, explore, pipeline, 0, 0)  # warm-up (worker start-up, first contexts)
    batched_rate = _median_rate(lambda: sampler.sample(n_envs, explore, pipeline, 0, 1), n_envs * steps, repeats)
    sampler.close()

    # Stage limits: render and encode share the CPU cores here (on a GPU they overlap: min).
    shared = 1.0 / (1.0 / encoder_rate + 1.0 / render_rate)
    overlapped = min(encoder_rate, render_rate)
    limit = shared if device == "cpu" else overlapped
    return {
        "task": task_id, "encoder": encoder, "weights": enc.weights_id.get("weights"), "device": device,
        "envs": n_envs, "workers": workers, "image_size": image_size, "shadow_size": shadow_size,
        "threads": torch.get_num_threads(), "samples_per_s": {
            "naive": naive_rate, "batched": batched_rate, "encoder_limit": encoder_rate, "render_limit": render_rate},
        "batched_over_naive": batched_rate / naive_rate, "stage_limit": limit,
        "batched_over_stage_limit": batched_rate / limit,
        "bound_by": "encode" if encoder_rate < render_rate else "render",
    }


@click.command("sampler")
@click.option("--task", "task_id", default="adroit/door", show_default=True)
@click.option("--encoder", default="resnet34", show_default=True)
@click.option("--encoder-weights", "weights", default="random", show_default=True, help="imagenet | random | PATH")
@click.option("--envs", "n_envs", default=8, show_default=True)
@click.option("--workers", default=0, show_default=True, help="sampler worker processes (0: in-process)")
@click.option("--image-size", default=256, show_default=True)
@click.option("--shadow-size", default=0, show_default=True)
@click.option("--steps", default=10, show_default=True, help="steps per env per repeat")
@click.option("--repeats", default=3, show_default=True)
@click.option("--device", default="cpu", show_default=True)
@click.option("--json", "as_json", is_flag=True)
def command(task_id, encoder, weights, n_envs, workers, image_size, shadow_size, steps, repeats, device, as_json):
    """Samples/s of the naive loop, the batched sampler and the encoder alone, as ratios."""
    res = run_bench(task_id, encoder, weights, n_envs, workers, image_size, shadow_size, steps, repeats, device)
    if as_json:
        click.echo(json.dumps(res, indent=2))
        return
    r = res["samples_per_s"]
    click.echo(f"{task_id}  {encoder} ({res['weights']})  {n_envs} envs  {image_size}px  {device}")
    for name in ("naive", "batched", "encoder_limit", "render_limit"):
        click.echo(f"  {name:<14}{r[name]:>9.2f} samples/s")
    click.echo(f"  batched / naive        {res['batched_over_naive']:.2f}x")
    click.echo(f"  batched / stage limit  {100 * res['batched_over_stage_limit']:.0f}%  (bound by {res['bound_by']})")
