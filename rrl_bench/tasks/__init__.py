"""Task layer: a TaskEnv over the right simulator family (`rrl_bench.envs.make` puts it under a condition)."""
from __future__ import annotations

from rrl_bench.tasks.camera import add_cameras
from rrl_bench.tasks.env import DEFAULT_SHADOW_SIZE, TaskEnv
from rrl_bench.tasks.registry import TASKS, UnknownTaskError, get_task
from rrl_bench.tasks.spec import CameraSpec, TaskSpec

REWARDS = ("sparse", "dense")


def make_simulator(task: TaskSpec, editors: list, reward: str = "sparse", horizon: int | None = None):
    """The family's simulator with our spec edits (cameras first, then the condition's)."""
    editors = [lambda spec: add_cameras(spec, task.added_cameras), *editors]
    name = task.id.split("/", 1)[1]
    if task.family == "adroit":
        from rrl_bench.tasks.adroit import AdroitSimulator

        return AdroitSimulator(name, reward, editors)
    if task.family == "mjrl":
        from rrl_bench.tasks.sawyer import SawyerSimulator

        return SawyerSimulator(task.backend.split()[2], horizon or task.horizon, editors)
    if task.family == "robosuite":
        from rrl_bench.tasks.panda import PandaSimulator

        return PandaSimulator(task.backend.split()[2], reward, horizon or task.horizon, editors)
    if task.family == "dmc":
        from rrl_bench.tasks.dmc import DMCSimulator

        domain, dmc_task = _DMC_NAMES[name]
        return DMCSimulator(domain, dmc_task, task.action_repeat, task.proprio_joints, editors)
    raise UnknownTaskError(f"task {task.id!r} has unknown family {task.family!r}")


_DMC_NAMES = {t.id.split("/")[1]: tuple(t.backend.split()[3].split("/")) for t in TASKS.values() if t.family == "dmc"}


__all__ = ["make_simulator", "TASKS", "get_task", "TaskSpec", "CameraSpec", "TaskEnv", "UnknownTaskError"]
