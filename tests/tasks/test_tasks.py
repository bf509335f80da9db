import numpy as np
import pytest

import rrl_bench
from rrl_bench.tasks import TASKS
from rrl_bench.envs.factory import make

ALL = list(TASKS)


def _rollout(task_id, seed, steps=5, **kw):
    env = make(task_id, image_size=24, **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    states, frames = [obs["state"]], [obs.get("pixels")]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert isinstance(reward, float) and isinstance(info["success"], bool)
        states.append(obs["state"])
        frames.append(obs.get("pixels"))
    env.close()
    return env, obs, np.array(states), frames


@pytest.mark.parametrize("task_id", ALL)
def test_observation_shapes_determinism_and_render_once(task_id):
    task = TASKS[task_id]
    env, obs, states, frames = _rollout(task_id, seed=7)
    assert obs["pixels"].dtype == np.uint8 and obs["pixels"].shape == (len(task.cameras), 24, 24, 3)
    assert obs["proprio"].dtype == np.float32 and obs["proprio"].shape == env.observation_space["proprio"].shape
    assert obs["state"].dtype == np.float64 and obs["state"].shape == env.observation_space["state"].shape
    assert env.observation_space.contains(obs)
    assert all(f.std() > 1.0 for f in frames), "pixels must not be constant"
    assert env.renders == 6 * len(task.cameras), "each frame is rendered exactly once per step"
    _, _, states2, frames2 = _rollout(task_id, seed=7)
    np.testing.assert_array_equal(states, states2)
    for a, b in zip(frames, frames2):
        np.testing.assert_array_equal(a, b)
    _, _, states3, _ = _rollout(task_id, seed=8, pixels=False)
    assert not np.array_equal(states[0], states3[0]), "the reset seed must change the initial state"


@pytest.mark.parametrize("task_id", ["adroit/door", "mjrl/peg-insertion", "dmc/walker-walk"])
def test_pixels_false_renders_nothing(task_id):
    env, obs, states, _ = _rollout(task_id, seed=1, pixels=False)
    assert "pixels" not in obs and env.renders == 0 and env._renderer is None
    _, _, with_pixels, _ = _rollout(task_id, seed=1)
    np.testing.assert_array_equal(states, with_pixels)  # rendering never touches physics


def test_adroit_proprio_is_the_24_hand_joints():
    env = make("adroit/door", pixels=False)
    obs, _ = env.reset(seed=0)
    names = [env.sim.model.joint(i).name for i in range(env.sim.model.njnt)]
    assert obs["proprio"].shape == (24,)
    assert not any(n.startswith("AR") for n in names if n in {"WRJ1"})  # arm joints are not in the rig
    hand = [n for n in names if n[:2] in ("WR", "FF", "MF", "RF", "LF", "TH")]
    assert len(hand) == 24


def test_adroit_matches_upstream_physics_and_dense_sign_fix():
    """Our rig (added cameras) must not change dynamics; the dense reward subtracts 0.2*dist;
    the state is upstream's observation with positions refreshed to the current qpos."""
    import mujoco

    from gymnasium_robotics.envs.adroit_hand import AdroitHandDoorEnv

    ours = make("adroit/door", pixels=False, reward="dense")
    upstream = AdroitHandDoorEnv(reward_type="dense")
    obs, _ = ours.reset(seed=3)
    up_obs, _ = upstream.reset(seed=3)
    np.testing.assert_array_equal(obs["state"], up_obs)
    rng = np.random.default_rng(0)
    for _ in range(10):
        a = rng.uniform(-1, 1, ours.action_space.shape)
        obs, r, *_ = ours.step(a)
        up_obs, up_r, *_ = upstream.step(a)
        palm = upstream.data.site_xpos[upstream.grasp_site_id].copy()
        handle = upstream.data.site_xpos[upstream.handle_site_id].copy()
        assert r == pytest.approx(up_r - 0.2 * np.linalg.norm(palm - handle), abs=1e-12)
        np.testing.assert_array_equal(ours.sim.data.qpos, upstream.data.qpos)
        np.testing.assert_array_equal(ours.sim.data.qvel, upstream.data.qvel)
        mujoco.mj_forward(upstream.model, upstream.data)
        np.testing.assert_array_equal(obs["state"], upstream._get_obs())


def test_added_cameras_exist_and_paper_rigs():
    assert TASKS["adroit/pen"].cameras == ("vil_camera",)
    assert TASKS["adroit/door"].cameras == TASKS["adroit/hammer"].cameras == ("top",)
    assert len(TASKS["adroit/relocate"].cameras) == 3
    env = make("adroit/relocate", image_size=16)
    obs, _ = env.reset(seed=0)
    assert not np.array_equal(obs["pixels"][1], obs["pixels"][2])  # three distinct views


def test_unknown_task_and_reward_are_one_line_errors():
    with pytest.raises(ValueError, match="unknown task 'adroit/dor'"):
        rrl_bench.make("adroit/dor")
    with pytest.raises(ValueError, match="reward must be one of"):
        rrl_bench.make("adroit/door", reward="shaped")


def test_dmc_action_repeat_and_horizon():
    task = TASKS["dmc/cartpole-swingup"]
    assert task.action_repeat == 8 and task.horizon == 125
    env = make("dmc/cartpole-swingup", pixels=False, horizon=3)
    env.reset(seed=0)
    truncs = [env.step(np.zeros(1))[3] for _ in range(3)]
    assert truncs == [False, False, True]
    assert env.sim.physics.data.time == pytest.approx(3 * 8 * env.sim.physics.model.opt.timestep)


@pytest.mark.parametrize("domain, task, task_id", [("cartpole", "swingup", "dmc/cartpole-swingup"),
                                                   ("walker", "walk", "dmc/walker-walk"),
                                                   ("cheetah", "run", "dmc/cheetah-run")])
def test_dmc_rewards_and_state_equal_upstream_despite_the_rig(domain, task, task_id):
    """The appended rig body must not count as a pole (cartpole) or a limb (walker)."""
    from dm_control import suite

    upstream = suite.load(domain, task, task_kwargs={"random": 0})
    ours = make(task_id, pixels=False)
    obs, _ = ours.reset(seed=0)
    upstream.task._random = np.random.RandomState(0)
    ts = upstream.reset()
    flat = lambda o: np.concatenate([np.asarray(v, dtype=np.float64).ravel() for v in o.values()])  # noqa: E731
    assert obs["state"].shape == flat(ts.observation).shape
    np.testing.assert_allclose(obs["state"], flat(ts.observation))
    repeat = ours.task.action_repeat
    for _ in range(3):
        _, r, *_ = ours.step(np.zeros(ours.action_space.shape))
        up_r = sum(upstream.step(np.zeros(ours.action_space.shape)).reward for _ in range(repeat))
        assert r == pytest.approx(up_r, abs=1e-9)


def test_an_env_nobody_closes_exits_without_stderr_output():
    import subprocess
    import sys

    script = ("import rrl_bench\n"
              "env = rrl_bench.make('adroit/door', image_size=16, shadow_size=0)\n"
              "env.reset(seed=0)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stderr == ""
