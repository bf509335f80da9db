"""BC, NPG and DAPG on state or frozen features: RRL and its state baselines.

The update follows the code behind the paper (mjrl's DAPG), step by step:

    pi <- behaviour cloning on the demos (MSE), log-std <- log(demo action std)
    for k = 0 .. iterations-1:
        paths  <- N trajectories from pi (lockstep sampler, one batched encode per step)
        A      <- GAE(gamma, lambda) with the value baseline, whitened
        A_all  <- 1e-2 * [A / std(A), lam_0 * lam_1^k * 1_demo]        (DAPG; NPG keeps A only)
        g      <- grad mean(pi/pi_old * A_all) over on-policy + demo (s, a)
        theta  <- theta + sqrt(delta / g^T F^-1 g) F^-1 g             (F from on-policy samples, CG 10)
        V      <- fit(V, returns)                                     (after the policy update)
"""
from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import torch

from rrl_bench.util.files import atomic_path
from rrl_bench.core.context import RunContext
from rrl_bench.algos.dapg.baseline import ValueBaseline
from rrl_bench.algos.dapg.config import DAPGConfig, check_config, config_for, config_record, pixel_budget
from rrl_bench.algos.dapg.bc import behaviour_clone
from rrl_bench.algos.dapg.gae import discount_cumsum, gae
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.dapg.npg import npg_step, surrogate_gradient
from rrl_bench.algos.dapg.observations import ObservationPipeline
from rrl_bench.algos.features import build_feature_encoder
from rrl_bench.algos.run_loop import IterationLoop
from rrl_bench.algos.dapg.sampler import LockstepSampler
from rrl_bench.tasks.spec import episode_success


class PolicyAgent:
    """Deterministic (mean-action) agent for evaluation; act() depends on its input alone."""

    def __init__(self, policy: GaussianMLP, pipeline: ObservationPipeline, extra: dict):
        self.policy, self.pipeline, self.extra = policy, pipeline, extra
        self.needs_pixels = pipeline.needs_pixels

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.policy.act(self.pipeline(obs), rng=None)

    def provenance(self) -> dict:
        return {**self.pipeline.provenance(), **self.extra}

    def export(self, path, meta: dict | None = None):
        """Write the kept policy (rrl_bench.algos.artifact): the mean network with its input and
        output normalisation, the observation keys and the frozen encoder's identity."""
        from rrl_bench.algos import artifact

        p = self.policy
        dims = [layer.in_features for layer in p.net if isinstance(layer, torch.nn.Linear)] + [p.act_dim]
        info = {"family": "dapg", "observations": list(self.pipeline.keys), "dims": dims,
                "min_log_std": p.min_log_std, "config": self.extra.get("config"), "provenance": self.provenance()}
        tensors = artifact.prefixed("policy", p.state_dict())
        if self.pipeline.encoder is not None:
            info["encoder"], enc_tensors = artifact.encoder_part(self.pipeline.encoder)
            tensors.update(enc_tensors)
        return artifact.write(path, tensors, {**(meta or {}), **info})


def from_artifact(tensors: dict, meta: dict, device: str = "cpu") -> PolicyAgent:
    """The agent a kept policy holds (see PolicyAgent.export)."""
    from types import SimpleNamespace

    from rrl_bench.algos import artifact

    dims = meta["dims"]
    with torch.random.fork_rng(devices=[]):  # GaussianMLP seeds torch's global RNG; the caller's stays
        policy = GaussianMLP(dims[0], dims[-1], tuple(dims[1:-1]), min_log_std=meta["min_log_std"])
    try:
        policy.load_state_dict(artifact.unprefixed("policy", tensors))
    except RuntimeError as exc:
        raise artifact.PolicyFileError(f"policy weights do not fit their recorded shapes: {str(exc).splitlines()[0]}")
    encoder = artifact.rebuild_encoder(meta["encoder"], tensors, device) if meta.get("encoder") else None
    method = SimpleNamespace(id=meta.get("run", {}).get("method", "?"), observations=tuple(meta["observations"]))
    pipeline = ObservationPipeline(method, encoder)
    # the encoder's part of the provenance comes from the rebuilt encoder, the rest as recorded
    extra = {k: v for k, v in meta["provenance"].items() if k not in pipeline.provenance()}
    return PolicyAgent(policy, pipeline, extra)


def build_pipeline(ctx: RunContext) -> ObservationPipeline:
    encoder = None
    if "features" in ctx.method.observations:
        if ctx.method.encoder == "vae":
            from rrl_bench.algos.dapg.vae_encoder import vae_for_run

            encoder = vae_for_run(ctx)
        else:
            encoder = build_feature_encoder(ctx.method.encoder, ctx.spec.encoder_weights, ctx.profile.image_size,
                                            ctx.device, ctx.spec.seed)
    return ObservationPipeline(ctx.method, encoder)


