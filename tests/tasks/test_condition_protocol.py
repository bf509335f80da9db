"""The task layer's condition protocol, and the typed upstream names the simulators are built from."""
from __future__ import annotations

import numpy as np
import pytest

from rrl_bench.perturb import ActiveCondition, Condition, get_condition
from rrl_bench.tasks import BARE, TASKS, BoundCondition, TaskCondition, TaskEnv, TaskSpec, get_task, make_simulator


def test_perturb_conditions_satisfy_the_task_protocol():
    task = get_task("dmc/cartpole-swingup")
    cond = get_condition("all-visual+sensor-noise")
    sim = make_simulator(task, [lambda spec: cond.edit_spec(spec, task)])
    assert isinstance(cond, TaskCondition) and isinstance(BARE, TaskCondition)
    active = cond.attach(sim, task)
    assert isinstance(active, ActiveCondition) and isinstance(active, BoundCondition)


def test_the_default_condition_is_an_empty_perturb_condition():
    """TaskEnv's default (BARE) and perturb's Condition("bare") give the same episodes, bit for bit."""
    task = get_task("dmc/cartpole-swingup")
    envs = [TaskEnv(task, make_simulator(task, []), pixels=False),
            TaskEnv(task, make_simulator(task, []), Condition("bare"), pixels=False)]
    acts = np.random.default_rng(0).uniform(-1, 1, (4, *envs[0].action_space.shape))
    traces = []
    for env in envs:
        obs, info = env.reset(seed=4)
        trace = [info, obs["proprio"], obs["state"]]
        for a in acts:
            obs, reward, *_ = env.step(a)
            trace += [reward, obs["proprio"], obs["state"]]
        obs, info = env.reset()  # the continued seed stream too
        traces.append([*trace, info, obs["state"]])
    for a, b in zip(*traces):
        assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b


def test_every_task_names_its_upstream_env_as_data():
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS
    from robosuite.environments.base import REGISTERED_ENVS

    for task in TASKS.values():
        if task.family == "mjrl":
            assert task.upstream in ALL_V3_ENVIRONMENTS and f" {task.upstream} " in task.backend
        elif task.family == "robosuite":
            assert task.upstream in REGISTERED_ENVS and f" {task.upstream} " in task.backend
        elif task.family == "dmc":
            domain, name = task.dmc_task
            assert task.backend.endswith(f" suite {domain}/{name}")  # the listing says the same in words


@pytest.mark.parametrize("family, missing", [("mjrl", "upstream"), ("robosuite", "upstream"), ("dmc", "dmc_task")])
def test_a_spec_without_its_upstream_name_is_refused(family, missing):
    with pytest.raises(ValueError, match=missing):
        TaskSpec(id=f"{family}/x", family=family, description="", backend="", horizon=1, cameras=(), metric="return")
