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
    backend: str  # which upstream environment implements it
    horizon: int  # control steps per episode (after action repeat)
    cameras: tuple[str, ...]  # the rig rendered into obs["pixels"], in order
    metric: str  # "success" (percent of episodes) or "return"
    success_steps: int | None = None  # episode succeeds when goal steps > this
    action_repeat: int = 1
    added_cameras: tuple[CameraSpec, ...] = ()  # cameras missing upstream, added via MjSpec
    color_targets: tuple[str, ...] = ()  # bodies, geoms or sites whose colour object-color changes
    proprio_joints: tuple[str, ...] = ()  # explicit joint list (DMC); families may derive it
    tags: tuple[str, ...] = field(default=())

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