def demo_pairs(ctx: RunContext, pipeline: ObservationPipeline, n: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """(observations, actions, demo provenance), seen through the same pipeline as the policy's own.

    Episodes are used whole (the human door demos run past the task horizon; the paper
    trains on all of them) unless the profile caps the horizon. Pixel methods replay the
    recorded simulator states to frames (clean scene, the run's render settings) and encode
    them; the features are cached in the run directory.
    """
    cache = ctx.train_dir / "demo_pairs.npz"
    if cache.exists():
        with np.load(cache) as f:
            return f["obs"], f["actions"], json.loads(str(f["provenance"]))
    from rrl_bench.demos import get_demos
    from rrl_bench.demos.generate import DEMO_SEED
    from rrl_bench.demos.replay import render_demos

    demos = get_demos(ctx.task.id, n, seed=DEMO_SEED, cache_dir=ctx.store.demos_dir, source=ctx.method.demo_set)
    cap = ctx.profile.horizon_cap
    episodes = list(demos.episodes)[:n]
    lengths = [min(ep.length, cap) if cap else ep.length for ep in episodes]  # the last state has no action
    actions = np.concatenate([ep.actions[:T] for ep, T in zip(episodes, lengths)]).astype(np.float32)
    if not pipeline.needs_pixels:
        obs = np.concatenate([pipeline({"state": ep.states[:T], "proprio": ep.proprio[:T]})
                              for ep, T in zip(episodes, lengths)])
    else:
        parts = []
        frames = sum(T + 1 for T in lengths)
        layout = ctx.layout(pixels=True, frames=frames)  # overlapped: workers render ahead while the driver encodes
        for batch in render_demos(demos, "clean", image_size=ctx.profile.image_size,
                                  shadow_size=ctx.profile.shadow_size, episodes=list(range(len(episodes))),
                                  verify_state=False, max_steps=cap,
                                  workers=layout.workers,
                                  render_threads=layout.render_threads):
            stop = min(batch.stop, lengths[batch.episode])
            if batch.start < stop:
                ep = episodes[batch.episode]
                parts.append(pipeline({"pixels": batch.frames[:stop - batch.start],
                                       "proprio": ep.proprio[batch.start:stop]}))
        obs = np.concatenate(parts)
    provenance = demos.provenance()
    _atomic_save_npz(cache, obs=obs, actions=actions, provenance=np.array(json.dumps(provenance)))
    return obs, actions, provenance


def _atomic_save_npz(path, **arrays):
    with atomic_path(path) as tmp:
        np.savez(tmp, **arrays)


def probe_obs_dim(make_kwargs: dict, pipeline: ObservationPipeline) -> int:
    from rrl_bench.envs.factory import make

    env = make(**make_kwargs)
    obs, _ = env.reset(seed=0)
    env.close()
    return pipeline({k: v[None] for k, v in obs.items()}).shape[1]


def train(ctx: RunContext) -> PolicyAgent:
    algo, seed = ctx.method.algorithm, ctx.spec.seed  # algo: "dapg" | "npg" | "bc"
    pipeline = build_pipeline(ctx)
    cfg = config_for(ctx.profile.name, ctx.task.id, pixel_budget(ctx.method))
    make_kwargs = ctx.env_kwargs(pixels=pipeline.needs_pixels)
    iterations = 0 if algo == "bc" else cfg.iterations
    layout = ctx.layout(pixels=pipeline.needs_pixels, workers=cfg.workers,  # results do not depend on it
                        frames=iterations * cfg.trajectories * make_kwargs["horizon"],
                        chunks=-(-cfg.trajectories // cfg.n_envs))
    extra = {"algorithm": algo, "config": asdict(cfg), "sampler": layout.describe(cfg.n_envs)}
    demo_obs = demo_act = None
    if ctx.method.demos:
        demo_obs, demo_act, extra["demos"] = demo_pairs(ctx, pipeline, cfg.n_demos)
    obs_dim = demo_obs.shape[1] if demo_obs is not None else probe_obs_dim(make_kwargs, pipeline)
    policy = GaussianMLP(obs_dim, int(np.prod(_action_shape(ctx.task.id))), cfg.policy_hidden,
                         min_log_std=cfg.min_log_std, seed=seed)
    baseline = ValueBaseline(obs_dim, cfg.vf_hidden, batch_size=cfg.vf_batch, epochs=cfg.vf_epochs, seed=seed)
    loop = IterationLoop(ctx, iterations, cfg.checkpoint_every, check=lambda path, state: check_config(path, state, cfg),
                         snapshot=lambda k, curve_len: _state(policy, baseline, k, curve_len, cfg, extra.get("bc")))
    if (state := loop.finished()) is not None:
        _restore(state, policy, None, extra)
        return PolicyAgent(policy, pipeline, extra)

    # 1. behaviour cloning warm start (or the policy of the checkpoint resumed)
    if (state := loop.resume()) is not None:
        _restore(state, policy, baseline, extra)
    elif demo_obs is not None:
        extra["bc"] = behaviour_clone(policy, demo_obs, demo_act, cfg.bc_epochs, cfg.bc_batch, cfg.bc_lr, seed,
                                      scale_floor=ctx.method.option("input_scale_floor", 0.0))
        loop.checkpoint(0)

    # 2. natural policy gradient iterations: sample, update, end of iteration
    sampler = LockstepSampler(make_kwargs, cfg.n_envs, layout=layout) if iterations else None
    demos = (demo_obs, demo_act) if algo == "dapg" else (None, None)
    samples = int(loop.curve.last("samples", 0))
    try:
        for k in loop.iterations_left(clocks=lambda: sampler.times.as_dict()):
            paths = sampler.sample(cfg.trajectories, lambda x, rngs, n: _explore(policy, x, rngs), pipeline, seed, k)
            with loop.timed("update_s"):
                stats = dapg_update(policy, baseline, paths, cfg, k, *demos, seed)
            samples += sum(len(p.rewards) for p in paths)
            loop.end_iteration(k, {
                "iteration": k + 1, "samples": samples,
                "success_pct": 100.0 * float(np.mean([episode_success(ctx.task, int(p.goals.sum())) for p in paths])),
                "mean_return": float(np.mean([p.rewards.sum() for p in paths])),
                **loop.seconds(), **{key: round(v, 6) for key, v in stats.items()}})
    finally:
        if sampler is not None:
            sampler.close()
    loop.finish()
    return PolicyAgent(policy, pipeline, extra)


def _state(policy, baseline, iteration, curve_len, cfg: DAPGConfig, bc: dict | None) -> dict:
    state = {"policy": policy.state_dict(), "baseline": baseline.state_dict(), "vf_optim": baseline.optim.state_dict(),
             "iteration": iteration, "curve_len": curve_len, "config": config_record(cfg)}
    if bc is not None:  # the warm start's record, so a resumed run's provenance still has it
        state["bc"] = bc
    return state


def _restore(state: dict, policy, baseline, extra: dict) -> None:
    """Load a checkpoint's networks (the value baseline and its optimizer unless None), and put
    the BC record it carries back into the provenance (older ones carry none)."""
    policy.load_state_dict(state["policy"])
    if baseline is not None:
        baseline.load_state_dict(state["baseline"])
        baseline.optim.load_state_dict(state["vf_optim"])
    if "bc" in state:
        extra["bc"] = {k: float(v) for k, v in state["bc"].items()}


def _explore(policy: GaussianMLP, x: np.ndarray, rngs) -> np.ndarray:
    """Mean + per-trajectory Gaussian noise (each trajectory has its own named stream)."""
    mu = policy.act(x[:len(rngs)], rng=None)
    std = np.exp(policy.log_std.detach().numpy())
    noise = np.stack([r.standard_normal(mu.shape[1]) for r in rngs]).astype(np.float32)
    return mu + std * noise


def _action_shape(task_id: str):
    from rrl_bench.envs.factory import make

    env = make(task_id, pixels=False)
    shape = env.action_space.shape
    env.close()
    return shape


def dapg_update(policy: GaussianMLP, baseline: ValueBaseline, paths, cfg: DAPGConfig, k: int,
                demo_obs: np.ndarray | None, demo_act: np.ndarray | None, seed: int) -> dict:
    """One DAPG (or NPG, without demos) iteration on a batch of paths; returns its statistics."""
    returns = [discount_cumsum(p.rewards, cfg.gamma) for p in paths]
    advs = [gae(p.rewards, baseline.predict(p.obs), p.terminated, cfg.gamma, cfg.gae_lambda) for p in paths]
    obs = np.concatenate([p.obs for p in paths])
    act = np.concatenate([p.actions for p in paths])
    adv = np.concatenate(advs)
    adv = (adv - adv.mean()) / (adv.std() + 1e-6)
    if demo_obs is not None:
        demo_weight = cfg.lam_0 * cfg.lam_1 ** k
        all_obs, all_act = np.concatenate([obs, demo_obs]), np.concatenate([act, demo_act])
        all_adv = 1e-2 * np.concatenate([adv / (adv.std() + 1e-8), demo_weight * np.ones(len(demo_obs))])
    else:
        demo_weight, all_obs, all_act, all_adv = 0.0, obs, act, adv
    t = lambda a: torch.as_tensor(a, dtype=torch.float32)  # noqa: E731
    grad = surrogate_gradient(policy, t(all_obs), t(all_act), t(all_adv))
    step = npg_step(policy, grad, t(obs), cfg.step_size, cfg.cg_iters, cfg.damping)
    vf = baseline.fit([p.obs for p in paths], returns, rng=np.random.default_rng([seed, k]))
    return {"demo_weight": demo_weight, **step, **vf}
