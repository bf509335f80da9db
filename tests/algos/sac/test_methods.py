"""SAC-family methods end to end at the smoke profile: curves, provenance, demos, resume, Fixed RAD."""
from __future__ import annotations

import csv
import json
import tempfile

import numpy as np
import pytest
import torch
from gymnasium import spaces

import rrl_bench
from rrl_bench.core.context import RunContext
from rrl_bench.algos.sac import trainer as sac
from rrl_bench.algos.sac.buffer import FrameReplayBuffer
from rrl_bench.algos.sac.checkpoint import Checkpointer
from rrl_bench.algos.sac.demos import prefill
from rrl_bench.algos.sac.learner import RadSAC
from rrl_bench.algos.sac.obs import ObservationView, resize_frames
from rrl_bench.demos.format import DemoSet
from rrl_bench.demos.generate import rollout
from rrl_bench.demos.replay import render_demos
from rrl_bench.run import shared_inputs
from rrl_bench.run.evaluate import evaluate
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.tasks import get_task

SMOKE = PROFILES["smoke"]
CURVE_COLUMNS = ["env_steps", "sim_steps", "episodes", "return", "success", "updates",
                 "simulate_s", "render_s", "encode_s", "update_s", "wall_s"]


def _ctx(root, task: str, method: str) -> RunContext:
    # As the executor expands suites: "none" for methods without a frozen encoder (for Fixed
    # RAD Encoder: "the encoder of the RAD run on cartpole"); SAC+RRL on random ResNet
    # weights here (no ImageNet download in CI).
    weights = "random" if get_method(method).encoder else "none"
    spec = RunSpec(task, method, 0, "smoke", encoder_weights=weights)
    store = RunStore(root)
    return RunContext(spec, get_method(method), get_task(task), SMOKE, store.begin(spec))


