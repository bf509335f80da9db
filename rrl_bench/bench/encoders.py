"""`rrl-bench bench encoders`: images/s per encoder and batch size, and the gain from batching.

Each timed call is the whole path a sampler pays for: uint8 frames at the encoder's
render size -> preprocessing -> forward -> float32 features on the host. Batch sizes
are interleaved within each repeat (so load from other processes hits all alike) and
the median time per batch size is reported; "x vs 1" is batched throughput over
one-image-at-a-time throughput measured in the same command. On a shared CPU the
machine's load average is printed too, with images per CPU-second of this process,
which other processes disturb less than wall time.
"""
from __future__ import annotations

import json
import os
import platform
import statistics
import time

import click
import numpy as np
import torch
from tqdm.auto import tqdm

from rrl_bench.encoders.errors import EncoderError
from rrl_bench.encoders.frozen import PRECISIONS, build_encoder, check_weights_available
from rrl_bench.encoders.registry import IMAGENET_ENCODERS
from rrl_bench.util.progress import bar_disabled


def parse_batches(text: str) -> list[int]:
    try:
        sizes = sorted({int(s) for s in text.split(",") if s.strip()})
    except ValueError:
        raise click.BadParameter(f"--batch takes comma-separated positive integers, got {text!r}") from None
    if not sizes or sizes[0] < 1:
        raise click.BadParameter(f"--batch takes comma-separated positive integers, got {text!r}")
    return sorted({1, *sizes})  # batch 1 is the one-at-a-time baseline


def parse_sizes(text: str | None) -> list[int | None]:
    """--input-size: comma-separated sides >= 16, in the order given; None: each encoder's own."""
    if text is None:
        return [None]
    try:
        sizes = list(dict.fromkeys(int(s) for s in text.split(",") if s.strip()))
    except ValueError:
        sizes = []
    if not sizes or min(sizes) < 16:
        raise click.BadParameter(f"--input-size takes comma-separated integers >= 16, got {text!r}")
    return sizes


def bench_encoder(enc, batches: list[int], repeats: int, frame_size: int, seed: int = 0) -> list[dict]:
    frames = np.random.default_rng(seed).integers(0, 256, (max(batches), frame_size, frame_size, 3), np.uint8)
    for b in batches:  # warm-up: kernel selection and allocator
        enc.encode(frames[:b])
    times = {b: [] for b in batches}
    cpu = {b: [] for b in batches}
    for _ in range(repeats):
        for b in batches:
            start, start_cpu = time.perf_counter(), time.process_time()
            enc.encode(frames[:b])
            times[b].append(time.perf_counter() - start)
            cpu[b].append(time.process_time() - start_cpu)
    one = 1 / statistics.median(times[1])
    rows = []
    for b in batches:
        median = statistics.median(times[b])
        # CPU seconds of this process (all threads): less sensitive than wall time to other load.
        rows.append({"batch": b, "median_s": median, "images_per_s": b / median, "x_vs_1": b / median / one,
                     "cpu_s": statistics.median(cpu[b]), "images_per_cpu_s": b / statistics.median(cpu[b])})
    return rows


def machine(device: str) -> dict:
    info = {"torch": torch.__version__, "threads": torch.get_num_threads(), "cpu": platform.processor() or
            platform.machine(), "device": device}
    if device == "cuda":
        info["gpu"] = torch.cuda.get_device_name(0)
    if hasattr(os, "getloadavg"):  # other processes on the machine skew CPU timings: say how busy it was
        info["load_1min"] = round(os.getloadavg()[0], 2)
    return info


@click.command("encoders")
@click.option("--encoder", "encoders", multiple=True,
              help="Encoder id, plug-in name or module:function (repeatable). Default: every built-in ImageNet "
                   "encoder (the five torchvision backbones and efficientnet_lite0).")
@click.option("--encoder-weights", default="imagenet", show_default=True,
              help="imagenet | random | PATH, or per encoder: resnet34=random,...")
@click.option("--offline", is_flag=True, envvar="RRL_BENCH_OFFLINE",
              help="never download torchvision ImageNet weights (also RRL_BENCH_OFFLINE=1)")
@click.option("--device", type=click.Choice(["cpu", "cuda"]), default="cpu", show_default=True)
@click.option("--batch", "batch_text", default="1,8,32", show_default=True, help="Comma-separated batch sizes.")
@click.option("--repeats", type=click.IntRange(1), default=5, show_default=True, help="Timed calls per batch size.")
@click.option("--input-size", "size_text", default=None,
              help="Network input side(s), comma-separated, e.g. 112,224 (default: the encoder's, 224 for the "
                   "ImageNet encoders); frames keep the 224/256 crop. The VAE always runs at 64.")
@click.option("--precision", type=click.Choice(list(PRECISIONS)), default="fp32", show_default=True)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed for random weights.")
@click.option("--threads", type=click.IntRange(1), default=None, help="torch CPU threads (default: torch's choice).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON document instead of a table.")
def command(encoders, encoder_weights, offline, device, batch_text, repeats, size_text, precision, seed, threads,
            as_json):
    """Throughput of the frozen encoders (images/s) and the batched / one-at-a-time ratio."""
    if threads:
        torch.set_num_threads(threads)
    batches = parse_batches(batch_text)
    sizes = parse_sizes(size_text)
    names = list(dict.fromkeys(encoders)) or list(IMAGENET_ENCODERS)
    try:  # every name and weights file is checked (torchvision files fetched) before any timing starts
        for name in names:
            check_weights_available(name, encoder_weights, download=not offline)
    except EncoderError as exc:
        raise click.ClickException(str(exc)) from None
    # the VAE is 64 px by construction: timed once, at its own size
    jobs = [(name, size) for name in names for size in ([None] if name == "vae" else sizes)]
    results = []
    for name, size_arg in tqdm(jobs, desc="bench encoders", unit="encoder", disable=bar_disabled(not as_json)):
        try:
            enc = build_encoder(name, encoder_weights, device, seed, precision, size_arg)
        except EncoderError as exc:
            raise click.ClickException(str(exc)) from None
        size = enc.spec.frame_size if size_arg is None else round(enc.input_size / enc.spec.crop_fraction)
        for row in bench_encoder(enc, batches, repeats, size, seed):
            results.append({"encoder": name, "weights": enc.weights_id["weights"],
                            "sha256": enc.weights_id["sha256"][:12], "input_size": enc.input_size,
                            "frame_size": size, "precision": precision,
                            "gflops_per_image": None if enc.flops_per_image is None else enc.flops_per_image / 1e9,
                            **row})
        del enc
    info = {**machine(device), "repeats": repeats}  # load measured after the timings
    if as_json:
        click.echo(json.dumps({"machine": info, "results": results}, indent=2))
        return
    click.echo(" ".join(f"{k}={v}" for k, v in info.items()))
    click.echo(f"{'encoder':<20} {'weights':<8} {'px':>7} {'GFLOPs':>7} {'batch':>5} {'ms/batch':>9} "
               f"{'images/s':>9} {'x vs 1':>7} {'img/cpu-s':>9}")
    for r in results:
        gflops = "-" if r["gflops_per_image"] is None else f"{r['gflops_per_image']:.2f}"
        click.echo(f"{r['encoder']:<20} {r['weights']:<8} {r['frame_size']:>3}>{r['input_size']:<3} {gflops:>7} "
                   f"{r['batch']:>5} {r['median_s'] * 1e3:>9.1f} {r['images_per_s']:>9.1f} {r['x_vs_1']:>7.2f} "
                   f"{r['images_per_cpu_s']:>9.1f}")
