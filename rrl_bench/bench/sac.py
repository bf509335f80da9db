"""Benchmarks for the SAC family (numbers for the README, not tests).

    rrl-bench bench sac --task dmc/cartpole-swingup --method FERM --profile quick
        env steps/s (policy action + physics + render + resize/encode + buffer add) and
        SAC update steps/s at a profile's settings; FERM also times CURL warm-up steps.
    rrl-bench bench sac-learn --task dmc/cartpole-swingup --method "State SAC" --sim-steps 100000
        trains to a budget and evaluates with the harness's evaluator (deterministic actions).

Each timing is the median over `repeats` windows; the machine's load is recorded with it.
"""
from __future__ import annotations

import json
import tempfile
import time

import click
import numpy as np
import torch
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv
from torch.utils.flop_counter import FlopCounterMode

from rrl_bench.core.context import RunContext
from rrl_bench.algos.sac import trainer as sac
from rrl_bench.algos.sac.config import config_for
from rrl_bench.algos.sac.encoder import contrastive_warmup
from rrl_bench.algos.sac.obs import SacTrainEnv
from rrl_bench.bench.encoders import machine
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.run.shared_inputs import prepare
from rrl_bench.tasks import get_task
from rrl_bench.envs.factory import make


def _ctx(root: str, task: str, method: str, profile: str, weights: str, seed: int = 0) -> RunContext:
    spec = RunSpec(task, method, seed, profile, encoder_weights=weights)
    return RunContext(spec, get_method(method), get_task(task), PROFILES[profile], RunStore(root).begin(spec))


