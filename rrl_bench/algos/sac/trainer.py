"""SAC-family trainers on stable-baselines3: FERM, RAD, SAC+RRL, State SAC, Fixed RAD Encoder.

    train(ctx) -> SacAgent

The method record's `variant` option picks what differs (the VARIANTS table); everything
else is shared:
  ferm       pixels + proprio, conv encoder trained by the critic, random-crop
             augmentation, demos pre-filled into the replay buffer (tasks with an
             expert; DMC has none), CURL warm-up of the encoder before SAC updates
  rad        pixels, conv encoder, random-crop augmentation
  fixed-rad  pixels through a frozen conv encoder taken from a RAD run on
             dmc/cartpole-swingup (same seed, profile and code version), prepared before
             the run starts (rrl_bench.run.shared_inputs). encoder_weights "random" freezes a random encoder instead, a path
             loads encoder weights from a file (an `encoder.pt` of a final checkpoint);
             suites record "none" for encoder-free methods, which means the RAD run.
  features   frozen encoder features (ResNet34 by default), frame stack 3 (SAC+RRL)
  state      the privileged state vector
Hyperparameters per profile: rrl_bench.algos.sac.config. Checkpoints and resume:
rrl_bench.algos.sac.checkpoint (periodic ones carry the replay buffer).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import stable_baselines3
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from rrl_bench.core.context import RunContext
from rrl_bench.algos.run_loop import Curve, check_config, config_record, deltas
from rrl_bench.algos.sac import demos as sac_demos
from rrl_bench.algos.sac.buffer import FrameReplayBuffer
from rrl_bench.algos.sac.checkpoint import Checkpointer
from rrl_bench.algos.sac.config import SacConfig, config_for
from rrl_bench.algos.sac.learner import RadSAC
from rrl_bench.algos.sac.obs import ObservationView, SacTrainEnv
from rrl_bench.algos.sac.policies import PixelExtractor, RadPolicy, VectorExtractor
from rrl_bench.tasks.spec import episode_success
from rrl_bench.envs.factory import make
from rrl_bench.util.locks import locked


@dataclass(frozen=True)
class Variant:
    """What one SAC-family method changes; everything else is shared."""
    name: str
    kind: str                  # what the networks see: "pixels" | "features" | "state"
    crop: bool = False         # random-crop augmentation of the stored frames
    demos: bool = False        # pre-fill the method's demos into the replay buffer (tasks with an expert)
    contrastive: bool = False  # CURL warm-up of the encoder before SAC updates
    frozen: str | None = None  # frozen encoder: "features" (a feature encoder), "rad" (a RAD run's conv encoder)


VARIANTS: dict[str, Variant] = {v.name: v for v in (
    Variant("ferm", "pixels", crop=True, demos=True, contrastive=True),
    Variant("rad", "pixels", crop=True),
    Variant("fixed-rad", "pixels", crop=True, frozen="rad"),
    Variant("features", "features", frozen="features"),
    Variant("state", "state"),
)}
FIXED_RAD_SOURCE = ("dmc/cartpole-swingup", "RAD")  # the paper's Fixed RAD Encoder is trained on cartpole
PHASES = ("simulate", "render", "encode", "update")


def input_kind(observations: tuple[str, ...]) -> str:
    return "pixels" if "pixels" in observations else "features" if "features" in observations else "state"


# -- building blocks -------------------------------------------------------------------
def _frozen_encoder(ctx: RunContext):
    # Sized like RRL's (DAPG) encoder for the same profile, so SAC+RRL and RRL see the same features.
    from rrl_bench.algos.features import build_feature_encoder

    return build_feature_encoder(ctx.method.encoder, ctx.spec.encoder_weights, ctx.profile.image_size,
                                 device=ctx.device, seed=ctx.spec.seed)


def raw_space(ctx: RunContext) -> spaces.Dict:
    """The TaskEnv observation space at the run's image size (vector sizes from a pixel-free env)."""
    env = make(ctx.task.id, pixels=False)
    raw = dict(env.observation_space.spaces)
    env.close()
    raw["pixels"] = spaces.Box(0, 255, (len(ctx.task.cameras), ctx.profile.image_size, ctx.profile.image_size, 3),
                               np.uint8)
    return spaces.Dict(raw)


