"""`rrl-bench bench sampler`: each stage's limit, the pipeline's ceiling, and what the layouts achieve.

Stages, each alone, medians of `repeats` (a few seconds each):
  physics   env.step without rendering (one process)
  render    TaskEnv.render_pixels in fresh processes, since Mesa llvmpipe reads LP_NUM_THREADS
            when its first GL context is made: one process at LP_NUM_THREADS=0 (rasterises in
            the calling thread: the one-core cost), 1 and `cores`, and `cores` processes at 0
            at once (all cores)
  encode    the frozen encoder on one step's batch, at 1 torch thread and at the driver's count
  policy    the policy MLP on one step's batch
Ceiling: `cores / (sum of the stages' one-core costs per sample)`, where a sample's render
cost counts its share of the reset frames ((steps + 1) / steps frames): no layout can go faster,
since every sample costs that much CPU time somewhere and the machine has `cores` of it.
It is printed three ways: from wall-clock costs at all `cores`; at the cores this command
actually got (on a busy machine `cores` render processes speed up less than `cores`x);
and from CPU time (process_time: waiting for a busy core does not count), the ceiling the
machine has with its cores free. Then the sampler itself in each `--layout` (envs.lockstep
specs), on 2 chunks of `--envs` trajectories (the cpu profile's 20 trajectories on 10
envs have 2): samples/s, the share of each ceiling, and its own CPU time per sample
(driver and workers), whose ratio to the stages' sum is its efficiency. The naive loop
(one env, one frame per encoder call, the original code's shape) is printed too.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import os
import statistics
import time

import click
import numpy as np
import torch

from rrl_bench.algos.dapg.observations import ObservationPipeline
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.dapg.sampler import LockstepSampler
from rrl_bench.algos.features import build_feature_encoder, encoder_input_size
from rrl_bench.envs.lockstep import parse_layout
from rrl_bench.core.methods import MethodSpec
from rrl_bench.tasks import get_task
from rrl_bench.envs.factory import make

DEFAULT_LAYOUTS = ("simple", "simple,workers={cores},render_threads=0", "overlapped,workers={cores},render_threads=0")


def _measure(fn, work: int, repeats: int) -> tuple[float, float]:
    """(median units/s, median CPU ms per unit of this process, all its threads)."""
    rates, cpu = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        rates.append(work / (time.perf_counter() - t0))
        cpu.append(1e3 * (time.process_time() - c0) / work)
    return statistics.median(rates), statistics.median(cpu)


def _median_rate(fn, work: int, repeats: int) -> float:
    return _measure(fn, work, repeats)[0]


# -- render, in fresh processes (LP_NUM_THREADS is read once per process) ----------------------
def _render_init(lp_threads):
    if lp_threads is not None:
        os.environ["LP_NUM_THREADS"] = str(lp_threads)
    os.environ.setdefault("OMP_NUM_THREADS", "1")


def _render_job(kwargs: dict, frames: int, repeats: int, barrier) -> list[tuple[float, float]]:
    env = make(**kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    env.render_pixels()  # first frame: context and shader set-up
    durations = []
    for _ in range(repeats):
        states = []
        for _ in range(frames):  # distinct states, stepped before the clock starts
            env.step(rng.uniform(-1, 1, env.action_space.shape))
            states.append(env.sim.get_sim_state())
        barrier.wait()
        c0, t0 = time.process_time(), time.perf_counter()
        for st in states:
            env.sim.set_sim_state(st)
            env.render_pixels()
        durations.append((time.perf_counter() - t0, time.process_time() - c0))
    env.close()
    return durations


def render_rate(kwargs: dict, lp_threads: int | None, procs: int, frames: int, repeats: int) -> tuple[float, float]:
    """(samples/s of `procs` processes rendering at once, each its own env; CPU ms per frame), medians."""
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager:
        barrier = manager.Barrier(procs) if procs > 1 else _NoBarrier()
        with ProcessPoolExecutor(procs, mp_context=ctx, initializer=_render_init, initargs=(lp_threads,)) as pool:
            jobs = [pool.submit(_render_job, kwargs, frames, repeats, barrier) for _ in range(procs)]
            runs = [f.result() for f in jobs]
    rate = statistics.median(procs * frames / max(run[r][0] for run in runs) for r in range(repeats))
    cpu = statistics.median(1e3 * sum(run[r][1] for run in runs) / (procs * frames) for r in range(repeats))
    return rate, cpu


class _NoBarrier:
    def wait(self):
        pass


def _cpu_seconds(pids: list[int]) -> float:
    """User + system CPU seconds of live processes (Linux /proc; 0 elsewhere)."""
    total = 0.0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError):
            pass
    return total


# -- the rest, in this process ----------------------------------------------------------------
def _with_threads(n: int, fn):
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        return fn()
    finally:
        torch.set_num_threads(before)


def stage_limits(kwargs: dict, n_envs: int, steps: int, repeats: int, cores: int) -> tuple[dict, dict]:
    """Physics and render limits (encoder-independent): samples/s, and CPU ms per sample."""
    env = make(**{**kwargs, "pixels": False})
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (n_envs * steps, *env.action_space.shape))

    def physics():
        for i, a in enumerate(actions):
            if env.step(a)[3]:
                env.reset(seed=i)
    out, cpu = {}, {}
    out["physics"], cpu["physics"] = _measure(physics, len(actions), repeats)
    env.close()
    frames = n_envs * steps // 2
    for lp in sorted({0, 1, cores}):
        out[f"render_lp{lp}"], cpu[f"render_lp{lp}"] = render_rate(kwargs, lp, 1, frames, repeats)
    out[f"render_x{cores}_lp0"], cpu[f"render_x{cores}_lp0"] = render_rate(kwargs, 0, cores, frames, repeats)
    return out, cpu


def encoder_limits(enc, policy, obs_dim: int, cams: int, image_size: int, n_envs: int, repeats: int,
                   threads: int) -> tuple[dict, dict]:
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (n_envs, cams, image_size, image_size, 3), dtype=np.uint8)
    x = rng.standard_normal((n_envs, obs_dim)).astype(np.float32)
    enc.encode(frames)  # warm-up (first-call allocations)
    reps = max(repeats, 5)
    out, cpu = {}, {}
    out["encode_1thread"], cpu["encode_1thread"] = _with_threads(
        1, lambda: _measure(lambda: enc.encode(frames), n_envs, reps))
    out[f"encode_{threads}threads"], cpu[f"encode_{threads}threads"] = _with_threads(
        threads, lambda: _measure(lambda: enc.encode(frames), n_envs, reps))
    out["policy"], cpu["policy"] = _with_threads(
        1, lambda: _measure(lambda: [policy.act(x, None) for _ in range(20)], 20 * n_envs, reps))
    return out, cpu


def run_bench(task_id: str, encoders: list[str], weights: str, n_envs: int, image_size: int, shadow_size: int,
              steps: int, repeats: int, layouts: list[str], device: str = "cpu", naive: bool = True,
              torch_threads: list[int] | None = None) -> dict:
    """torch_threads: the driver's torch thread counts to time each layout at (default: its current one)."""
    cores = os.cpu_count() or 1
    threads = torch.get_num_threads()
    thread_counts = list(torch_threads or [threads])
    task = get_task(task_id)
    cams = len(task.cameras)
    kwargs = dict(task_id=task_id, image_size=image_size, shadow_size=shadow_size, horizon=steps)
    load_before = os.getloadavg()
    stages, stages_cpu = stage_limits(kwargs, n_envs, steps, repeats, cores)
    rows = []
    for name in encoders:
        enc = build_feature_encoder(name, weights, image_size, device)
        pipeline = ObservationPipeline(MethodSpec("bench", "", "dapg", ("features", "proprio"), encoder=name), enc)
        env = make(**kwargs)
        obs, _ = env.reset(seed=0)
        obs_dim = enc.feature_dim * cams + obs["proprio"].shape[0]
        policy = GaussianMLP(obs_dim, env.action_space.shape[0], (256, 256))
        row = {"encoder": name, "weights": enc.weights_id.get("weights"), "stages": {}}
        if naive:
            rng = np.random.default_rng(0)

            def loop():
                o, _ = env.reset(seed=0)
                for _ in range(steps):
                    feats = [enc.encode(o["pixels"][c][None]) for c in range(cams)]  # one image per call
                    x = np.concatenate([*feats, o["proprio"][None]], axis=1)
                    o, *_ = env.step(policy.act(x, rng)[0])
            row["naive"] = _median_rate(loop, steps, repeats)
        env.close()
        enc_rates, enc_cpu = encoder_limits(enc, policy, obs_dim, cams, image_size, n_envs, repeats, threads)
        row["stages"], row["stages_cpu_ms"] = {**stages, **enc_rates}, {**stages_cpu, **enc_cpu}
        s, c = row["stages"], row["stages_cpu_ms"]
        # Each episode renders its reset frame too: steps + 1 frames per `steps` samples.
        frames_per_sample = (steps + 1) / steps
        one_core_ms = {"physics": 1e3 / s["physics"], "render": frames_per_sample * 1e3 / s["render_lp0"],
                       "encode": 1e3 / s["encode_1thread"], "policy": 1e3 / s["policy"]}
        row["one_core_ms_per_sample"] = one_core_ms
        row["ceiling"] = cores * 1e3 / sum(one_core_ms.values())
        # On a busy machine `cores` render processes get less than `cores` cores: rendering scales
        # across processes, so their speed-up over one process is the cores this command had.
        row["effective_cores"] = min(float(cores), s[f"render_x{cores}_lp0"] / s["render_lp0"])
        row["ceiling_at_effective_cores"] = row["effective_cores"] * 1e3 / sum(one_core_ms.values())
        # The same from CPU time, which waiting for a busy core does not inflate: the ceiling
        # this machine would have with its cores free.
        cpu_ms = {"physics": c["physics"], "render": frames_per_sample * c["render_lp0"], "encode": c["encode_1thread"],
                  "policy": c["policy"]}
        row["cpu_ms_per_sample"] = cpu_ms
        row["ceiling_cpu"] = cores * 1e3 / sum(cpu_ms.values())
        row["bound_by"] = max(one_core_ms, key=one_core_ms.get)
        row["layouts"] = {}

        def explore(x, rngs, n):
            mu = policy.act(x[:n], rng=None)
            return mu + np.stack([r.standard_normal(mu.shape[1]) for r in rngs]).astype(np.float32)
        for spec in layouts:
            layout = parse_layout(spec.format(cores=cores), cores)
            for n_threads in thread_counts:
                key = layout.spec() + (f" torch_threads={n_threads}" if torch_threads else "")
                row["layouts"][key] = _with_threads(n_threads, lambda: _time_layout(
                    kwargs, n_envs, steps, repeats, layout, explore, pipeline, cores, row))
        best = max(row["layouts"].items(), key=lambda kv: kv[1]["samples_per_s"]) if row["layouts"] else None
        row["best_layout"] = best[0] if best else None
        rows.append(row)
    return {"task": task_id, "image_size": image_size, "encoder_input": encoder_input_size(image_size),
            "shadow_size": shadow_size, "envs_per_group": n_envs, "paths_per_repeat": 2 * n_envs, "steps": steps,
            "repeats": repeats, "device": device, "cores": cores, "driver_torch_threads": threads,
            "loadavg_before": [round(v, 2) for v in load_before],
            "loadavg_after": [round(v, 2) for v in os.getloadavg()], "encoders": rows}


