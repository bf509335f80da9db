"""Physics invariance over all sixteen tasks: visual conditions change pixels only, sensor
conditions change the joint readings only (proprio, and the state's copies of the same joints);
the hidden rig and texture bank change nothing against the bare model."""
from __future__ import annotations

import numpy as np
import pytest

from rrl_bench.perturb import Condition
from rrl_bench.tasks import TaskEnv, get_task, make_simulator

from .conftest import SHADOW, SIZE, VISUAL, Switch, actions, build, rollout

STEPS = 6


SENSOR = ("sensor-noise", "sensor-dropout@hard")


def test_visual_and_sensor_conditions_keep_physics(task_id):
    env = build(task_id)
    conds = Switch(env, (*VISUAL, "all-visual@hard", *SENSOR))
    acts = actions(env, STEPS)
    ref = rollout(conds.use("clean"), 11, acts)
    for cid in (*VISUAL, "all-visual@hard"):
        got = rollout(conds.use(cid), 11, acts)
        assert np.array_equal(got["state"], ref["state"]), f"{task_id} {cid}: state differs from clean"
        assert np.array_equal(got["proprio"], ref["proprio"]), f"{task_id} {cid}: proprio differs"
        assert np.array_equal(got["ncon"], ref["ncon"]), f"{task_id} {cid}: contact count differs"
        assert not np.array_equal(got["pixels"], ref["pixels"]), f"{task_id} {cid}: pixels unchanged"
    # the state's joint entries read what proprio reads; sensor conditions corrupt both alike
    index = env.sim.state_proprio_index
    held, where = index >= 0, index[index >= 0]
    assert np.array_equal(ref["state"][:, where].astype(np.float32), ref["proprio"][:, held]), task_id
    others = np.setdiff1d(np.arange(ref["state"].shape[1]), where)
    for cid in SENSOR:
        got = rollout(conds.use(cid), 11, acts)
        assert np.array_equal(got["state"][:, others], ref["state"][:, others]), f"{task_id} {cid}: object state differs"
        assert np.array_equal(got["state"][:, where].astype(np.float32), got["proprio"][:, held]), \
            f"{task_id} {cid}: the state's joint entries do not read the corrupted sensor"
        assert np.array_equal(got["pixels"], ref["pixels"]), f"{task_id} {cid}: pixels differ"
        assert np.array_equal(got["ncon"], ref["ncon"])
        if cid == "sensor-noise":
            assert not np.array_equal(got["proprio"], ref["proprio"])
            assert held.any() == (not np.array_equal(got["state"], ref["state"]))
    again = rollout(conds.use("clean"), 11, acts)  # swapping back leaves nothing behind
    assert np.array_equal(again["pixels"], ref["pixels"])
    env.close()


@pytest.mark.ci  # ~10 s; the swapped-condition invariance test covers the same on all 16 tasks; .ci/run runs it on every landing
def test_separately_built_envs_agree():
    """The same check through make() per condition (no swapping), on one task per family."""
    for task_id in ("adroit/door", "mjrl/reacher", "dmc/walker-walk"):
        clean = build(task_id)
        acts = actions(clean, 4)
        ref = rollout(clean, 2, acts)
        clean.close()
        for cid in ("all-visual@hard", "sensor-noise"):
            env = build(task_id, cid)
            got = rollout(env, 2, acts)
            objects = np.setdiff1d(np.arange(ref["state"].shape[1]), env.sim.state_proprio_index)
            env.close()
            assert np.array_equal(got["state"][:, objects], ref["state"][:, objects])
            assert np.array_equal(got["ncon"], ref["ncon"])
            assert np.array_equal(got["pixels"], ref["pixels"]) == (cid == "sensor-noise")


def test_clean_rig_matches_the_unmodified_model(task_id):
    """The hidden rig and the unused texture bank: same dynamics, contacts and pixels as the model without them."""
    task = get_task(task_id)
    bare = TaskEnv(task, make_simulator(task, []), Condition("bare"), image_size=SIZE, shadow_size=SHADOW)
    env = build(task_id)
    acts = actions(env, STEPS)
    traces = []
    for e in (bare, env):
        e.reset(seed=5)
        q, px, n = [e.sim.data.qpos.copy()], [e.render_pixels()], [e.sim.data.ncon]
        for a in acts:
            e.step(a)
            q.append(e.sim.data.qpos.copy())
            px.append(e.render_pixels())
            n.append(e.sim.data.ncon)
        traces.append((np.array(q), np.array(px), np.array(n)))
        e.close()
    (q0, p0, n0), (q1, p1, n1) = traces
    assert np.array_equal(q0, q1) and np.array_equal(n0, n1)
    assert np.array_equal(p0, p1)
    # the rig appends: every existing body and geom keeps its id and name
    mb, mr = bare.sim.model, env.sim.model
    assert [mb.body(i).name for i in range(mb.nbody)] == [mr.body(i).name for i in range(mb.nbody)]
    assert [mb.geom(i).name for i in range(mb.ngeom)] == [mr.geom(i).name for i in range(mb.ngeom)]
    assert mr.nlight == mb.nlight and mr.ncam == mb.ncam


def test_every_condition_compiles_the_same_structure():
    sizes = set()
    for cid in ("clean", *VISUAL, "all-visual@hard", "sensor-noise"):
        env = build("adroit/door", cid, pixels=False)
        m = env.sim.model
        sizes.add((m.nbody, m.ngeom, m.nlight, m.nmat, m.ntex, m.nsite, m.ncam, m.nq, m.nv))
        env.close()
    assert len(sizes) == 1