def make_view(ctx: RunContext, cfg: SacConfig, raw: spaces.Dict, encoder=None) -> ObservationView:
    return ObservationView(ctx.method.observations, raw, cfg.frame_stack, cfg.frame_size, encoder)


def _policy_kwargs(cfg: SacConfig, view: ObservationView, frozen: bool) -> dict:
    kwargs = {"net_arch": list(cfg.hidden), "log_std_bounds": cfg.log_std_bounds, "n_critics": 2}
    if view.stack_key == "pixels":
        kwargs["features_extractor_class"] = PixelExtractor
        kwargs["features_extractor_kwargs"] = {"crop_size": cfg.crop_size, "feature_dim": cfg.feature_dim,
                                               "n_filters": cfg.n_filters, "n_layers": cfg.n_layers, "frozen": frozen}
    else:
        kwargs["features_extractor_class"] = VectorExtractor
    return kwargs


def _new_model(ctx: RunContext, cfg: SacConfig, variant: Variant | str, view: ObservationView, vec_env,
               horizon: int) -> RadSAC:
    variant = VARIANTS[variant] if isinstance(variant, str) else variant  # benchmarks pass the name
    return RadSAC(
        RadPolicy, vec_env, learning_rate=cfg.lr, buffer_size=cfg.buffer_size, learning_starts=cfg.learning_starts,
        batch_size=cfg.batch_size, tau=cfg.critic_tau, gamma=cfg.gamma, train_freq=1,
        gradient_steps=cfg.gradient_steps, ent_coef=f"auto_{cfg.init_temperature}", target_entropy="auto",
        replay_buffer_class=FrameReplayBuffer,
        replay_buffer_kwargs={"stack_key": view.stack_key, "frame_stack": cfg.frame_stack,
                              "crop_size": cfg.crop_size if variant.crop else None,
                              "min_episode_length": horizon, "seed": ctx.spec.seed},
        policy_kwargs=_policy_kwargs(cfg, view, frozen=variant.frozen == "rad"),
        actor_update_freq=cfg.actor_update_freq, target_update_freq=cfg.target_update_freq,
        encoder_tau=cfg.encoder_tau, alpha_lr=cfg.alpha_lr, alpha_beta=cfg.alpha_beta,
        contrastive_steps=cfg.contrastive_steps if variant.contrastive else 0, update_every=cfg.train_freq,
        seed=ctx.spec.seed, device=ctx.device, verbose=0)


# -- Fixed RAD Encoder: where the frozen encoder comes from -----------------------------------
def fixed_rad_weights(ctx: RunContext) -> tuple[dict | None, dict]:
    """(encoder state dict or None for a random one, provenance)."""
    weights = str(ctx.spec.encoder_weights)
    if weights == "random":
        return None, {"weights": "random", "seed": ctx.spec.seed}
    # "none" (what suites record for encoder-free methods) and "imagenet" (RunSpec's default)
    # both mean the method's own source; anything else is a file.
    if weights not in ("none", "imagenet"):
        path = Path(weights).expanduser()
        if not path.is_file():
            raise FileNotFoundError(f"Fixed RAD Encoder: encoder weights file {path} does not exist")
        return torch.load(path, weights_only=True), {"weights": "file", "source": str(path)}
    spec = ctx.rad_source or fixed_rad_source(ctx.spec)
    path = Checkpointer(ctx.store.run_dir(spec) / "train").latest("final")
    if path is None:  # the driver trains it first (rrl_bench.run.shared_inputs), never a trainer
        raise FileNotFoundError(f"Fixed RAD Encoder: the source run {spec.label} ({spec.run_id}) has not finished "
                                f"training in {ctx.store.root}; prepare it first (rrl_bench.run.shared_inputs)")
    return torch.load(path / "encoder.pt", weights_only=True), {
        "weights": "rad", "source_run": spec.run_id, "source_task": spec.task}


def fixed_rad_source(spec):
    """The RAD run whose encoder a Fixed RAD Encoder run freezes: same seed, profile, encoder
    weights and code version, on FIXED_RAD_SOURCE's task."""
    task_id, method_id = FIXED_RAD_SOURCE
    return replace(spec, task=task_id, method=method_id)


def needs_rad_source(method, encoder_weights: str) -> bool:
    """Whether a run of this method reads a RAD source run (a random or file encoder does not)."""
    variant = VARIANTS.get(method.option("variant")) if method.algorithm == "sac" else None
    return variant is not None and variant.frozen == "rad" and str(encoder_weights) in ("none", "imagenet")