def _time_layout(kwargs, n_envs, steps, repeats, layout, explore, pipeline, cores, row) -> dict:
    sampler = LockstepSampler(kwargs, n_envs, layout=layout)
    try:
        sampler.sample(2 * n_envs, explore, pipeline, 0, 0)  # warm-up: worker start-up, first contexts
        pids = [p.pid for p in sampler.pool.procs]
        cpu0 = time.process_time() + _cpu_seconds(pids)
        rate = _median_rate(lambda: sampler.sample(2 * n_envs, explore, pipeline, 0, 1), 2 * n_envs * steps, repeats)
        cpu_ms = 1e3 * (time.process_time() + _cpu_seconds(pids) - cpu0) / (repeats * 2 * n_envs * steps)
    finally:
        sampler.close()
    return {"samples_per_s": rate, "of_ceiling": rate / row["ceiling"],
            "of_ceiling_at_effective_cores": rate / row["ceiling_at_effective_cores"],
            "cpu_ms_per_sample": cpu_ms, "cpu_bound": cores * 1e3 / cpu_ms,
            "cpu_efficiency": sum(row["cpu_ms_per_sample"].values()) / cpu_ms}


def format_text(res: dict) -> str:
    lines = [f"{res['task']}  {res['image_size']} px frames (encoder input {res['encoder_input']})  "
             f"shadow {res['shadow_size']}  {res['envs_per_group']} envs/group  {res['steps']} steps  "
             f"medians of {res['repeats']}  {res['cores']} cores  torch threads {res['driver_torch_threads']}",
             f"load average (1/5/15 min) before {res['loadavg_before']}  after {res['loadavg_after']}"]
    for row in res["encoders"]:
        s = row["stages"]
        lines.append(f"{row['encoder']} ({row['weights']} weights)")
        c = row["stages_cpu_ms"]
        lines.append("  stage limits, samples/s (wall ms per sample; CPU ms per sample):")
        for key, value in s.items():
            lines.append(f"    {key:<22}{value:>9.1f}  ({1e3 / value:.2f} ms; CPU {c[key]:.2f} ms)")
        ms = row["one_core_ms_per_sample"]
        lines.append("  one-core cost per sample: " + " + ".join(f"{k} {v:.2f}" for k, v in ms.items())
                     + f" = {sum(ms.values()):.2f} ms")
        lines.append(f"  ceiling ({res['cores']} cores / one-core cost): {row['ceiling']:.1f} samples/s"
                     f"  (largest cost: {row['bound_by']})")
        lines.append(f"  ceiling at the {row['effective_cores']:.2f} cores this command got (render_x{res['cores']}"
                     f" / render_lp0): {row['ceiling_at_effective_cores']:.1f} samples/s")
        cm = row["cpu_ms_per_sample"]
        lines.append("  one-core CPU per sample: " + " + ".join(f"{k} {v:.2f}" for k, v in cm.items())
                     + f" = {sum(cm.values()):.2f} ms -> ceiling with the cores free {row['ceiling_cpu']:.1f} samples/s")
        if "naive" in row:
            lines.append(f"  naive loop (1 env, 1 frame per call): {row['naive']:.1f} samples/s")
        for spec, r in row["layouts"].items():
            lines.append(f"  {spec:<58}{r['samples_per_s']:>7.1f} samples/s {100 * r['of_ceiling']:5.1f}% of ceiling"
                         f" {100 * r['of_ceiling_at_effective_cores']:5.1f}% at effective cores;"
                         f" CPU {r['cpu_ms_per_sample']:.1f} ms/sample (efficiency {100 * r['cpu_efficiency']:.0f}%;"
                         f" cores free: <= {r['cpu_bound']:.0f}/s)")
    return "\n".join(lines)


