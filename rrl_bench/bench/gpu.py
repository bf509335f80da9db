"""`rrl-bench bench gpu` (also `python scripts/gpu_bench.py`): the sampler's stages on a GPU, one JSON line.

The measurements of `bench sampler`, on CUDA: the encoder in half precision, frames
rendered through EGL (on a GPU machine MuJoCo's EGL context is the GPU's), physics on
the CPU. Then the lockstep sampler in the simple and the overlapped layout. Nothing is
downloaded: ResNet34 runs with random weights unless torchvision's file is already
cached, EfficientNet-Lite0 with the ImageNet weights installed with the project.

It checks its own results and exits 1 if a check fails:
  features   the device path's features (fp16 on CUDA, bf16 on a CPU) against the CPU
             fp32 path's on the same frames: fp16 cosine >= 0.995 and relative L2 <= 0.05,
             bf16 0.99 and 0.15 (TOLERANCE)
  frames     rendered frames are not blank, and the same state renders the same frame
  layouts    the overlapped layout's paths equal the simple layout's (same seeds)
  rates      every rate is finite and positive
`--device cpu --tiny` runs it all here in seconds (a test does).
"""
from __future__ import annotations

import json
import math
import os
import platform
import statistics
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import click  # noqa: E402


def _median_rate(fn, work: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        rates.append(work / (time.perf_counter() - t0))
    return statistics.median(rates)


def _gl_renderer(env) -> str | None:
    """The GL renderer string of the env's context (e.g. 'NVIDIA H100 ...' or 'llvmpipe ...')."""
    try:
        from OpenGL import GL

        env._renderer._gl_context.make_current()
        return GL.glGetString(GL.GL_RENDERER).decode()
    except Exception as exc:  # noqa: BLE001 -- informational only
        return f"unknown ({type(exc).__name__})"


# Tolerances of a half-precision forward pass against fp32 (fp16: 10 mantissa bits, bf16: 7).
TOLERANCE = {"fp16": {"min_cosine": 0.995, "relative_l2": 0.05}, "bf16": {"min_cosine": 0.99, "relative_l2": 0.15}}


def _feature_check(enc_dev, enc_cpu, frames, precision: str) -> dict:
    import numpy as np

    a, b = enc_dev.encode(frames).astype(np.float64), enc_cpu.encode(frames).astype(np.float64)
    a, b = a.reshape(-1, a.shape[-1]), b.reshape(-1, b.shape[-1])
    cos = float(np.min(np.sum(a * b, 1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) + 1e-12)))
    rel = float(np.linalg.norm(a - b) / (np.linalg.norm(b) + 1e-12))
    # for scale: how far apart the fp32 features of different frames are
    apart = float(np.linalg.norm(b - np.roll(b, 1, axis=0)) / (np.linalg.norm(b) + 1e-12)) if len(b) > 1 else None
    tol = TOLERANCE[precision]
    return {"min_cosine": cos, "relative_l2": rel, "max_abs": float(np.abs(a - b).max()),
            "relative_l2_between_frames": apart, "tolerance": tol,
            "ok": bool(cos >= tol["min_cosine"] and rel <= tol["relative_l2"])}