def _install_encoder(model: RadSAC, state: dict | None) -> None:
    extractor, target = model.critic.features_extractor, model.critic_target.features_extractor
    if state is not None:
        have = extractor.encoder.convs[0].in_channels
        want = state["convs.0.weight"].shape[1]
        if have != want:
            raise ValueError(f"Fixed RAD Encoder: the source encoder takes {want} input channels, this task's "
                             f"frame stack has {have} (different camera count or frame stack)")
        extractor.encoder.load_state_dict(state)
    target.encoder.load_state_dict(extractor.encoder.state_dict())


# -- the run loop's bookkeeping ----------------------------------------------------------
@dataclass
class LoopState:
    """The run loop's state, saved as state.json in each checkpoint (the keys older
    checkpoints have; `config` is new, `summary` only in final checkpoints)."""
    episode: int = 0  # the train env's episode counter
    episodes: int = 0  # episodes logged in curve rows
    rows: list = field(default_factory=list)  # the learning curve
    pending: list = field(default_factory=list)  # finished episodes not in a row yet
    last_row: int = 0  # env steps at the last curve row
    last_ckpt: int = 0  # env steps at the last periodic checkpoint
    seconds_base: dict = field(default_factory=dict)  # seconds of earlier processes and the demo pre-fill
    row_totals: dict = field(default_factory=dict)  # cumulative seconds at the last row
    demos: dict | None = None  # the demo pre-fill's record
    rad_source: dict | None = None  # where a Fixed RAD Encoder's frozen encoder came from
    config: dict | None = None  # the SacConfig trained under (older checkpoints: none, taken as they are)
    summary: dict | None = None

    @classmethod
    def load(cls, path: Path) -> "LoopState":
        saved = Checkpointer.state(path)
        return cls(**{f.name: saved[f.name] for f in fields(cls) if f.name in saved})

    def to_json(self) -> dict:
        out = asdict(self)
        if out["summary"] is None:  # periodic checkpoints never had one
            del out["summary"]
        return out


class RunCallback(BaseCallback):
    """At episode ends: learning-curve rows and periodic checkpoints."""

    def __init__(self, ctx: RunContext, cfg: SacConfig, ckpt: Checkpointer, train_env: SacTrainEnv,
                 state: LoopState):
        super().__init__()
        self.ctx, self.cfg, self.ckpt, self.env, self.s = ctx, cfg, ckpt, train_env, state
        self.curve = Curve(ctx, cfg.total_steps, rows=state.rows)
        self._ended = False
        self._t0 = time.perf_counter()  # before learn(): its first env reset already renders

    def totals(self) -> dict:
        """Cumulative seconds per phase (and wall) over the whole run, resumes and demo replay
        included; rows report the difference to the previous row's totals."""
        live = {**self.env.seconds, "wall": time.perf_counter() - self._t0}  # this process only
        base = self.s.seconds_base  # earlier processes, and the demo pre-fill
        out = {k: base.get(k, 0.0) + live.get(k, 0.0) for k in ("simulate", "render", "encode", "wall")}
        out["update"] = self.model.update_seconds  # saved with the model, so already cumulative
        return out

    def _on_step(self) -> bool:
        self._ended = self._ended or bool(np.any(self.locals["dones"]))
        return True

    def _on_rollout_start(self) -> None:
        if self._ended:
            self._ended = False
            self._boundary(final=False)

    def _on_training_end(self) -> None:
        self._boundary(final=True)

    def _boundary(self, final: bool) -> None:
        steps = int(self.model.num_timesteps)
        self.s.pending += self.env.finished
        self.env.finished = []
        if self.s.pending and (final or steps - self.s.last_row >= self.cfg.log_every):
            self._row(steps)
        if not final and steps - self.s.last_ckpt >= self.cfg.checkpoint_every:
            self.s.last_ckpt = steps
            self.save_periodic()

    def _row(self, steps: int) -> None:
        eps, task = self.s.pending, self.ctx.task
        totals = self.totals()
        self.s.episodes += len(eps)
        row = {"env_steps": steps, "sim_steps": steps * task.action_repeat, "episodes": self.s.episodes,
               "return": round(float(np.mean([e["return"] for e in eps])), 6),
               "success": (round(100.0 * float(np.mean([episode_success(task, e["goal_steps"]) for e in eps])), 3)
                           if task.metric == "success" else ""),
               "updates": int(self.model._n_updates),
               **deltas(totals, self.s.row_totals, keys=(*PHASES, "wall"), suffix="_s")}
        self.s.row_totals = totals
        self.s.pending, self.s.last_row = [], steps
        self.curve.add(row, steps)

    def save_periodic(self) -> None:
        # The env was just reset for the next episode, which has no steps yet: a resume resets it again.
        base = {k: v for k, v in self.totals().items() if k != "update"}
        state = replace(self.s, episode=self.env.episode - 1, seconds_base=base)
        self.ckpt.save("periodic", int(self.model.num_timesteps), self.model, state.to_json(),
                       buffer=self.model.replay_buffer)


