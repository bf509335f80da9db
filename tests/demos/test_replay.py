import mujoco
import numpy as np
import pytest

import rrl_bench
from rrl_bench import perturb
from rrl_bench.demos.experts import make_expert
from rrl_bench.demos.format import DemoSet, Episode
from rrl_bench.demos.generate import rollout
from rrl_bench.demos.replay import DemoReplayError, StateRestorer, render_demos
from rrl_bench.perturb.scene import N_SLOTS, SLOT_PREFIX

from demo_helpers import RandomExpert

T = 12
SMALL = {"image_size": 16, "shadow_size": 0}


def _demos(task_id, n=2, horizon=T):
    """Short episodes from the real expert where there is one, else random actions."""
    env = rrl_bench.make(task_id, pixels=False, horizon=horizon)
    eps = []
    for i in range(n):
        expert = make_expert(task_id, i) if task_id.startswith("mjrl") else RandomExpert(i)
        eps.append(rollout(env, expert, seed=100 + i))
    return DemoSet(task_id, horizon, {"kind": "expert", "name": "test", "version": "0"}, tuple(eps))


@pytest.mark.parametrize("task_id", ["mjrl/peg-insertion", "adroit/door", "adroit/relocate", "dmc/reacher-easy",
                                     "robosuite/door"])
def test_restoring_reproduces_the_recorded_state_exactly(task_id):
    ds = _demos(task_id)
    env = rrl_bench.make(task_id, pixels=False)
    env.reset(seed=0)  # a different episode: everything must come from the sim state
    for ep in ds.episodes:
        for t in range(ep.length + 1):
            env.sim.set_sim_state(ep.sim_state(t))
            np.testing.assert_array_equal(env.sim.state(), ep.states[t])
            np.testing.assert_array_equal(env.sim.proprio(), ep.proprio[t])
    # render_demos checks the same on every frame it renders (verify_state) and streams batches
    batches = list(render_demos(ds, batch_size=5, **SMALL))
    assert [(b.episode, b.start, len(b.frames)) for b in batches] == [(e, s, n) for e in (0, 1) for s, n in
                                                                        ((0, 5), (5, 5), (10, 3))]
    assert batches[0].frames.dtype == np.uint8 and batches[0].frames.shape[1:] == (len(env.task.cameras), 16, 16, 3)


def _live_pixels(task_id, steps=6):
    env = rrl_bench.make(task_id, horizon=steps, **SMALL)
    obs, _ = env.reset(seed=5)
    expert = RandomExpert(0)
    frames, sims, states, proprio, actions = [obs["pixels"]], [env.sim.get_sim_state()], [obs["state"]], \
        [obs["proprio"]], []
    for _ in range(steps):
        a = np.asarray(expert.act(env), np.float32)
        obs, *_ = env.step(a)
        actions.append(a)
        frames.append(obs["pixels"])
        sims.append(env.sim.get_sim_state())
        states.append(obs["state"])
        proprio.append(obs["proprio"])
    ep = Episode(np.array(states), np.array(proprio, np.float32), np.array(actions), np.zeros(steps),
                 np.zeros(steps, bool), {k: np.stack([s[k] for s in sims]) for k in sims[0]}, seed=5)
    return DemoSet(task_id, steps, {}, (ep,)), np.array(frames)


@pytest.mark.parametrize("task_id", [
    "mjrl/reacher", "dmc/reacher-easy", "adroit/door", "robosuite/door",
])
def test_replayed_pixels_equal_the_live_frames(task_id):
    ds, live = _live_pixels(task_id)
    replayed = np.concatenate([b.frames for b in render_demos(ds, batch_size=4, **SMALL)])
    assert replayed.shape == live.shape
    np.testing.assert_array_equal(replayed, live)


class _AppendsElements(perturb.Condition):
    """A condition whose spec edit appends a world geom, a site and a body (beyond the distractor rig)."""

    def edit_spec(self, spec, task):
        super().edit_spec(spec, task)
        spec.worldbody.add_geom(name="extra_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0],
                                pos=[0.3, 0.3, 0.3])
        spec.worldbody.add_site(name="extra_site", pos=[0.1, 0.1, 0.1])
        body = spec.worldbody.add_body(name="extra_body", pos=[0.2, 0.2, 0.2])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.01])