def run(device: str, encoders: list[str], weights: str, n_envs: int, image_size: int, steps: int, repeats: int,
        workers: int | None) -> dict:
    import numpy as np
    import torch

    from rrl_bench.algos.dapg.observations import ObservationPipeline
    from rrl_bench.algos.dapg.policy import GaussianMLP
    from rrl_bench.algos.dapg.sampler import LockstepSampler
    from rrl_bench.algos.features import build_feature_encoder, encoder_input_size
    from rrl_bench.encoders import build_encoder
    from rrl_bench.encoders import weights as W
    from rrl_bench.envs.lockstep import Layout
    from rrl_bench.core.methods import MethodSpec
    from rrl_bench.envs.factory import make

    t_start = time.perf_counter()
    cuda = device.startswith("cuda")
    precision = "fp16" if cuda else "bf16"
    cores = os.cpu_count() or 1
    workers = int(workers or max(1, min(cores, n_envs, 8)))
    kwargs = dict(task_id="adroit/door", image_size=image_size, shadow_size=0, horizon=steps)
    out: dict = {"bench": "gpu", "device": device, "precision": precision, "image_size": image_size,
                 "encoder_input": encoder_input_size(image_size), "envs_per_group": n_envs, "steps": steps,
                 "repeats": repeats, "cores": cores, "torch": torch.__version__, "python": platform.python_version(),
                 "gpu": torch.cuda.get_device_name(0) if cuda else None, "loadavg": [round(v, 2) for v in
                                                                                   os.getloadavg()]}
    checks: dict = {}

    # physics and render alone (one env, in this process: EGL on the GPU needs no Mesa threads)
    env = make(**kwargs)
    env.reset(seed=0)
    out["gl_renderer"] = _gl_renderer(env)
    rng = np.random.default_rng(0)
    n = n_envs * steps

    # physics on a state-only twin (env.step renders too)
    twin = make(**{**kwargs, "pixels": False})
    twin.reset(seed=0)

    def physics_only():
        for i in range(n):
            if twin.step(rng.uniform(-1, 1, twin.action_space.shape))[3]:
                twin.reset(seed=i)
    stages = {"physics": _median_rate(physics_only, n, repeats)}
    stages["render"] = _median_rate(lambda: [env.render_pixels() for _ in range(n_envs)], n_envs, repeats)
    first, again = env.render_pixels(), env.render_pixels()
    frames = np.stack([env.step(rng.uniform(-1, 1, env.action_space.shape))[0]["pixels"]  # distinct states
                       for _ in range(n_envs)])
    checks["frames"] = {"not_blank": bool(frames.std() > 1.0), "deterministic": bool(np.array_equal(first, again)),
                        "shape": list(frames.shape)}
    checks["frames"]["ok"] = checks["frames"]["not_blank"] and checks["frames"]["deterministic"]
    obs, _ = env.reset(seed=0)
    twin.close()

    rows = {}
    for name in encoders:
        w = W.weights_for(weights, name)
        if w == "imagenet":
            try:
                from rrl_bench.encoders.frozen import check_weights_available

                check_weights_available(name, w)
            except Exception:  # noqa: BLE001 -- no downloads: time it on random weights instead
                w = "random"
        enc = build_encoder(name, weights=w, device=device, precision=precision,  # the device path, autocast
                            input_size=encoder_input_size(image_size))
        enc_cpu = build_feature_encoder(name, w, image_size, "cpu")
        row = {"weights": w, "feature_check": _feature_check(enc, enc_cpu, frames[: min(8, n_envs)], precision)}
        del enc_cpu
        enc.encode(frames)  # warm-up (cudnn algorithm choice, allocations)
        row["encode"] = _median_rate(lambda: enc.encode(frames), n_envs, repeats)
        pipeline = ObservationPipeline(MethodSpec("gpu-bench", "", "dapg", ("features", "proprio"), encoder=name), enc)
        obs_dim = enc.feature_dim * frames.shape[1] + obs["proprio"].shape[0]
        policy = GaussianMLP(obs_dim, env.action_space.shape[0], (256, 256), seed=0)
        x = np.random.default_rng(1).standard_normal((n_envs, obs_dim)).astype(np.float32)
        row["policy"] = _median_rate(lambda: policy.act(x, None), n_envs, repeats)
        ms = {"physics": 1e3 / stages["physics"], "render": 1e3 / stages["render"], "encode": 1e3 / row["encode"],
              "policy": 1e3 / row["policy"]}
        row["ms_per_sample"] = ms
        # the stages overlap at best: the slowest bounds it; in one process they add up
        row["ceiling_overlapped"] = 1e3 / max(ms.values())
        row["ceiling_serial"] = 1e3 / sum(ms.values())

        def explore(xb, rngs, k):
            mu = policy.act(xb[:k], rng=None)
            return mu + np.stack([r.standard_normal(mu.shape[1]) for r in rngs]).astype(np.float32)
        row["layouts"], paths = {}, {}
        for layout in (Layout("simple", 0), Layout("overlapped", workers, None)):
            sampler = LockstepSampler(kwargs, n_envs, layout=layout)
            try:
                paths[layout.kind] = sampler.sample(2 * n_envs, explore, pipeline, 0, 0)  # also the warm-up
                rate = _median_rate(lambda: sampler.sample(2 * n_envs, explore, pipeline, 0, 1), 2 * n_envs * steps,
                                    repeats)
            finally:
                sampler.close()
            row["layouts"][layout.spec()] = {"samples_per_s": rate, "of_ceiling_overlapped":
                                             rate / row["ceiling_overlapped"]}
        same = all(np.array_equal(a.obs, b.obs) and np.array_equal(a.actions, b.actions)
                   and np.array_equal(a.rewards, b.rewards) for a, b in zip(paths["simple"], paths["overlapped"]))
        row["layouts_identical"] = bool(same and len(paths["simple"]) == len(paths["overlapped"]) == 2 * n_envs)
        rows[name] = row
    env.close()
    out["stages"], out["encoders"] = stages, rows
    rates = [stages["physics"], stages["render"]] + [v for r in rows.values() for v in
                                                    (r["encode"], r["policy"], *(x["samples_per_s"] for x in
                                                                                 r["layouts"].values()))]
    checks["rates"] = {"ok": all(math.isfinite(v) and v > 0 for v in rates)}
    checks["features"] = {"ok": all(r["feature_check"]["ok"] for r in rows.values())}
    checks["layouts"] = {"ok": all(r["layouts_identical"] for r in rows.values())}
    out["checks"] = checks
    out["ok"] = all(c["ok"] for c in checks.values())
    out["seconds"] = round(time.perf_counter() - t_start, 1)
    return out


@click.command("gpu")
@click.option("--device", default="cuda", show_default=True, help="cuda | cpu (cpu: the same code, bf16 autocast)")
@click.option("--tiny", is_flag=True, help="tiny sizes (32 px, 2 envs, 2 steps, 1 repeat, EfficientNet-Lite0): seconds")
@click.option("--encoder", "encoders", default="efficientnet_lite0,resnet34", show_default=True)
@click.option("--encoder-weights", "weights", default="resnet34=random", show_default=True)
@click.option("--envs", "n_envs", default=16, show_default=True)
@click.option("--image-size", default=128, show_default=True)
@click.option("--steps", default=20, show_default=True)
@click.option("--repeats", default=5, show_default=True)
@click.option("--workers", default=None, type=int, help="overlapped layout's workers (default: min(cores, envs, 8))")
def command(device, tiny, encoders, weights, n_envs, image_size, steps, repeats, workers):
    """One JSON line: stage rates, the ceiling, samples/s per layout, and self-checks (exit 1 if one fails)."""
    names = [e.strip() for e in encoders.split(",") if e.strip()]
    if tiny:
        names, n_envs, image_size, steps, repeats, workers = names[:1], 2, 32, 2, 1, workers or 2
    if device.startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            click.echo(json.dumps({"bench": "gpu", "ok": False, "error": "CUDA is not available here; "
                                   "use --device cpu"}))
            sys.exit(1)
    res = run(device, names, weights, n_envs, image_size, steps, repeats, workers)
    click.echo(json.dumps(res, separators=(",", ":")))
    sys.exit(0 if res["ok"] else 1)


if __name__ == "__main__":
    command()