# -- the agent ------------------------------------------------------------------------------
class SacAgent:
    def __init__(self, policy, view: ObservationView, provenance: dict):
        self.policy, self.view, self._provenance = policy, view, provenance
        self.needs_pixels = view.needs_pixels
        self.policy.set_training_mode(False)

    def episodes(self, episode_seeds: list[int]):
        """The act function for one batch of new episodes: its own frame stacks, so batches
        may interleave (the overlapped evaluation layout)."""
        view = self.view.fork()

        def act(obs: dict[str, np.ndarray]) -> np.ndarray:
            actions, _ = self.policy.predict(view.observe(obs), deterministic=True)
            return np.asarray(actions, dtype=np.float32).reshape(len(next(iter(obs.values()))), -1)
        return act

    def provenance(self) -> dict:
        return dict(self._provenance)

    def export(self, path, meta: dict | None = None):
        """Write the kept policy (rrl_bench.algos.artifact): the actor (with the conv encoder it
        reads), the view's frame stack and shapes, the action bounds and the resolved config; not
        the critics, their projection head, the temperature or any optimiser."""
        from rrl_bench.algos import artifact

        actor, view = self.policy.actor, self.view
        state = actor.state_dict()
        if actor.head is not None:  # the actor reads the convolutions through its own head
            state = {k: v for k, v in state.items() if not k.startswith(_CRITIC_HEAD)}
        n_cams = None
        if view.stack_key == "pixels":
            n_cams = view.item_shape[0] // 3
        elif view.stack_key == "features":
            n_cams = view.item_shape[0] // view.encoder.feature_dim
        space = self.policy.action_space
        info = {"family": "sac", "stack_key": view.stack_key, "vector_keys": list(view.vector_keys),
                "vector_shapes": {k: list(view.space[k].shape) for k in view.vector_keys},
                "frame_stack": view.frame_stack, "frame_size": view.frame_size, "n_cams": n_cams,
                "config": self._provenance["config"], "variant": self._provenance["variant"],
                "provenance": self.provenance()}
        tensors = {**artifact.prefixed("actor", state), "action/low": torch.as_tensor(space.low),
                   "action/high": torch.as_tensor(space.high)}
        if view.encoder is not None:
            info["encoder"], enc_tensors = artifact.encoder_part(view.encoder)
            tensors.update(enc_tensors)
        return artifact.write(path, tensors, {**(meta or {}), **info})


_CRITIC_HEAD = "features_extractor.encoder.head."  # the critic's projection: training only


def from_artifact(tensors: dict, meta: dict, device: str = "cpu") -> SacAgent:
    """The agent a kept policy holds (see SacAgent.export)."""
    from rrl_bench.algos import artifact

    cfg = SacConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in meta["config"].items()})
    encoder = artifact.rebuild_encoder(meta["encoder"], tensors, device) if meta.get("encoder") else None
    raw = {k: spaces.Box(-np.inf, np.inf, tuple(shape), np.float32) for k, shape in meta["vector_shapes"].items()}
    if meta["stack_key"] is not None:  # the view reads the camera count only
        raw["pixels"] = spaces.Box(0, 255, (meta["n_cams"], 1, 1, 3), np.uint8)
    keys = tuple(k for k in (meta["stack_key"], *meta["vector_keys"]) if k)
    view = ObservationView(keys, spaces.Dict(raw), meta["frame_stack"], meta["frame_size"], encoder)
    low, high = tensors["action/low"].numpy(), tensors["action/high"].numpy()
    action_space = spaces.Box(low, high, dtype=low.dtype)
    with torch.random.fork_rng(devices=[]):  # the critics' init draws from torch's global RNG
        policy = RadPolicy(view.space, action_space, lambda _: 0.0,
                           **_policy_kwargs(cfg, view, frozen=VARIANTS[meta["variant"]].frozen == "rad"))
    missing, unexpected = policy.actor.load_state_dict(artifact.unprefixed("actor", tensors), strict=False)
    dropped = policy.actor.head is not None
    if unexpected or any(not (dropped and k.startswith(_CRITIC_HEAD)) for k in missing):
        raise artifact.PolicyFileError(f"the policy file's actor does not fit its recorded shapes "
                                       f"({len(missing)} missing, {len(unexpected)} unexpected keys)")
    return SacAgent(policy.to(device), view, meta["provenance"])