def throughput(task: str, method: str, profile: str, steps: int, updates: int, repeats: int,
               weights: str = "random") -> dict:
    """Median env steps/s and update steps/s of one method at one profile's settings."""
    with tempfile.TemporaryDirectory() as root:
        ctx = _ctx(root, task, method, profile, weights)
        variant = ctx.method.option("variant")
        cfg = config_for(profile, ctx.task, sac.input_kind(ctx.method.observations))
        encoder = sac._frozen_encoder(ctx) if variant == "features" else None
        view = sac.make_view(ctx, cfg, sac.raw_space(ctx), encoder)
        horizon = ctx.profile.horizon(ctx.task.horizon)
        task_env = make(task, image_size=ctx.profile.image_size, pixels=view.needs_pixels,
                        shadow_size=ctx.profile.shadow_size, horizon=horizon)
        env = SacTrainEnv(task_env, view, 0)
        vec = DummyVecEnv([lambda: env])
        model = sac._new_model(ctx, cfg, "rad" if variant == "ferm" else variant, view, vec, horizon)
        model.set_logger(Logger(None, []))
        buffer = model.replay_buffer
        obs = vec.reset()
        step_times, phases = [], {"simulate": 0.0, "render": 0.0, "encode": 0.0, "policy": 0.0}
        per = max(1, steps // repeats)
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(per):
                t1 = time.perf_counter()
                action, _ = model.predict(obs, deterministic=False)
                phases["policy"] += time.perf_counter() - t1
                nxt, reward, done, infos = vec.step(action)
                real_next = {k: v.copy() for k, v in nxt.items()}
                if done[0]:
                    for k in real_next:
                        real_next[k][0] = infos[0]["terminal_observation"][k]
                buffer.add(obs, real_next, action, reward, done, infos)
                obs = nxt
            step_times.append((time.perf_counter() - t0) / per)
        for k in ("simulate", "render", "encode"):
            phases[k] = env.seconds[k]
        total = per * repeats
        row = {"task": task, "method": method, "profile": profile, "weights": weights if encoder else None,
               "frame": f"{cfg.frame_size}->{cfg.crop_size}" if view.stack_key == "pixels" else None,
               "batch": cfg.batch_size, "hidden": cfg.hidden[0],
               "env_steps_per_s": round(1.0 / float(np.median(step_times)), 2),
               **{f"{k}_ms_per_step": round(1e3 * v / total, 2) for k, v in phases.items()}}
        update_times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(updates):
                model.train(gradient_steps=1, batch_size=cfg.batch_size)
            update_times.append((time.perf_counter() - t0) / updates)
        row["update_steps_per_s"] = round(1.0 / float(np.median(update_times)), 2)
        f = model.flops  # counted by RadSAC on its first round of each kind
        if f["round_with_actor"] is not None and f["round_critic_only"] is not None:
            k = cfg.actor_update_freq
            row["gflops_per_update"] = round((f["round_with_actor"] + (k - 1) * f["round_critic_only"]) / k / 1e9, 3)
        if variant == "ferm":
            pairs, n = buffer.sample_pairs, max(2, updates // 2)
            enc, key = model.policy.encoder, model.critic_target.features_extractor.encoder
            t0 = time.perf_counter()
            contrastive_warmup(enc, key, pairs, n, cfg.batch_size)
            row["curl_steps_per_s"] = round(n / (time.perf_counter() - t0), 2)
            with FlopCounterMode(display=False) as counter:
                contrastive_warmup(enc, key, pairs, 1, cfg.batch_size)
            row["gflops_per_curl_step"] = round(counter.get_total_flops() / 1e9, 3)
        vec.close()
    return row


@click.command("sac")
@click.option("--task", "tasks", multiple=True, default=("dmc/cartpole-swingup", "adroit/door"), show_default=True)
@click.option("--method", "methods", multiple=True, default=("FERM", "SAC+RRL"), show_default=True)
@click.option("--profile", "profiles", multiple=True, default=("quick",), show_default=True)
@click.option("--steps", type=click.IntRange(1), default=150, show_default=True, help="Env steps timed per case.")
@click.option("--updates", type=click.IntRange(1), default=10, show_default=True, help="Updates timed per repeat.")
@click.option("--repeats", type=click.IntRange(1), default=3, show_default=True)
@click.option("--encoder-weights", default="random", show_default=True, help="Frozen encoder weights (SAC+RRL).")
@click.option("--threads", type=click.IntRange(1), default=1, show_default=True, help="torch CPU threads.")
@click.option("--json", "as_json", is_flag=True)
def command(tasks, methods, profiles, steps, updates, repeats, encoder_weights, threads, as_json):
    """SAC-family env steps/s and update steps/s (medians over repeats)."""
    torch.set_num_threads(threads)
    rows = [throughput(t, m, p, steps, updates, repeats, encoder_weights)
            for p in profiles for t in tasks for m in methods]
    info = machine("cpu")
    if as_json:
        click.echo(json.dumps({"machine": info, "results": rows}, indent=2))
        return
    cols = ["task", "method", "profile", "frame", "batch", "env_steps_per_s", "update_steps_per_s",
            "gflops_per_update", "curl_steps_per_s", "gflops_per_curl_step", "render_ms_per_step", "encode_ms_per_step", "policy_ms_per_step"]
    click.echo(" | ".join(cols))
    for r in rows:
        click.echo(" | ".join(str(r.get(c, "")) for c in cols))
    click.echo(f"machine: {info}")


@click.command("sac-learn")
@click.option("--task", default="dmc/cartpole-swingup", show_default=True)
@click.option("--method", default="State SAC", show_default=True)
@click.option("--profile", default="paper", show_default=True, help="Whose settings (Table III for paper).")
@click.option("--sim-steps", type=click.IntRange(1), default=100_000, show_default=True,
              help="Budget in simulator steps (env steps x action repeat), as DMC papers count.")
@click.option("--seeds", default="0", show_default=True)
@click.option("--eval-episodes", type=click.IntRange(1), default=10, show_default=True)
@click.option("--store", default=None, help="Run store for these runs (default: a temporary one).")
@click.option("--encoder-weights", default="random", show_default=True)
@click.option("--threads", type=click.IntRange(1), default=1, show_default=True)
def learn_command(task, method, profile, sim_steps, seeds, eval_episodes, store, encoder_weights, threads):
    """Train to a budget and evaluate (deterministic actions, the harness's evaluation seeds)."""
    from rrl_bench.run.evaluate import evaluate

    torch.set_num_threads(threads)
    root = store or tempfile.mkdtemp(prefix="sac-learn-")
    spec_task = get_task(task)
    env_steps = max(1, sim_steps // spec_task.action_repeat)
    out = []
    for seed in [int(s) for s in seeds.split(",")]:
        ctx = _ctx(root, task, method, profile, encoder_weights if get_method(method).encoder else "none", seed)
        prepare([ctx.spec], root, progress=False, threads=threads)  # a Fixed RAD Encoder's source run, as `run` does
        t0 = time.perf_counter()
        agent = sac.train(ctx, {"total_steps": env_steps, "checkpoint_every": max(1, env_steps // 5),
                                "log_every": max(1, env_steps // 25)})
        train_s = time.perf_counter() - t0
        result = evaluate(agent, spec_task, "clean", eval_episodes, PROFILES[profile])
        out.append({"seed": seed, "env_steps": env_steps, "sim_steps": env_steps * spec_task.action_repeat,
                    "eval_return": round(result["mean_return"], 2), "train_s": round(train_s, 1),
                    "curve": str(ctx.train_dir / "curve.csv")})
        click.echo(json.dumps(out[-1]))
    returns = [r["eval_return"] for r in out]
    click.echo(json.dumps({"task": task, "method": method, "mean": round(float(np.mean(returns)), 2),
                           "std": round(float(np.std(returns)), 2), "machine": machine("cpu")}))
