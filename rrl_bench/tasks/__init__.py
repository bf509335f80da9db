"""Task layer: `make(task_id, ...)` builds a TaskEnv over the right simulator family."""
from __future__ import annotations

from rrl_bench.perturb import get_condition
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


def make(task_id: str, condition: str = "clean", seed: int | None = None, *, image_size: int = 84,
         pixels: bool = True, reward: str = "sparse", shadow_size: int = DEFAULT_SHADOW_SIZE,
         horizon: int | None = None) -> TaskEnv:
    """Build task `task_id` under evaluation `condition`.

    reward: "sparse" (default, as the paper) or "dense" (Adroit dense with the palm-distance
    sign corrected; robosuite's shaped reward; Meta-World and DMC have one reward and ignore this).
    shadow_size: shadow map size in pixels; 0 turns shadows off.
    horizon: override the task's episode length (small profiles).
    seed: if given, the env is reset with it once so that `env.reset()` continues the stream.
    """
    task = get_task(task_id)
    if reward not in REWARDS:
        raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
    cond = get_condition(condition)
    sim = make_simulator(task, [lambda spec: cond.edit_spec(spec, task)], reward, horizon)
    env = TaskEnv(task, sim, cond, image_size=image_size, pixels=pixels, shadow_size=shadow_size, horizon=horizon)
    if seed is not None:
        env.reset(seed=seed)
    return env


__all__ = ["make", "make_simulator", "TASKS", "get_task", "TaskSpec", "CameraSpec", "TaskEnv", "UnknownTaskError"]