def _encoder_provenance(variant: Variant, encoder, model: RadSAC | None, rad_source: dict | None) -> dict:
    if variant.frozen == "features":
        return dict(encoder.weights_id)
    if variant.kind == "state":
        return {"encoder": None, "weights": None}
    from rrl_bench.encoders.weights import state_sha256

    enc = model.policy.encoder
    prov = {"encoder": "rad-conv", "sha256": state_sha256(enc.state_dict())}
    prov.update(rad_source or {"weights": "trained end to end (critic loss" +
                              (" + CURL warm-up)" if variant.contrastive else ")")})
    return prov


# -- entry point ----------------------------------------------------------------------------
def train(ctx: RunContext, overrides: dict | None = None) -> SacAgent:
    """Train (or resume, or load) the run; `overrides` replace SacConfig fields for
    benchmarks and are not part of the run's hash: use a store of their own."""
    name = ctx.method.option("variant")
    if name not in VARIANTS:
        raise ValueError(f"method {ctx.method.id!r}: option variant must be one of {tuple(VARIANTS)}, got {name!r}")
    variant, kind = VARIANTS[name], input_kind(ctx.method.observations)
    if (variant.kind == "pixels") != (kind == "pixels"):
        raise ValueError(f"method {ctx.method.id!r}: variant {name!r} does not fit observations "
                         f"{ctx.method.observations}")
    cfg = config_for(ctx.profile.name, ctx.task, kind, **(overrides or {}))
    # one trainer per run directory (the driver may train a Fixed RAD Encoder's source RAD run
    # while another command on the store schedules that run too); the lock dies with the process
    with locked(ctx.train_dir / "trainer"):
        return _train(ctx, variant, cfg)


def _train(ctx: RunContext, variant: Variant, cfg: SacConfig) -> SacAgent:
    # One thread unless the executor gives the run a share (ctx.threads): with other jobs on a
    # 2-core machine, 2 torch threads made SAC updates ~40x slower; idle, they speed an 84 px
    # conv update ~1.7x (README: SAC baselines).
    torch.set_num_threads(ctx.threads or 1)
    encoder = _frozen_encoder(ctx) if variant.frozen == "features" else None
    raw = raw_space(ctx)
    view = make_view(ctx, cfg, raw, encoder)
    horizon = ctx.profile.horizon(ctx.task.horizon)
    ckpt = Checkpointer(ctx.train_dir)
    base_prov = {"algorithm": f"sac (stable-baselines3 {stable_baselines3.__version__})", "variant": variant.name,
                 "frame_stack": cfg.frame_stack if view.stack_key else None, "config": cfg.as_dict()}

    final = ckpt.latest("final")
    if final is not None:
        state = _checked_state(final, cfg)
        model = RadSAC.load(final / "model.zip", device=ctx.device, buffer_size=1)
        prov = {**_encoder_provenance(variant, encoder, model, state.rad_source), **base_prov, **state.summary}
        return SacAgent(model.policy, make_view(ctx, cfg, raw, encoder), prov)

    periodic = ckpt.latest("periodic")
    state = _checked_state(periodic, cfg) if periodic is not None else LoopState(config=config_record(cfg))
    if variant.frozen == "rad" and periodic is None:  # a resumed model already holds the frozen encoder
        rad_weights, state.rad_source = fixed_rad_weights(ctx)
    train_env = SacTrainEnv(make(**ctx.env_kwargs(pixels=view.needs_pixels)), view, ctx.spec.seed,
                            episode=state.episode)
    vec_env = DummyVecEnv([lambda: train_env])
    try:
        if periodic is not None:
            model = RadSAC.load(periodic / "model.zip", env=vec_env, device=ctx.device)
            model.replay_buffer.load(periodic / "buffer")
            Checkpointer.restore_rng(periodic, model)
        else:
            model = _new_model(ctx, cfg, variant, view, vec_env, horizon)
            if variant.frozen == "rad":
                _install_encoder(model, rad_weights)
            if variant.demos and ctx.method.demos and ctx.task.family != "dmc":  # DMC has no expert demonstrations
                state.demos = _prefill(ctx, cfg, view, model.replay_buffer, horizon, state.seconds_base)
        callback = RunCallback(ctx, cfg, ckpt, train_env, state)
        model.learn(total_timesteps=cfg.total_steps - model.num_timesteps, callback=callback,
                    reset_num_timesteps=periodic is None, log_interval=None)
        state.summary = {"env_steps": int(model.num_timesteps), "updates": int(model._n_updates),
                         "replay_buffer_bytes": model.replay_buffer.nbytes(), "demos": state.demos,
                         "contrastive_steps": model.contrastive_done,
                         "contrastive_loss_first_last": _first_last(model.contrastive_losses),
                         "flops": training_flops(model, view, cfg)}
        ckpt.save("final", int(model.num_timesteps), model, state.to_json(), encoder=model.policy.encoder)
    finally:
        vec_env.close()
    prov = {**_encoder_provenance(variant, encoder, model, state.rad_source), **base_prov, **state.summary}
    return SacAgent(model.policy, make_view(ctx, cfg, raw, encoder), prov)


