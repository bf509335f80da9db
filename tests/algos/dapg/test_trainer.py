import dataclasses

import numpy as np
import pytest
import torch

from rrl_bench.core.context import RunContext
from rrl_bench.algos.dapg import config as dapg_config
from rrl_bench.algos.dapg import trainer as dapg
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.store import RunSpec
from rrl_bench.tasks import get_task

TIMING = {"simulate_s", "render_s", "encode_s", "policy_s", "update_s", "iteration_s"}


@pytest.fixture
def tiny_config(monkeypatch):
    cfg = dapg_config.DAPGConfig(iterations=4, trajectories=4, n_demos=2, policy_hidden=(16, 16), n_envs=2,
                          checkpoint_every=2)
    monkeypatch.setitem(dapg_config.CONFIGS, ("smoke", "state"), cfg)
    return cfg


def _ctx(root, name, method="DAPG(State)", task="mjrl/reacher", seed=0):
    spec = RunSpec(task, method, seed, "smoke", "none", "test")
    run_dir = root / "_store" / name
    run_dir.mkdir(parents=True, exist_ok=True)
    return RunContext(spec, get_method(method), get_task(task), PROFILES["smoke"], run_dir)


def _params(agent):
    return torch.cat([p.detach().flatten() for p in agent.policy.state_dict().values()])


def _curve(ctx):
    return [{k: v for k, v in row.items() if k not in TIMING} for row in ctx.read_curve()]


def test_short_dapg_state_run_is_deterministic(tmp_path, tiny_config):
    a, b = _ctx(tmp_path, "a"), _ctx(tmp_path, "b")
    agent_a, agent_b = dapg.train(a), dapg.train(b)
    assert torch.equal(_params(agent_a), _params(agent_b))
    assert _curve(a) == _curve(b) and len(_curve(a)) == 4
    assert [float(r["demo_weight"]) for r in _curve(a)] == pytest.approx([0.01 * 0.95 ** k for k in range(4)], abs=1e-6)


def test_resume_after_kill_matches_uninterrupted_run(tmp_path, tiny_config, monkeypatch):
    full = _ctx(tmp_path, "full")
    reference = dapg.train(full)

    killed = _ctx(tmp_path, "killed")
    real_update = dapg.dapg_update

    def dies_at_iteration_3(*args, **kwargs):
        if args[4] == 3:  # k: after the checkpoint written at iteration 2
            raise KeyboardInterrupt("killed")
        return real_update(*args, **kwargs)

    monkeypatch.setattr(dapg, "dapg_update", dies_at_iteration_3)
    with pytest.raises(KeyboardInterrupt):
        dapg.train(killed)
    assert (killed.train_dir / "checkpoint.pt").exists() and not (killed.train_dir / "final.pt").exists()
    assert len(killed.read_curve()) == 3  # 3 iterations logged; the checkpoint holds 2, so the 3rd is redone
    monkeypatch.setattr(dapg, "dapg_update", real_update)
    resumed = dapg.train(killed)
    assert torch.equal(_params(resumed), _params(reference))
    assert _curve(killed) == _curve(full)
    # the resumed run skipped BC, yet its provenance keeps the warm start's record
    assert "bc_mse_after" in reference.provenance()["bc"]
    assert resumed.provenance() == reference.provenance()
    # a finished run loads its final policy instead of training again, with the same record
    monkeypatch.setattr(dapg, "dapg_update", lambda *a, **k: pytest.fail("trained again"))
    loaded = dapg.train(killed)
    assert torch.equal(_params(loaded), _params(reference))
    assert loaded.provenance() == reference.provenance()


def test_dapg_demo_term_weight_and_scale():
    rng = np.random.default_rng(0)
    from rrl_bench.algos.dapg.baseline import ValueBaseline
    from rrl_bench.algos.dapg.policy import GaussianMLP
    from rrl_bench.algos.dapg.sampler import Path

    cfg = dapg_config.DAPGConfig(iterations=1, trajectories=1)
    paths = [Path(rng.standard_normal((10, 3)).astype(np.float32), rng.standard_normal((10, 2)).astype(np.float32),
                  rng.standard_normal(10), np.zeros(10, bool)) for _ in range(3)]
    demo_obs, demo_act = rng.standard_normal((5, 3)).astype(np.float32), rng.standard_normal((5, 2)).astype(np.float32)
    for k in (0, 10):
        policy, vf = GaussianMLP(3, 2, (8,)), ValueBaseline(3, (8,))
        stats = dapg.dapg_update(policy, vf, paths, cfg, k, demo_obs, demo_act, seed=0)
        assert stats["demo_weight"] == pytest.approx(cfg.lam_0 * cfg.lam_1 ** k)
        npg_stats = dapg.dapg_update(GaussianMLP(3, 2, (8,)), ValueBaseline(3, (8,)), paths, cfg, k, None, None, 0)
        assert npg_stats["demo_weight"] == 0.0


def test_a_checkpoint_from_another_config_is_refused(tmp_path, tiny_config, monkeypatch):
    ctx = _ctx(tmp_path, "run")
    dapg.train(ctx)
    monkeypatch.setitem(dapg_config.CONFIGS, ("smoke", "state"), dataclasses.replace(tiny_config, trajectories=6))
    with pytest.raises(ValueError, match=r"another DAPG config \(trajectories 4 -> 6\)"):
        dapg.train(ctx)
    (ctx.train_dir / "final.pt").unlink()
    with pytest.raises(ValueError, match="checkpoint.pt was trained under another DAPG config"):
        dapg.train(ctx)


def test_cpu_profile_shrinks_robosuite_batches_only():
    adroit, lift = dapg_config.config_for("cpu", "adroit/hammer", False), dapg_config.config_for("cpu", "robosuite/lift", False)
    assert (adroit.iterations, adroit.trajectories) == (80, 100)
    assert (lift.iterations, lift.trajectories, lift.n_envs) == (40, 30, 10)
    assert dapg_config.config_for("cpu", "robosuite/lift", True).iterations == 15
    assert dapg_config.config_for("paper", "robosuite/lift", False) == dapg_config.CONFIGS[("paper", "state")]
