"""camera-pose and texture: stated ranges, restored every reset, the bank unused under clean."""
from __future__ import annotations

import numpy as np

from rrl_bench.perturb import get_condition
from rrl_bench.perturb.textures import BANK_PREFIX, PATTERNS, VARIANTS
from rrl_bench.perturb.video import CLIPS, FRAMES, VIDEO_PREFIX

from .conftest import build


def test_camera_pose_stays_in_range_and_never_accumulates():
    env = build("adroit/door", "camera-pose@hard")
    p = dict(get_condition("camera-pose@hard").components)["camera_pose"]
    cam = env.sim.model.camera("top").id
    pos0, quat0 = env.sim.model.cam_pos[cam].copy(), env.sim.model.cam_quat[cam].copy()
    first = env.reset(seed=3)[0]["pixels"]
    entry = env.episode_params["camera_pose"]["cameras"][0]
    scale = env.active_condition.components[0][1].cams[0].scale
    assert 0.5 < scale < 2.0  # door's top camera is about the reference distance from the table
    assert np.linalg.norm(entry["offset"]) <= p.shift[1] * scale + 1e-12
    assert 0 <= entry["degrees"] <= p.angle[1]
    assert np.allclose(env.sim.model.cam_pos[cam] - pos0, entry["offset"])
    assert not np.allclose(env.sim.model.cam_quat[cam], quat0)
    env.reset(seed=5)
    again = env.reset(seed=3)[0]["pixels"]  # offsets apply to the clean pose, never on top of the last
    assert np.array_equal(first, again)
    env.close()


def test_camera_pose_turns_tracking_cameras_through_their_world_orientation():
    env = build("dmc/walker-walk", "camera-pose@hard")
    m = env.sim.model
    cam = m.camera("side").id
    mat0, quat0 = m.cam_mat0[cam].copy(), m.cam_quat[cam].copy()
    env.reset(seed=1)
    r = m.cam_mat0[cam].reshape(3, 3)
    assert not np.allclose(r, mat0.reshape(3, 3)) and np.allclose(r @ r.T, np.eye(3))
    assert np.array_equal(m.cam_quat[cam], quat0)  # trackcom cameras ignore cam_quat
    assert np.allclose(env.sim.data.cam_xmat[cam], m.cam_mat0[cam])  # what the renderer reads
    env.close()


def test_texture_and_video_banks_are_in_every_model_and_unused_under_clean():
    env = build("mjrl/peg-insertion", pixels=False)
    m = env.sim.model
    bank = {i for i in range(m.nmat) if m.material(i).name.startswith(BANK_PREFIX)}
    video = {i for i in range(m.nmat) if m.material(i).name.startswith(VIDEO_PREFIX)}
    assert len(bank) == len(PATTERNS) * VARIANTS * 2 and len(video) == CLIPS * FRAMES * 2
    # appended, the texture bank then the clips: no existing material moves
    assert min(bank) == m.nmat - len(video) - len(bank) and min(video) == m.nmat - len(video)
    env.reset(seed=0)
    assert not (bank | video) & set(m.geom_matid.tolist())
    env.close()


def test_texture_at_p1_retextures_every_group_and_restores():
    env = build("adroit/door", "texture@hard")
    m = env.sim.model
    tex = env.active_condition.components[0][1]
    matid0, rgba0 = m.geom_matid.copy(), m.geom_rgba.copy()
    env.reset(seed=2)
    surfaces = env.episode_params["texture"]["surfaces"]
    assert len(surfaces) == len(tex.groups) >= 3  # table, floor and the door at least
    assert {s["pattern"] for s in surfaces} <= set(PATTERNS)
    changed = [g for grp in tex.groups for g in grp.geoms]
    assert all(m.material(int(m.geom_matid[g])).name.startswith(BANK_PREFIX) for g in changed)
    env.active_condition.scene.restore()
    assert np.array_equal(m.geom_matid, matid0) and np.array_equal(m.geom_rgba, rgba0)
    env.close()
