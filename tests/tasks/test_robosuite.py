"""robosuite tasks: physics equal to robosuite's own env, state layout, seeding, restore."""
import numpy as np
import pytest

from rrl_bench.tasks import TASKS
from rrl_bench.envs.factory import make

ROBOSUITE = [t for t in TASKS if t.startswith("robosuite/")]


def _upstream(env_name: str):
    import robosuite

    from rrl_bench.tasks.panda import load_composite_controller_config

    return robosuite.make(env_name, robots="Panda",
                          controller_configs=load_composite_controller_config(controller="BASIC", robot="Panda"),
                          has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False,
                          reward_shaping=False, hard_reset=False, ignore_done=True, seed=0)


@pytest.mark.parametrize("task_id, env_name", [("robosuite/lift", "Lift"), ("robosuite/door", "Door"),
                                                      ("robosuite/pick-place-can", "PickPlaceCan")])
def test_physics_and_state_equal_robosuite_despite_our_model_edits(task_id, env_name):
    """The MjSpec route (cameras, distractor rig) and our mj_forward keep robosuite's dynamics."""
    import mujoco

    ours = make(task_id, pixels=False)
    up = _upstream(env_name)
    ours.reset(seed=3)
    up.rng.bit_generator.state = np.random.default_rng(3).bit_generator.state
    up.reset()
    np.testing.assert_array_equal(ours.sim.data.qpos, up.sim.data.qpos)
    assert ours.sim.model.nbody == up.sim.model.nbody + 1  # the rig body, appended last
    # The solver's warm start after a reset is left by how each env was built (it differs in
    # the last bits); lift's and door's solves converge to the same bits regardless, but
    # PickPlace parks its three unused objects overlapping at (10, 10, 10), a contact solve
    # stiff enough to keep that difference. Equal dynamics means equal from the same state.
    np.testing.assert_allclose(ours.sim.data.qacc_warmstart, up.sim.data.qacc_warmstart, rtol=1e-12, atol=1e-9)
    up.sim.data.qacc_warmstart[:] = ours.sim.data.qacc_warmstart
    rng = np.random.default_rng(0)
    for _ in range(8):
        a = rng.uniform(-1, 1, 7)
        obs, reward, *_ , info = ours.step(a)
        up.step(a)
        np.testing.assert_array_equal(ours.sim.data.qpos, up.sim.data.qpos)
        np.testing.assert_array_equal(ours.sim.data.qvel, up.sim.data.qvel)
    mujoco.mj_forward(up.sim.model._model, up.sim.data._data)
    up._get_observations(force_update=True)  # PickPlace's can-to-gripper pose reads the previous pass's gripper
    o = up._get_observations(force_update=True)
    full = np.concatenate([o["object-state"], o["robot0_proprio-state"]])
    acc = slice(len(o["object-state"]) + 28, len(o["object-state"]) + 35)  # joint pos, cos, sin, vel, then acc
    np.testing.assert_allclose(full[acc], o["robot0_joint_acc"])
    np.testing.assert_allclose(obs["state"], np.delete(full, np.arange(acc.start, acc.stop)))
    assert info["success"] == bool(up._check_success()) and reward == float(info["success"])  # sparse


def test_proprio_is_arm_and_gripper_joints_and_state_layout_is_robosuites():
    env = make("robosuite/lift", pixels=False)
    obs, _ = env.reset(seed=0)
    names = [env.sim.model.joint(i).name for i in range(env.sim.model.njnt)]
    assert obs["proprio"].shape == (9,)
    want = [n for n in names if n.startswith(("robot0_joint", "gripper0_"))]
    np.testing.assert_array_equal(obs["proprio"], env.sim.data.qpos[[env.sim.model.joint(n).qposadr[0] for n in want]].astype(np.float32))
    layout = env.sim.state_layout()
    raw = env.sim.env._get_observations()
    for key, where in layout.items():
        np.testing.assert_allclose(obs["state"][where], np.ravel(raw[key]))
    assert max(s.stop for s in layout.values()) == obs["state"].shape[0]


@pytest.mark.parametrize("task_id, key", [("robosuite/lift", "cube_pos"), ("robosuite/door", "door_pos"),
                                          ("robosuite/pick-place-can", "Can_pos")])
def test_reset_seed_places_objects(task_id, key):
    env = make(task_id, pixels=False)
    where = env.sim.state_layout()[key]
    a = env.reset(seed=1)[0]["state"][where]
    b = env.reset(seed=2)[0]["state"][where]
    c = env.reset(seed=1)[0]["state"][where]
    assert not np.allclose(a, b) and np.array_equal(a, c)


@pytest.mark.parametrize("task_id", ROBOSUITE)
def test_state_is_of_one_instant(task_id):
    """Every entry is of the state after the step: a further observation pass changes nothing
    (PickPlace's relative poses once read the gripper pose of one substep before)."""
    env = make(task_id, pixels=False)
    env.reset(seed=0)
    rng = np.random.default_rng(2)
    for _ in range(4):
        obs, *_ = env.step(rng.uniform(-1, 1, 7))
    again = env.sim.env._get_observations(force_update=True)
    for key, where in env.sim.state_layout().items():
        np.testing.assert_array_equal(obs["state"][where], np.ravel(again[key]).astype(obs["state"].dtype), err_msg=key)


def test_sim_state_restores_a_step_in_another_env():
    env, other = make("robosuite/door", pixels=False), make("robosuite/door", pixels=False)
    env.reset(seed=4)
    other.reset(seed=9)  # a different door placement, which the restore must overwrite
    rng = np.random.default_rng(1)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, 7))
    other.sim.set_sim_state(env.sim.get_sim_state())
    np.testing.assert_array_equal(other.sim.state(), env.sim.state())
    a = rng.uniform(-1, 1, 7)
    s1, *_ = env.step(a)
    s2, *_ = other.step(a)
    np.testing.assert_array_equal(s1["state"], s2["state"])  # and the next step agrees too


def test_collision_geoms_are_not_rendered():
    env = make("robosuite/lift", image_size=32, shadow_size=0)
    m = env.sim.model
    assert list(env.sim.scene_option.geomgroup) == [1, 1, 0, 0, 0, 0]
    colliding = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    assert not np.any(m.geom_group == 0)  # group 0 is left to the distractor rig
    assert sum(m.geom_group[g] == 3 for g in colliding) > len(colliding) // 2  # robosuite's group 0, moved
    env.close()


def test_physics_equal_robosuite_through_grasp_contacts():
    """Contacts make the solver's warm start matter: the expert grasps and lifts the cube."""
    from rrl_bench.demos.experts import make_expert

    ours = make("robosuite/lift", pixels=False)
    up = _upstream("Lift")
    ours.reset(seed=0)
    up.rng.bit_generator.state = np.random.default_rng(0).bit_generator.state
    up.reset()
    expert = make_expert("robosuite/lift", 0)
    expert.reset(ours)
    contacts = 0
    for _ in range(30):
        a = expert.act(ours)
        ours.step(a)
        up.step(a)
        contacts += ours.sim.data.ncon
        np.testing.assert_array_equal(ours.sim.data.qpos, up.sim.data.qpos)
        np.testing.assert_array_equal(ours.sim.data.qvel, up.sim.data.qvel)
    assert contacts > 0
