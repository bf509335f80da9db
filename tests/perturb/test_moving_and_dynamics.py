"""Moving factors change the frames from step to step and never the physics; dynamics factors
change the physics and, at reset, no pixel; both restore the compiled scene every episode."""
from __future__ import annotations

import numpy as np
import pytest

from rrl_bench.perturb import get_condition

from .conftest import Switch, actions, build, rollout

ONE_PER_FAMILY = ("adroit/door", "mjrl/reacher", "dmc/cartpole-swingup", "robosuite/lift")
STEPS = 5


@pytest.mark.parametrize("task_id", ONE_PER_FAMILY)
def test_moving_factors_change_pixels_between_steps_and_leave_state_bit_identical(task_id):
    env = build(task_id)
    conds = Switch(env, ("moving-light", "camera-jitter", "moving-light@0", "camera-jitter@0"))
    acts = actions(env, STEPS)
    ref = rollout(conds.use("clean"), 5, acts)
    for cid in ("moving-light", "camera-jitter"):
        got = rollout(conds.use(cid), 5, acts)
        assert np.array_equal(got["state"], ref["state"]) and np.array_equal(got["ncon"], ref["ncon"]), cid
        change = got["pixels"].astype(np.int16) - ref["pixels"].astype(np.int16)  # what the factor adds, per step
        assert any(not np.array_equal(change[t], change[0]) for t in range(1, STEPS + 1)), \
            f"{task_id} {cid}: the distractor does not move within the episode"
    for cid in ("moving-light@0", "camera-jitter@0"):  # strength 0: the clean frames at every step
        assert np.array_equal(rollout(conds.use(cid), 5, acts)["pixels"], ref["pixels"]), cid
    env.close()


def test_the_same_episode_moves_the_same_way_in_two_builds():
    runs = []
    for _ in range(2):
        env = build("adroit/door", "moving-light+camera-jitter")
        runs.append(rollout(env, 9, actions(env, 3)))
        env.close()
    assert np.array_equal(runs[0]["pixels"], runs[1]["pixels"]) and runs[0]["params"] == runs[1]["params"]


# each dynamics kind on a task where it must act within a few random steps (the door's latch is
# pushed by the hand, the cart and pole move under any action, lift's arm joints are damped)
@pytest.mark.parametrize("task_id, cid", [("dmc/cartpole-swingup", "object-mass@hard"),
                                          ("adroit/door", "object-friction@hard"),
                                          ("robosuite/lift", "joint-damping@hard")])
def test_dynamics_factors_change_the_trajectory_and_no_pixel_at_reset(task_id, cid):
    assert get_condition(cid).dynamics and not get_condition(cid).visual
    clean = build(task_id)
    acts = actions(clean, 30)
    ref = rollout(clean, 3, acts)
    clean.close()
    env = build(task_id, cid)
    got = rollout(env, 3, acts)
    assert np.array_equal(got["pixels"][0], ref["pixels"][0]) and np.array_equal(got["state"][0], ref["state"][0])
    assert np.abs(got["state"][-1] - ref["state"][-1]).max() > 1e-3, f"{task_id} {cid}: the trajectory did not change"
    env.close()


def test_dynamics_are_restored_every_episode_and_on_leaving_the_condition():
    env = build("dmc/cartpole-swingup")
    conds = Switch(env, ("object-mass@hard", "joint-damping@hard"))
    m = env.sim.model
    mass0, damping0 = m.body_mass.copy(), m.dof_damping.copy()
    first = rollout(conds.use("object-mass@hard"), 4, actions(env, 2))
    after_one = m.body_mass.copy()
    again = rollout(conds.use("object-mass@hard"), 4, actions(env, 2))  # the same episode: scaled once, not twice
    assert np.array_equal(m.body_mass, after_one) and np.array_equal(first["state"], again["state"])
    assert not np.array_equal(after_one, mass0)
    rollout(conds.use("joint-damping@hard"), 4, actions(env, 1))
    assert np.array_equal(m.body_mass, mass0) and not np.array_equal(m.dof_damping, damping0)
    rollout(conds.use("clean"), 4, actions(env, 1))
    assert np.array_equal(m.body_mass, mass0) and np.array_equal(m.dof_damping, damping0)
    env.close()


def test_families_are_labelled():
    assert get_condition("object-mass").family == "dynamics" and get_condition("moving-light").family == "visual"
    assert get_condition("moving-light").moving and not get_condition("light-position").moving
    assert get_condition("light-position+object-mass").family == "mixed"
    assert get_condition("sensor-noise").family == "sensor" and get_condition("clean").family == "clean"
    from rrl_bench.report.tables import condition_label  # the report's provenance lists them so

    assert [condition_label(c) for c in ("object-mass@hard", "moving-light", "texture")] == \
        ["object-mass@hard (dynamics)", "moving-light (moving)", "texture"]
