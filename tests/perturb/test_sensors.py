"""Sensor kinds: the configured noise level, dropout semantics, joint ranges."""
from __future__ import annotations

import numpy as np

from rrl_bench.util import seeding
from rrl_bench.perturb.sensors import joint_ranges, proprio_joints

from .conftest import build


def noise_samples(task_id, cond, steps=150):
    env = build(task_id, cond, pixels=False)
    zero = np.zeros(env.action_space.shape)
    noise = []
    obs, _ = env.reset(seed=0)
    noise.append(obs["proprio"].astype(np.float64) - env.sim.proprio())
    for _ in range(steps):
        obs, *_ = env.step(zero)
        noise.append(obs["proprio"].astype(np.float64) - env.sim.proprio())
    comp = dict(env.active_condition.components)["sensor_noise"]
    env.close()
    return np.array(noise), comp.std


def test_noise_has_the_configured_std():
    for task_id, cond, frac in [("adroit/door", "sensor-noise", 0.02), ("dmc/cartpole-swingup", "sensor-noise@hard", 0.05),
                                ("dmc/cup-catch", "sensor-noise@easy", 0.01), ("mjrl/reacher", "sensor-noise", 0.02)]:
        noise, std = noise_samples(task_id, cond)
        env = build(task_id, pixels=False)
        joints = proprio_joints(env.sim)
        assert np.allclose(std, frac * joint_ranges(env.sim.model, joints))
        env.close()
        z = (noise / std).ravel()
        n = z.size
        assert abs(z.mean()) < 4 / np.sqrt(n), (task_id, z.mean())
        assert abs(z.std() - 1) < 4 / np.sqrt(2 * n) + 1e-3, (task_id, z.std())  # float32 rounding of proprio


def test_unlimited_joint_ranges():
    env = build("dmc/cartpole-swingup", pixels=False)  # slider limited, hinge_1 a full turn
    r = joint_ranges(env.sim.model, proprio_joints(env.sim))
    assert np.isclose(r[1], 2 * np.pi) and 0 < r[0] < 10
    env.close()
    env = build("dmc/cup-catch", pixels=False)  # unlimited slides: the model's extent
    r = joint_ranges(env.sim.model, proprio_joints(env.sim))
    assert np.allclose(r, env.sim.model.stat.extent)
    env.close()


def test_dropout_holds_or_zeroes_a_span():
    env = build("adroit/door", "sensor-dropout@hard", pixels=False)
    active = env.active_condition
    dropout = dict(active.components)["sensor_dropout"]
    horizon = env.task.horizon
    seen_modes = set()
    for seed in range(6):
        params = active.on_reset(seeding.rng(seed, "condition", env.condition.id))["sensor_dropout"]
        fails = params["failures"]
        assert 2 <= len(fails) <= 4
        xs = [np.arange(24, dtype=np.float32) + 100.0 * t for t in range(horizon)]
        ys = [active.on_proprio(x, None) for x in xs]
        for f in fails:
            i, s, n, mode = f["index"], f["start"], f["length"], f["mode"]
            seen_modes.add(mode)
            assert 0 <= s and s + n <= horizon and n >= 1
            for t in range(horizon):
                if s <= t < s + n:
                    expect = 0.0 if mode == "zero" else xs[max(s - 1, 0)][i]
                    assert ys[t][i] == expect, (f, t)
                elif not any(g["index"] == i and g["start"] <= t < g["start"] + g["length"] for g in fails):
                    assert ys[t][i] == xs[t][i]
        assert dropout.t == horizon
    assert seen_modes == {"hold", "zero"}
    env.close()
