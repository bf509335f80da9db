"""Moving factors change the frames from step to step and never the physics; dynamics factors
change the physics and, at reset, no pixel; both restore the compiled scene every episode."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from rrl_bench.perturb import get_condition
from rrl_bench.perturb.dynamics import ObjectSize, ObjectSizeParams, size_units

from .conftest import Switch, actions, build, rollout

ONE_PER_FAMILY = ("adroit/door", "mjrl/reacher", "dmc/cartpole-swingup", "robosuite/lift")
STEPS = 5
MOVING = ("moving-light", "camera-jitter", "moving-object", "moving-background")


@pytest.mark.parametrize("task_id", ONE_PER_FAMILY)
def test_moving_factors_change_pixels_between_steps_and_leave_state_bit_identical(task_id):
    env = build(task_id)
    conds = Switch(env, (*MOVING, *(f"{c}@0" for c in MOVING)))
    acts = actions(env, STEPS)
    ref = rollout(conds.use("clean"), 5, acts)
    for cid in MOVING:
        got = rollout(conds.use(cid), 5, acts)
        assert np.array_equal(got["state"], ref["state"]) and np.array_equal(got["ncon"], ref["ncon"]), cid
        change = got["pixels"].astype(np.int16) - ref["pixels"].astype(np.int16)  # what the factor adds, per step
        assert any(not np.array_equal(change[t], change[0]) for t in range(1, STEPS + 1)), \
            f"{task_id} {cid}: the distractor does not move within the episode"
    for cid in (f"{c}@0" for c in MOVING):  # strength 0: the clean frames at every step
        assert np.array_equal(rollout(conds.use(cid), 5, acts)["pixels"], ref["pixels"]), cid
    env.close()


def test_the_same_episode_moves_the_same_way_in_two_builds():
    runs = []
    for _ in range(2):
        env = build("adroit/door", "moving-light+camera-jitter+moving-object+moving-background")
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
    assert get_condition("object-size").family == "dynamics"
    assert get_condition("moving-object").moving and get_condition("moving-background").moving
    assert get_condition("sensor-noise").family == "sensor" and get_condition("clean").family == "clean"
    from rrl_bench.report.tables import condition_label  # the report's provenance lists them so

    assert [condition_label(c) for c in ("object-mass@hard", "moving-light", "texture")] == \
        ["object-mass@hard (dynamics)", "moving-light (moving)", "texture"]


def test_moving_objects_travel_their_stated_path_and_never_touch_anything():
    env = build("adroit/door", "moving-object@hard", pixels=False)
    m, d = env.sim.model, env.sim.data
    rig = set(env.active_condition.scene.slots.tolist())
    others = [g for g in range(m.ngeom) if g not in rig]
    for seed in range(3):
        objects = env.reset(seed=seed)[1]["condition_params"]["moving_object"]["objects"]
        placed = [(int(env.active_condition.scene.slots[k]), o) for k, o in enumerate(objects) if o["placed"]]
        assert placed and all(o["path"]["span"] > 0 for _, o in placed), objects
        seen = {g: [] for g, _ in placed}
        for a in actions(env, 40, seed=seed):
            env.step(a)
            for g, o in placed:
                x = d.geom_xpos[g] - np.array(o["pos"])
                along = x @ np.array(o["path"]["axis"])
                assert np.allclose(x, along * np.array(o["path"]["axis"]), atol=1e-9)  # on its line
                assert -1e-9 <= along <= o["path"]["span"] + 1e-9
                seen[g].append(along)
                for h in others:
                    assert mujoco.mj_geomDistance(m, d, g, h, 0.01, None) > 0, (seed, m.geom(h).name)
        assert all(np.ptp(v) > 0 for v in seen.values())
    env.close()


def _segmentation(env) -> np.ndarray:
    """(H, W, 2) object id and type per pixel of the policy camera (geoms and visible sites)."""
    r = env._renderer
    r.enable_segmentation_rendering()
    r.update_scene(env.sim.data, camera=env.task.cameras[0])
    seg = r.render().copy()
    r.disable_segmentation_rendering()
    return seg


@pytest.mark.parametrize("task_id", ["adroit/hammer", "dmc/cartpole-swingup"])
def test_object_size_changes_the_objects_and_the_trajectory_and_nothing_else(task_id):
    assert get_condition("object-size").dynamics
    clean = build(task_id)
    acts = actions(clean, 30)
    ref = rollout(clean, 3, acts)
    clean.reset(seed=3)
    seg_clean = _segmentation(clean)
    clean.close()
    env = build(task_id, "object-size@hard")
    got = rollout(env, 3, acts)
    assert np.array_equal(got["state"][0], ref["state"][0]), "object-size moved the reset state"
    assert np.abs(got["state"][-1] - ref["state"][-1]).max() > 1e-3, f"{task_id}: the trajectory did not change"
    env.reset(seed=3)
    seg = _segmentation(env)
    m = env.sim.model
    bodies = [b for _, bs in size_units(m, env.task) for b in bs]
    resized = {int(mujoco.mjtObj.mjOBJ_GEOM): np.isin(m.geom_bodyid, bodies),
               int(mujoco.mjtObj.mjOBJ_SITE): np.isin(m.site_bodyid, bodies)}

    def object_pixel(s):  # pixels of another type (or none, id -1) index the appended False
        return np.logical_or.reduce([np.append(mask, False)[np.where(s[..., 1] == t, s[..., 0], -1)]
                                     for t, mask in resized.items()])

    changed = np.any(seg != seg_clean, axis=-1)
    assert changed.any(), f"{task_id}: no object pixel changed"
    assert np.all(object_pixel(seg) | object_pixel(seg_clean) | ~changed), "a pixel of another object changed"
    env.close()


def test_object_size_keeps_the_tasks_own_reset_placement_and_is_undone():
    """Adroit door moves its frame body every reset: object-size scales about it and restores
    only what it scaled, so the frame still goes where the task puts it."""
    clean = build("adroit/door", pixels=False)
    env = build("adroit/door", pixels=False)
    conds = Switch(env, ("object-size@hard",))
    frame = env.sim.model.body("frame").id
    size0 = env.sim.model.geom_size.copy()
    for seed in (0, 1):
        clean.reset(seed=seed)
        conds.use("object-size@hard").reset(seed=seed)
        assert np.array_equal(env.sim.model.body_pos[frame], clean.sim.model.body_pos[frame])
        assert not np.array_equal(env.sim.model.geom_size, size0)
    conds.use("clean").reset(seed=0)
    assert np.array_equal(env.sim.model.geom_size, size0)
    clean.close()
    env.close()


def test_object_size_refuses_a_task_whose_objects_are_meshes():
    model = mujoco.MjModel.from_xml_string("""<mujoco><asset><mesh name="m" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/></asset>
      <worldbody><body name="can"><freejoint/><geom type="mesh" mesh="m"/></body>
      <body name="cube" pos="1 0 0"><freejoint/><geom type="box" size=".1 .1 .1"/>
      <body name="lid"><geom type="sphere" size=".05"/></body></body></worldbody></mujoco>""")

    class Task:
        id, color_targets = "test/mesh-can", ("can", "cube", "lid")

    units = size_units(model, Task)
    assert [(model.body(r).name, len(bs)) for r, bs in units] == [("cube", 2)]  # lid belongs to cube; can is a mesh
    Task.color_targets = ("can",)
    scene = type("Scene", (), {"model": model, "task": Task})()
    with pytest.raises(RuntimeError, match="object-size: test/mesh-can has no task object made of primitive") as exc:
        ObjectSize(ObjectSizeParams.defaults(), scene)
    assert "\n" not in str(exc.value)
