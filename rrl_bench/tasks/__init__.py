"""Task layer: a TaskEnv over the right simulator family (`rrl_bench.envs.make` puts it under a condition)."""
from __future__ import annotations

from rrl_bench.tasks.camera import add_cameras
from rrl_bench.tasks.condition import BARE, BareCondition, BoundCondition, TaskCondition
from rrl_bench.tasks.env import DEFAULT_SHADOW_SIZE, TaskEnv
from rrl_bench.tasks.registry import TASKS, UnknownTaskError, get_task
from rrl_bench.tasks.spec import CameraSpec, TaskSpec

REWARDS = ("sparse", "dense")


def make_simulator(task: TaskSpec, editors: list, reward: str = "sparse", horizon: int | None = None):
    """The family's simulator with our spec edits (cameras first, then the condition's)."""
    editors = [lambda spec: add_cameras(spec, task.added_cameras), *editors]
    if task.family == "adroit":
        from rrl_bench.tasks.adroit import AdroitSimulator

        return AdroitSimulator(task.id.split("/", 1)[1], reward, editors)  # keyed by task name (adroit.ENV_CLASSES)
    if task.family == "mjrl":
        from rrl_bench.tasks.sawyer import SawyerSimulator

        return SawyerSimulator(task.upstream, horizon or task.horizon, editors)
    if task.family == "robosuite":
        from rrl_bench.tasks.panda import PandaSimulator

        return PandaSimulator(task.upstream, reward, horizon or task.horizon, editors)
    if task.family == "dmc":
        from rrl_bench.tasks.dmc import DMCSimulator

        domain, dmc_task = task.dmc_task
        return DMCSimulator(domain, dmc_task, task.action_repeat, task.proprio_joints, editors)
    raise UnknownTaskError(f"task {task.id!r} has unknown family {task.family!r}")


__all__ = ["make_simulator", "TASKS", "get_task", "TaskSpec", "CameraSpec", "TaskEnv", "UnknownTaskError",
           "TaskCondition", "BoundCondition", "BareCondition", "BARE"]
