"""Injected objects: always placed, in view, and never touching anything all episode."""
from __future__ import annotations

import mujoco
import numpy as np

from rrl_bench.perturb.objects import TYPES
from rrl_bench.perturb.scene import bounding_radius

from .conftest import actions, build

STEPS = 25


def clearance(model, data, slots):
    """Smallest signed distance from a visible rig geom to any other geom."""
    best = np.inf
    others = [g for g in range(model.ngeom) if g not in set(slots)]
    for g in slots:
        if model.geom_group[g] != 0:
            continue
        for h in others:
            best = min(best, mujoco.mj_geomDistance(model, data, int(g), int(h), 0.05, None))
        for h in slots:
            if h != g and model.geom_group[h] == 0:
                best = min(best, mujoco.mj_geomDistance(model, data, int(g), int(h), 0.05, None))
    return best


def test_objects_never_touch_anything(task_id):
    env = build(task_id, "random-object@hard", pixels=False)
    clean = build(task_id, pixels=False)
    slots = list(env.active_condition.scene.slots)
    for seed in (0, 1):
        acts = actions(env, STEPS, seed=seed)
        _, info = env.reset(seed=seed)
        clean.reset(seed=seed)
        objects = info["condition_params"]["random_object"]["objects"]
        assert objects and objects[0]["placed"], objects
        worst = clearance(env.sim.model, env.sim.data, slots)
        for a in acts:
            env.step(a)
            clean.step(a)
            assert env.sim.data.ncon == clean.sim.data.ncon
            worst = min(worst, clearance(env.sim.model, env.sim.data, slots))
        assert worst > 0, f"{task_id} seed {seed}: an injected object touches a geom ({worst})"
    env.close()
    clean.close()


def test_objects_are_placed_in_view_every_episode(task_id):
    env = build(task_id, "random-object", pixels=False)
    geo = env.active_condition.scene.geometry()
    m = env.sim.model
    cam = geo.cameras[0]
    for seed in range(8):
        _, info = env.reset(seed=seed)
        (obj,) = info["condition_params"]["random_object"]["objects"]
        assert obj["placed"], f"{task_id} seed {seed}: no free place found"
        # project the centre into the first camera: inside the image
        d = env.sim.data
        rel = np.asarray(obj["pos"]) - d.cam_xpos[cam]
        local = d.cam_xmat[cam].reshape(3, 3).T @ rel
        assert local[2] < 0  # in front of the camera
        t = np.tan(np.radians(m.cam_fovy[cam]) / 2)
        u, v = local[0] / (-local[2] * t), local[1] / (-local[2] * t)
        assert abs(u) <= 0.81 and abs(v) <= 0.81
    env.close()


def test_unused_slots_stay_hidden_and_types_vary():
    env = build("dmc/cartpole-swingup", "random-object@hard", pixels=False)
    m = env.sim.model
    slots = env.active_condition.scene.slots
    types = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        objects = info["condition_params"]["random_object"]["objects"]
        assert 2 <= len(objects) <= 4
        types |= {o["type"] for o in objects}
        assert all(o["placed"] for o in objects)  # plenty of room in cartpole's view
        for k, g in enumerate(slots):
            visible = k < len(objects)
            assert (m.geom_group[g] == 0) == visible
            assert (m.geom_rgba[g, 3] > 0) == visible
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
    assert types == {"sphere", "capsule", "ellipsoid", "cylinder", "box"}
    env.close()


def test_objects_keep_clear_of_goal_markers():
    for task_id, site in (("mjrl/reacher", "goal"), ("adroit/relocate", "target")):
        env = build(task_id, "random-object@hard", pixels=False)
        m, d = env.sim.model, env.sim.data
        sid = m.site(site).id
        for seed in range(6):
            objects = env.reset(seed=seed)[1]["condition_params"]["random_object"]["objects"]
            for o in objects:
                if o["placed"]:
                    gap = np.linalg.norm(np.asarray(o["pos"]) - d.site_xpos[sid])
                    radius = bounding_radius(TYPES[o["type"]], np.asarray(o["size"]))
                    assert gap > m.site_size[sid, 0] + radius, (task_id, seed, o)
        env.close()