def _checked_state(path: Path, cfg: SacConfig) -> LoopState:
    """A checkpoint's loop state, refused if it was trained under another SacConfig."""
    state = LoopState.load(path)
    check_config(path, state.config, cfg, "SAC")
    state.config = config_record(cfg)  # older checkpoints carry none: later ones record it
    return state


def training_flops(model: RadSAC, view: ObservationView, cfg: SacConfig) -> dict:
    """FLOPs the run spent learning (torch's FlopCounterMode: convolutions and matmuls): every
    update (CURL warm-up included, counted on the real update code), plus one policy forward
    per env step after the random warm-up steps, counted on one observation. Frozen-encoder
    features (SAC+RRL) are counted as their encoder's forward per frame and camera."""
    from torch.utils.flop_counter import FlopCounterMode

    steps = int(model.num_timesteps)
    obs = {k: np.zeros(sp.shape, sp.dtype) for k, sp in view.space.spaces.items()}
    with torch.no_grad(), FlopCounterMode(display=False) as counter:
        model.policy.predict(obs, deterministic=True)
    act = counter.get_total_flops()
    if view.stack_key == "features":
        act += (view.encoder.flops_per_image or 0) * (view.item_shape[0] // view.encoder.feature_dim)
    updates = model.update_flops()
    acting_steps = max(0, steps - cfg.learning_starts)
    total = None if updates is None else updates + act * acting_steps
    return {"updates": updates, "contrastive": model.flops.get("contrastive"), "act_per_step": act,
            "acting_steps": acting_steps, "total": total,
            "per_env_step": None if total is None or not steps else total / steps}


def _prefill(ctx: RunContext, cfg: SacConfig, view: ObservationView, buffer, horizon: int, seconds: dict) -> dict:
    if ctx.method.reward != "sparse" and ctx.task.family == "adroit":
        raise ValueError(f"{ctx.method.id}: demos carry the sparse reward; reward={ctx.method.reward!r} would mix "
                         "two rewards in one buffer")
    t0 = time.perf_counter()
    demos = sac_demos.load_demos(ctx, cfg.n_demos)
    load_s = time.perf_counter() - t0
    env = ctx.env_kwargs(pixels=True)
    render = {k: env[k] for k in ("condition", "image_size", "shadow_size")}
    t1 = time.perf_counter()
    info = sac_demos.prefill(buffer, view, demos, horizon, render, seconds)
    seconds["wall"] = seconds.get("wall", 0.0) + time.perf_counter() - t1  # the first curve row carries it
    return {**info, "source": demos.provenance(), "load_s": round(load_s, 3)}


def _first_last(losses: list[float]) -> list[float] | None:
    if not losses:
        return None
    k = max(1, len(losses) // 10)
    return [round(float(np.mean(losses[:k])), 4), round(float(np.mean(losses[-k:])), 4)]

