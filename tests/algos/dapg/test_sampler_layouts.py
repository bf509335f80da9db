"""Sampler layouts: the overlapped layout gives the simple layout's paths; worker failures are one error."""
import os
from dataclasses import replace as dataclasses_replace
import signal

import numpy as np
import pytest

from rrl_bench.envs import lockstep
from rrl_bench.algos.dapg.observations import ObservationPipeline
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.dapg.sampler import LockstepSampler
from rrl_bench.algos.dapg.trainer import probe_obs_dim
from rrl_bench.algos.features import build_feature_encoder
from rrl_bench.envs.lockstep import EnvWorkerError, Layout
from rrl_bench.core.context import sampler_from_env, threads_from_env
from rrl_bench.core.methods import MethodSpec

TASK = "adroit/door"
KWARGS = dict(task_id=TASK, image_size=32, shadow_size=0, horizon=4)


@pytest.fixture(scope="module")
def pipeline():
    enc = build_feature_encoder("resnet18", "random", 32)
    return ObservationPipeline(MethodSpec("t", "", "dapg", ("features", "proprio"), encoder="resnet18"), enc)


def _explore(policy):
    def act(x, rngs, n):
        mu = policy.act(x[:n], rng=None)
        return mu + np.stack([r.standard_normal(mu.shape[1]) for r in rngs]).astype(np.float32)
    return act


def _sample(layout, pipeline, n_paths, n_envs=2):
    sampler = LockstepSampler(KWARGS, n_envs, layout=layout)
    try:
        policy = GaussianMLP(probe_obs_dim(KWARGS, pipeline), 28, (8, 8), seed=0)
        paths = sampler.sample(n_paths, _explore(policy), pipeline, seed=3, iteration=1)
        return paths, sampler.times.as_dict(), sampler.describe()
    finally:
        sampler.close()


def test_overlapped_layout_gives_the_simple_layouts_paths(pipeline):
    # 5 paths on 2 envs: three chunks, the last one partial (an idle slot replays an episode)
    simple, _, d_simple = _sample(Layout("simple", 0), pipeline, 5)
    overlapped, times, d_over = _sample(Layout("overlapped", 2, 1), pipeline, 5)
    with_workers, _, _ = _sample(Layout("simple", 2, 0), pipeline, 5)
    assert d_simple["groups"] == 1 and d_over["groups"] == 2 and d_over["envs_per_worker"] == 2
    assert len(simple) == len(overlapped) == len(with_workers) == 5
    for a, b, c in zip(simple, overlapped, with_workers):
        for other in (b, c):
            assert np.array_equal(a.obs, other.obs)  # features of bit-identical frames
            assert np.array_equal(a.actions, other.actions)
            assert np.array_equal(a.rewards, other.rewards)
            assert np.array_equal(a.goals, other.goals) and a.terminated == other.terminated
    assert times["render_s"] > 0 and times["encode_s"] > 0  # counted in the workers too
    assert len({p.obs.tobytes() for p in simple}) == 5  # the paths differ from each other


def test_a_worker_that_cannot_build_its_env_is_one_clear_error():
    with pytest.raises(EnvWorkerError, match=r"env worker 0 .* failed during start: UnknownTaskError"):
        lockstep.LockstepPool(dict(KWARGS, task_id="adroit/nope"), 2, groups=2, workers=2)


def test_a_worker_that_dies_mid_run_is_one_clear_error(pipeline):
    sampler = LockstepSampler(KWARGS, 2, layout=Layout("overlapped", 2, 1))
    try:
        policy = GaussianMLP(probe_obs_dim(KWARGS, pipeline), 28, (8, 8), seed=0)
        os.kill(sampler.pool.procs[1].pid, signal.SIGKILL)
        with pytest.raises(EnvWorkerError, match=r"env worker 1 \(pid \d+\) died during .*exit code -9"):
            sampler.sample(4, _explore(policy), pipeline, seed=0, iteration=0)
        assert sampler.pool.closed and not any(p.is_alive() for p in sampler.pool.procs)
    finally:
        sampler.close()


