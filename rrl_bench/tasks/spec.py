"""TaskSpec: the declarative record behind every task id."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class CameraSpec:
    """A camera the task rig adds to the model (MjSpec), aimed from `pos` at `target`."""

    name: str
    pos: tuple[float, float, float]
    target: tuple[float, float, float]
    fovy: float = 45.0


@dataclass(frozen=True)
class TaskSpec:
    id: str
    family: str  # "adroit" | "mjrl" | "dmc" | "robosuite"
    description: str
    backend: str  # which upstream environment implements it, for people (listings, demo hashes); never parsed
    horizon: int  # control steps per episode (after action repeat)
    cameras: tuple[str, ...]  # the rig rendered into obs["pixels"], in order
    metric: str  # "success" (percent of episodes) or "return"
    success_steps: int | None = None  # episode succeeds when goal steps > this
    action_repeat: int = 1
    added_cameras: tuple[CameraSpec, ...] = ()  # cameras missing upstream, added via MjSpec
    color_targets: tuple[str, ...] = ()  # bodies, geoms or sites whose colour object-color changes
    proprio_joints: tuple[str, ...] = ()  # explicit joint list (DMC); families may derive it
    tags: tuple[str, ...] = field(default=())
    # What the simulator builds, as data (`backend` says the same in words):
    upstream: str = ""  # mjrl: Meta-World's ALL_V3_ENVIRONMENTS key; robosuite: its REGISTERED_ENVS key
    dmc_task: tuple[str, str] | None = None  # dmc: (domain, task) for dm_control.suite.load

    def __post_init__(self):
        # a missing name would otherwise surface only when the simulator is first built
        if self.family in ("mjrl", "robosuite") and not self.upstream:
            raise ValueError(f"task {self.id!r}: family {self.family} needs `upstream`")
        if self.family == "dmc" and not self.dmc_task:
            raise ValueError(f"task {self.id!r}: family dmc needs `dmc_task` (domain, task)")

    def describe(self) -> dict:
        return {
            "id": self.id,
            "description": self.description,
            "family": self.family,
            "backend": self.backend,
            "horizon": self.horizon,
            "action_repeat": self.action_repeat,
            "cameras": list(self.cameras),
            "metric": self.metric,
            "tags": list(self.tags),
        }


def episode_success(task: TaskSpec, goal_steps: int) -> bool:
    """The paper's rule: success if the goal flag held for more than `success_steps` steps."""
    return task.metric == "success" and goal_steps > (task.success_steps or 0)