@click.command("sampler")
@click.option("--task", "task_id", default="adroit/door", show_default=True)
@click.option("--encoder", "encoders", default="resnet34", show_default=True,
              help="comma-separated encoder ids, each measured in turn")
@click.option("--encoder-weights", "weights", default="random", show_default=True,
              help="imagenet | random | PATH, or per encoder (resnet34=random,efficientnet_lite0=imagenet)")
@click.option("--envs", "n_envs", default=8, show_default=True, help="envs per group (a chunk of trajectories)")
@click.option("--image-size", default=128, show_default=True, help="rendered frame size (the cpu profile's: 128)")
@click.option("--shadow-size", default=0, show_default=True)
@click.option("--steps", default=10, show_default=True, help="steps per episode")
@click.option("--repeats", default=5, show_default=True)
@click.option("--layout", "layouts", multiple=True,
              help="sampler layout to time (repeatable; layout spec, {cores} is the core count); "
                   f"default: {'; '.join(DEFAULT_LAYOUTS)}")
@click.option("--torch-threads", default="", help="comma-separated driver torch thread counts to time each layout "
              "at (default: the driver's current count)")
@click.option("--device", default="cpu", show_default=True)
@click.option("--no-naive", is_flag=True, help="skip the naive one-env loop")
@click.option("--json", "as_json", is_flag=True)
def command(task_id, encoders, weights, n_envs, image_size, shadow_size, steps, repeats, layouts, torch_threads, device,
            no_naive, as_json):
    """Stage limits (physics, render, encode, policy), the pipeline ceiling, and samples/s per layout."""
    res = run_bench(task_id, [e.strip() for e in encoders.split(",") if e.strip()], weights, n_envs, image_size,
                    shadow_size, steps, repeats, list(layouts or DEFAULT_LAYOUTS), device, naive=not no_naive,
                    torch_threads=[int(t) for t in torch_threads.split(",") if t.strip()] or None)
    click.echo(json.dumps(res, indent=2) if as_json else format_text(res))