@pytest.mark.parametrize("task_id,moved", [("dmc/reacher-easy", ("geom_pos", "target")),
                                           ("mjrl/reacher", ("site_pos", "goal"))])
def test_replay_under_a_condition_that_appends_elements(task_id, moved, monkeypatch):
    import rrl_bench.envs.factory as factory

    real = factory.get_condition
    monkeypatch.setattr(factory, "get_condition",
                        lambda cid: _AppendsElements("test-extra") if cid == "test-extra" else real(cid))
    ds = _demos(task_id, n=1, horizon=4)
    clean = rrl_bench.make(task_id, pixels=False)
    edited = rrl_bench.make(task_id, "test-extra", pixels=False)
    assert edited.sim.model.ngeom == clean.sim.model.ngeom + 2 and edited.sim.model.nbody == clean.sim.model.nbody + 1
    frames = list(render_demos(ds, "test-extra", **SMALL))  # verify_state: state restored exactly
    assert sum(len(b.frames) for b in frames) == 5
    # the task variable the reset moved is where the recording had it, in the edited model too
    edited.reset(seed=0)
    StateRestorer(edited, ds).restore(ds.episodes[0].sim_state(2))
    key, name = moved
    objtype = mujoco.mjtObj.mjOBJ_GEOM if key == "geom_pos" else mujoco.mjtObj.mjOBJ_SITE
    src_id = mujoco.mj_name2id(clean.sim.model, objtype, name)
    dst_id = mujoco.mj_name2id(edited.sim.model, objtype, name)
    np.testing.assert_array_equal(getattr(edited.sim.model, key)[dst_id], ds.episodes[0].sim_states[key][2, src_id])
    extra = mujoco.mj_name2id(edited.sim.model, mujoco.mjtObj.mjOBJ_GEOM, "extra_geom")
    np.testing.assert_array_equal(edited.sim.model.geom_pos[extra], [0.3, 0.3, 0.3])


def test_replay_keeps_the_distractors_the_condition_placed():
    """DMC records geom_pos of the whole model: a blind restore would hide the injected objects again."""
    ds = _demos("dmc/reacher-easy", n=1, horizon=3)
    env = rrl_bench.make("dmc/reacher-easy", "random-object", pixels=False)
    env.reset(seed=ds.episodes[0].seed)
    slots = [env.sim.model.geom(f"{SLOT_PREFIX}{k}").id for k in range(N_SLOTS)]
    placed = env.sim.model.geom_pos[slots].copy()
    assert np.abs(placed).sum() > 0  # the condition moved at least one slot off the origin
    StateRestorer(env, ds).restore(ds.episodes[0].sim_state(2))
    np.testing.assert_array_equal(env.sim.model.geom_pos[slots], placed)
    env.sim.set_sim_state(ds.episodes[0].sim_state(2))  # what the restorer avoids
    assert not np.array_equal(env.sim.model.geom_pos[slots], placed)
    assert sum(len(b.frames) for b in render_demos(ds, "random-object", **SMALL)) == 4


def test_missing_sim_state_key_is_a_clear_error():
    ds = _demos("dmc/reacher-easy", n=1, horizon=3)
    ep = ds.episodes[0]
    broken = Episode(**{**ep.__dict__, "sim_states": {k: v for k, v in ep.sim_states.items() if k != "physics"}})
    with pytest.raises(DemoReplayError, match=r"sim_state lacks \['physics'\]"):
        next(render_demos(DemoSet(ds.task_id, 3, {}, (broken,)), **SMALL))


def test_max_steps_renders_only_the_capped_prefix():
    ds = _demos("mjrl/reacher")
    capped = list(render_demos(ds, batch_size=4, max_steps=5, verify_state=False, **SMALL))
    assert [(b.episode, b.start, len(b.frames)) for b in capped] == [(0, 0, 4), (0, 4, 2), (1, 0, 4), (1, 4, 2)]
    full = list(render_demos(ds, batch_size=4, verify_state=False, **SMALL))
    np.testing.assert_array_equal(capped[1].frames, full[1].frames[:2])  # same frames, fewer of them
    with pytest.raises(ValueError, match="max_steps"):
        next(render_demos(ds, max_steps=-1, **SMALL))