def test_an_exception_in_a_worker_step_names_it_and_keeps_its_traceback():
    pool = lockstep.LockstepPool(KWARGS, 2, groups=1, workers=1)
    try:
        pool.call(0, "reset", [0, 1])
        with pytest.raises(EnvWorkerError, match="failed during command: ValueError") as info:
            pool.call(0, "step", [np.zeros(3), np.zeros(3)])  # wrong action size
        assert any("worker traceback" in note for note in info.value.__notes__)
    finally:
        pool.close()


def test_layout_choice_from_cores_and_the_environment(monkeypatch):
    monkeypatch.delenv(lockstep.LAYOUT_ENV, raising=False)
    monkeypatch.delenv("RRL_BENCH_THREADS", raising=False)
    assert lockstep.auto_layout(1) == Layout("simple", 0, None, "auto")
    assert lockstep.auto_layout(4).kind == "overlapped" and lockstep.auto_layout(4).workers == 4
    assert lockstep.choose_layout(pixels=False, workers=3) == Layout("simple", 3, None, "default")
    assert lockstep.choose_layout(pixels=True, cores=2, frames=999).workers == 0  # too little work for workers
    assert lockstep.choose_layout(pixels=True, cores=2, chunks=1) == Layout("simple", 2, 0, "auto")
    assert lockstep.choose_layout(pixels=True, cores=1).kind == "simple"  # the executor's share when runs share the machine
    monkeypatch.setenv("RRL_BENCH_THREADS", "1")  # read where runs start (the run context), not here
    assert lockstep.choose_layout(pixels=True).workers == lockstep.core_budget() == (os.cpu_count() or 1)
    assert threads_from_env() == 1
    override = "overlapped,workers=3,render_threads=2"
    assert lockstep.choose_layout(pixels=True, override=override) == Layout("overlapped", 3, 2, lockstep.LAYOUT_ENV)
    assert lockstep.choose_layout(pixels=True, override="simple").kind == "simple"
    monkeypatch.setenv(lockstep.LAYOUT_ENV, override)
    assert sampler_from_env() == override and lockstep.choose_layout(pixels=True).source != lockstep.LAYOUT_ENV
    for bad in ("fast", "overlapped,workers=0", "simple,threads=2", "overlapped,workers=x"):
        with pytest.raises(ValueError):
            lockstep.parse_layout(bad, cores=2)


def test_demo_replay_in_workers_gives_the_same_batches_in_order():
    import rrl_bench
    from rrl_bench.demos.format import DemoSet
    from rrl_bench.demos.generate import rollout
    from rrl_bench.demos.replay import render_demos

    class Random:
        name, version = "test.random", "0"

        def __init__(self, seed):
            self.rng = np.random.default_rng(seed)

        def reset(self, env):
            pass

        def act(self, env):
            return self.rng.uniform(env.action_space.low, env.action_space.high)
    env = rrl_bench.make(TASK, pixels=False, horizon=6)
    eps = tuple(rollout(env, Random(i), seed=10 + i) for i in range(3))
    ds = DemoSet(TASK, 6, {"kind": "expert", "name": "test", "version": "0"}, eps)
    small = dict(image_size=16, shadow_size=0, batch_size=4, verify_state=False)
    here = list(render_demos(ds, **small))
    there = list(render_demos(ds, workers=2, render_threads=1, **small))
    assert [(b.episode, b.start) for b in here] == [(b.episode, b.start) for b in there] and len(here) == 6
    assert all(np.array_equal(a.frames, b.frames) for a, b in zip(here, there))


def test_evaluation_in_the_overlapped_layout_scores_the_same(pipeline):
    from rrl_bench.algos.dapg.trainer import PolicyAgent
    from rrl_bench.run.evaluate import evaluate
    from rrl_bench.core.profiles import PROFILES
    from rrl_bench.tasks import get_task

    policy = GaussianMLP(probe_obs_dim(KWARGS, pipeline), 28, (8, 8), seed=1)
    agent = PolicyAgent(policy, pipeline, {})
    profile = dataclasses_replace(PROFILES["smoke"], image_size=32, horizon_cap=3)
    runs = [evaluate(agent, get_task(TASK), "light-position", 5, profile, max_envs=2, layout=layout)
            for layout in (Layout("simple", 0), Layout("overlapped", 2, 1))]
    assert runs[0]["episodes"] == runs[1]["episodes"]
    assert runs[1]["sampler"]["kind"] == "overlapped" and runs[1]["seconds"]["render"] > 0