def _curve(ctx: RunContext) -> list[dict]:
    with open(ctx.train_dir / "curve.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def cartpole_store(tmp_path_factory):
    """A store where Fixed RAD Encoder ran on cartpole, its source RAD run prepared first as a shared input."""
    root = tmp_path_factory.mktemp("cartpole")
    ctx = _ctx(root, "dmc/cartpole-swingup", "Fixed RAD Encoder")
    shared_inputs.prepare([ctx.spec], root, progress=False)
    sac.train(ctx)
    return root


CASES = [("dmc/cartpole-swingup", m) for m in ("FERM", "RAD", "SAC+RRL", "State SAC", "Fixed RAD Encoder")] + [
    ("adroit/door", "FERM")] + [
    pytest.param("adroit/door", m, marks=pytest.mark.slow) for m in ("RAD", "SAC+RRL", "State SAC")]


@pytest.mark.parametrize("task,method", CASES)
def test_method_trains_writes_curve_and_evaluates(tmp_path, cartpole_store, task, method, monkeypatch):
    # RAD and Fixed RAD on cartpole were trained by the fixture; train() loads their final checkpoints
    root = cartpole_store if task == "dmc/cartpole-swingup" and "RAD" in method else tmp_path
    ctx = _ctx(root, task, method)
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    agent = sac.train(ctx)
    assert list(scratch.iterdir()) == []  # no SB3-<date> log folder per run
    rows = _curve(ctx)
    assert list(rows[0]) == CURVE_COLUMNS
    steps = [int(r["env_steps"]) for r in rows]
    assert steps == sorted(steps) and steps[-1] == 200  # smoke: 200 env steps, rows at episode ends
    assert int(rows[-1]["updates"]) == 200 - 40  # one update per step after the 40 random ones
    assert all(float(r[f"{p}_s"]) >= 0 for r in rows for p in sac.PHASES)
    assert sum(float(r["update_s"]) for r in rows) > 0
    if task.startswith("adroit"):
        assert all(0 <= float(r["success"]) <= 100 for r in rows)
    else:
        assert all(r["success"] == "" for r in rows) and int(rows[-1]["sim_steps"]) == 200 * 8
    if agent.needs_pixels:
        assert sum(float(r["render_s"]) for r in rows) > 0
    prov = agent.provenance()
    assert prov["variant"] == get_method(method).option("variant") and prov["env_steps"] == 200
    if method == "SAC+RRL":
        assert prov["encoder"] == "resnet34" and prov["weights"] == "random" and len(prov["sha256"]) == 64
        assert prov["frame_stack"] == 3
    flops = prov["flops"]  # counted on the real update code: every update costs, FERM's CURL warm-up too
    assert flops["act_per_step"] > 0 and flops["updates"] > 0 and flops["total"] > flops["updates"]
    assert flops["per_env_step"] == pytest.approx(flops["total"] / prov["env_steps"])
    assert (flops["contrastive"] or 0) > 0 if method == "FERM" else flops["contrastive"] is None
    if method == "FERM":
        assert prov["contrastive_steps"] == 10
        if task == "adroit/door":  # demos pre-filled (DMC has no expert)
            assert prov["demos"]["episodes"] == 2 and prov["demos"]["transitions"] == 2 * 20
        else:
            assert prov["demos"] is None
    # the harness's evaluator drives the agent: several envs in lockstep, finite returns
    result = evaluate(agent, ctx.task, "clean", 2, SMOKE)
    assert result["n_episodes"] == 2 and np.isfinite(result["mean_return"])
    # deterministic actions: the same observations in a new batch of episodes give the same actions
    obs = _random_obs(ctx, n=2)
    first = agent.episodes([0, 1])(obs)
    assert first.shape == (2, agent.policy.action_space.shape[0]) and np.array_equal(first, agent.episodes([0, 1])(obs))
    assert np.abs(first).max() <= 1.0


def _random_obs(ctx: RunContext, n: int) -> dict:
    """A batch of TaskEnv-shaped observations (no simulator needed)."""
    rng = np.random.default_rng(0)
    space = sac.raw_space(ctx)
    return {k: (rng.integers(0, 256, (n, *sp.shape), dtype=np.uint8) if sp.dtype == np.uint8 else
                rng.normal(size=(n, *sp.shape)).astype(sp.dtype)) for k, sp in space.spaces.items()}


@pytest.mark.ci  # ~10 s (trains FERM); .ci/run runs it on every landing
def test_frame_stacks_of_interleaved_episode_batches_stay_apart(tmp_path):
    """The overlapped evaluation layout steps two batches in turn: each keeps its own stacks,
    so the scores and every episode equal the simple layout's."""
    from dataclasses import replace

    from rrl_bench.envs.lockstep import Layout

    ctx = _ctx(tmp_path, "adroit/door", "FERM")
    agent = sac.train(ctx)
    a, b = agent.episodes([0]), agent.episodes([1])
    obs = _random_obs(ctx, n=1)
    other = _random_obs(ctx, n=1) | {"pixels": np.zeros_like(obs["pixels"])}
    a(obs)
    b(other)  # another batch's frames must not enter a's stack
    second = a(obs)
    alone = agent.episodes([0])
    alone(obs)
    assert np.array_equal(second, alone(obs))
    profile = replace(SMOKE, horizon_cap=3)
    runs = [evaluate(agent, ctx.task, "object-color", 4, profile, max_envs=2, layout=layout)
            for layout in (Layout("simple", 0), Layout("overlapped", 2, 1))]
    assert runs[0]["episodes"] == runs[1]["episodes"] and runs[1]["sampler"]["kind"] == "overlapped"


def test_finished_run_is_loaded_not_retrained(tmp_path, monkeypatch):
    ctx = _ctx(tmp_path, "dmc/cartpole-swingup", "State SAC")
    first = sac.train(ctx)
    obs = _random_obs(ctx, n=3)
    monkeypatch.setattr(RadSAC, "learn", lambda *a, **k: pytest.fail("a finished run must not train again"))
    again = sac.train(ctx)
    assert np.array_equal(first.episodes([0, 1, 2])(obs), again.episodes([0, 1, 2])(obs))
    assert again.provenance()["env_steps"] == 200


def _params(agent) -> dict:
    return {k: v.clone() for k, v in agent.policy.state_dict().items()}


def test_resume_after_kill_continues_and_matches(tmp_path, cartpole_store, monkeypatch):
    """A run killed right after its first checkpoint resumes from it and ends where an
    uninterrupted run ends: same curve (but timings) and the same final networks."""
    straight = _ctx(cartpole_store, "dmc/cartpole-swingup", "RAD")  # trained uninterrupted by the fixture
    ref = sac.train(straight)

    ctx = _ctx(tmp_path, "dmc/cartpole-swingup", "RAD")
    real_save = Checkpointer.save

    def save_then_die(self, kind, *args, **kwargs):
        path = real_save(self, kind, *args, **kwargs)
        if kind == "periodic":
            raise KeyboardInterrupt("killed after a checkpoint")
        return path

    monkeypatch.setattr(Checkpointer, "save", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        sac.train(ctx)
    ckpt = Checkpointer(ctx.train_dir)
    assert ckpt.latest("periodic") is not None and ckpt.latest("final") is None
    assert (ckpt.latest("periodic") / "buffer" / "frames.npy").exists()
    killed_rows = len(_curve(ctx))
    monkeypatch.setattr(Checkpointer, "save", real_save)

    resumed = sac.train(ctx)
    rows, ref_rows = _curve(ctx), _curve(straight)
    assert len(rows) > killed_rows
    keep = ["env_steps", "episodes", "return", "success", "updates"]
    assert [{k: r[k] for k in keep} for r in rows] == [{k: r[k] for k in keep} for r in ref_rows]
    a, b = _params(ref), _params(resumed)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert ckpt.latest("periodic") is None  # superseded by the final one (buffers are big)


def test_fixed_rad_encoder_trains_source_and_stays_frozen(cartpole_store):
    ctx = _ctx(cartpole_store, "dmc/cartpole-swingup", "Fixed RAD Encoder")
    agent = sac.train(ctx)  # trained by the fixture; loaded here
    prov = agent.provenance()
    source = RunSpec("dmc/cartpole-swingup", "RAD", 0, "smoke", encoder_weights="none")
    assert prov["weights"] == "rad" and prov["source_run"] == source.run_id
    store = RunStore(cartpole_store)
    assert "for Fixed RAD Encoder run" in store.status(source)["note"]  # trained by shared_inputs.prepare
    source_final = Checkpointer(store.run_dir(source) / "train").latest("final")
    rad_encoder = torch.load(source_final / "encoder.pt", weights_only=True)
    fixed = agent.policy.critic.features_extractor.encoder.state_dict()
    assert all(torch.equal(rad_encoder[k], fixed[k]) for k in rad_encoder)  # frozen through training
    target = agent.policy.critic_target.features_extractor.encoder.state_dict()
    assert all(torch.equal(rad_encoder[k], target[k]) for k in rad_encoder)
    # ... while the networks on top of it were updated, reading the frozen encoder's output
    assert int(_curve(ctx)[-1]["updates"]) == 160
    assert agent.policy.actor.head is None


def test_fixed_rad_encoder_rejects_other_camera_counts(cartpole_store):
    # relocate renders 3 cameras: the cartpole encoder's input layer cannot take them
    ctx = _ctx(cartpole_store, "adroit/relocate", "Fixed RAD Encoder")
    with pytest.raises(ValueError, match="input channels"):
        sac.train(ctx)


class _RandomExpert:
    name, version = "test.random", "1"

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)

    def reset(self, env):
        pass

    def act(self, env):
        return self.rng.uniform(-1, 1, env.action_space.shape)


def test_demo_prefill_puts_every_demo_transition_in_the_buffer():
    env = rrl_bench.make("adroit/door", pixels=False, horizon=10)
    episodes = tuple(rollout(env, _RandomExpert(s), seed=100 + s) for s in range(2))
    env.close()
    demos = DemoSet("adroit/door", 10, {"kind": "test"}, episodes)
    raw = spaces.Dict({"pixels": spaces.Box(0, 255, (1, 48, 48, 3), np.uint8),
                       "proprio": spaces.Box(-np.inf, np.inf, (24,), np.float32)})
    view = ObservationView(("pixels", "proprio"), raw, frame_stack=3, frame_size=32)
    buffer = FrameReplayBuffer(100, view.space, spaces.Box(-1, 1, (28,)), device="cpu", stack_key="pixels",
                               frame_stack=3, crop_size=28, min_episode_length=8)
    render = {"condition": "clean", "image_size": 48, "shadow_size": 0}
    seconds = {}
    info = prefill(buffer, view, demos, horizon=8, render_kwargs=render, seconds=seconds)
    assert info == {"episodes": 2, "transitions": 16} and buffer.size() == 16  # cut at the run's horizon
    assert seconds["render"] > 0
    frames: dict[int, list] = {}
    for b in render_demos(demos, **render, verify_state=False):
        frames.setdefault(b.episode, []).append(b.frames)
    row = 0
    for i, ep in enumerate(demos.episodes):
        items = resize_frames(np.concatenate(frames[i]), 32)  # what a live env's view would store
        for t in range(8):
            stack = lambda u: np.concatenate([items[max(0, u - j)] for j in (2, 1, 0)])  # noqa: E731
            assert np.array_equal(buffer.gather(buffer.obs_frames[row:row + 1])[0], stack(t))
            assert np.array_equal(buffer.gather(buffer.next_frames[row:row + 1])[0], stack(t + 1))
            assert np.array_equal(buffer.actions[row], ep.actions[t])
            assert buffer.rewards[row] == np.float32(ep.rewards[t])
            assert np.array_equal(buffer.vectors["proprio"][row], ep.proprio[t])
            assert np.array_equal(buffer.next_vectors["proprio"][row], ep.proprio[t + 1])
            row += 1
    assert buffer.frames_written == 2 * 9  # each demo frame stored once


def test_a_checkpoint_from_another_config_is_refused(tmp_path):
    ctx = _ctx(tmp_path, "dmc/cartpole-swingup", "State SAC")
    sac.train(ctx)
    with pytest.raises(ValueError, match=r"another SAC config \(batch_size 16 -> 8\); remove .*train"):
        sac.train(ctx, overrides={"batch_size": 8})
    # a checkpoint from before configs were saved is taken as it is
    final = Checkpointer(ctx.train_dir).latest("final")
    state = Checkpointer.state(final)
    del state["config"]
    (final / "state.json").write_text(json.dumps(state))
    assert sac.train(ctx, overrides={"batch_size": 8}).provenance()["env_steps"] == 200


def test_fixed_rad_encoder_without_its_source_fails_with_one_line(tmp_path):
    ctx = _ctx(tmp_path, "dmc/cartpole-swingup", "Fixed RAD Encoder")
    assert shared_inputs.shared_inputs(ctx.spec) == [shared_inputs.RadSourceInput(shared_inputs.rad_source_spec(ctx.spec))]
    with pytest.raises(FileNotFoundError, match="source run dmc/cartpole-swingup RAD s0 .* has not finished"):
        sac.train(ctx)
    assert not RunStore(tmp_path).run_dir(sac.fixed_rad_source(ctx.spec)).exists()  # no trainer trains another run
