"""Colours respect materials; lights follow the paper's frame on Adroit and track in DMC."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from rrl_bench.perturb import get_condition
from rrl_bench.perturb.colors import color_slots
from rrl_bench.perturb.lights import ADROIT_LIGHT_DIR
from rrl_bench.perturb.scene import add_rig

from .conftest import build


def test_door_colours_go_through_materials_where_they_come_from():
    env = build("adroit/door", "object-color", pixels=False)
    m = env.sim.model
    slots = {s.label: s for s in color_slots(m, env.task)}
    assert {"material:MatWood", "material:MatFoil"} <= set(slots)  # door and latch: default rgba + material
    assert any(s.kind == "geom" and s.label.startswith("geom:frame") for s in slots.values())  # own red rgba
    geom0, mat0 = m.geom_rgba.copy(), m.mat_rgba.copy()
    params = env.reset(seed=2)[1]["condition_params"]["object_color"]["slots"]
    changed_mats = set(np.where(np.any(m.mat_rgba != mat0, axis=1))[0])
    assert changed_mats == {m.material("MatWood").id, m.material("MatFoil").id}
    changed_geoms = set(np.where(np.any(m.geom_rgba != geom0, axis=1))[0])
    frame = m.body("frame").id
    assert changed_geoms and all(m.geom_bodyid[g] == frame for g in changed_geoms)
    assert len(params) == len(slots)
    env.close()


class _Sim:
    def __init__(self, model):
        self.model, self.data = model, mujoco.MjData(model)


class _Task:
    id = "test/shared"
    color_targets = ("a",)
    cameras = ()


def test_shared_material_is_not_leaked_to_other_geoms():
    spec = mujoco.MjSpec.from_string("""<mujoco><asset><material name="m" rgba="0.2 0.4 0.6 1"/></asset>
      <worldbody><light pos="0 0 3"/><body name="a"><geom type="box" size=".1 .1 .1" material="m"/></body>
      <body name="b" pos="1 0 0"><geom type="box" size=".1 .1 .1" material="m"/></body></worldbody></mujoco>""")
    add_rig(spec)
    model = spec.compile()
    (slot,) = color_slots(model, _Task())
    assert slot.kind == "geom" and slot.base[:3] == tuple(np.float32([0.2, 0.4, 0.6]).tolist())
    active = get_condition("object-color@hard").attach(_Sim(model), _Task())
    mat0 = model.mat_rgba.copy()
    active.on_reset(np.random.default_rng(0))
    assert np.array_equal(model.mat_rgba, mat0)
    a, b = model.body("a").id, model.body("b").id
    ga = [g for g in range(model.ngeom) if model.geom_bodyid[g] == a][0]
    gb = [g for g in range(model.ngeom) if model.geom_bodyid[g] == b][0]
    assert not np.allclose(model.geom_rgba[ga], [0.5, 0.5, 0.5, 1]) and np.allclose(model.geom_rgba[gb], [0.5, 0.5, 0.5, 1])


def test_sites_and_geom_targets_are_recoloured():
    env = build("mjrl/reacher", "object-color", pixels=False)
    m = env.sim.model
    site0 = m.site_rgba[m.site("goal").id].copy()
    env.reset(seed=0)
    assert not np.array_equal(m.site_rgba[m.site("goal").id], site0)
    env.close()


def test_adroit_light_samples_are_the_papers():
    env = build("adroit/door", "light-position+light-direction", pixels=False)
    (frame,) = dict(env.active_condition.components)["light_position"].frames
    assert np.allclose(frame.anchor, 0, atol=1e-9) and np.isclose(frame.scale, 1.0)
    assert np.allclose(frame.rotation, np.eye(3))
    for seed in range(10):
        p = env.reset(seed=seed)[1]["condition_params"]
        pos = np.array(p["light_position"]["lights"][0]["pos"])
        assert np.all(pos >= [-1, -1, 2]) and np.all(pos <= [0.5, 0.5, 5])
        d = np.array(p["light_direction"]["lights"][0]["dir"])
        v = np.array(p["light_direction"]["lights"][0]["sample"])
        assert np.allclose(d, v / np.linalg.norm(v)) and np.allclose(env.sim.model.light_dir[0], d)
        assert np.allclose(env.sim.data.light_xpos[0], pos)
    env.close()


def test_tracking_light_moves_and_directional_light_turns():
    env = build("dmc/cheetah-run", "light-position", pixels=False)
    clean = build("dmc/cheetah-run", pixels=False)
    env.reset(seed=0)
    clean.reset(seed=0)
    assert not np.allclose(env.sim.data.light_xpos, clean.sim.data.light_xpos)
    com = env.sim.data.subtree_com[env.sim.model.light_bodyid[0]]
    assert np.allclose(env.sim.data.light_xpos[0], com + env.sim.model.light_poscom0[0])
    env.close()
    clean.close()
    env = build("mjrl/reacher", "light-position", pixels=False)  # three directional lights
    m = env.sim.model
    dir0 = m.light_dir.copy()
    p = env.reset(seed=0)[1]["condition_params"]["light_position"]["lights"]
    assert len(p) == 3 and all("dir" in x for x in p)
    assert not np.allclose(m.light_dir, dir0)
    assert np.allclose(np.linalg.norm(m.light_dir, axis=1), 1)
    env.close()
    assert np.isclose(np.linalg.norm(ADROIT_LIGHT_DIR), 1)


@pytest.mark.parametrize("task_id", ["adroit/pen", "adroit/door", "adroit/hammer", "adroit/relocate",
                                     "mjrl/peg-insertion", "mjrl/reacher", "dmc/cup-catch"])
def test_object_color_changes_every_tasks_frames_at_medium_severity(task_id):
    import rrl_bench

    clean = rrl_bench.make(task_id, "clean", image_size=48, shadow_size=0)
    recoloured = rrl_bench.make(task_id, "object-color", image_size=48, shadow_size=0)
    for seed in range(10):
        a, _ = clean.reset(seed=seed)
        b, _ = recoloured.reset(seed=seed)
        assert np.abs(a["pixels"].astype(int) - b["pixels"].astype(int)).sum() > 0, f"seed {seed}: frames unchanged"


def test_moved_lights_cast_shadows_without_acne():
    """Speckle (pixels far off their 3x3 median) under a moved light, 1024 map, vs the 4096 map."""
    import rrl_bench
    from scipy.ndimage import median_filter

    def speckle(shadow_size):
        env = rrl_bench.make("adroit/door", "light-position", image_size=192, shadow_size=shadow_size)
        grey = env.reset(seed=1)[0]["pixels"][0].astype(float).mean(-1)
        env.close()
        return float((np.abs(grey - median_filter(grey, 3)) > 25).mean())

    assert speckle(1024) < 1.2 * speckle(4096)
