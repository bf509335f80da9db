"""Which pixels show the task's objects and the robot, from MuJoCo's segmentation render.

Objects: the task's `color_targets` (what object-color recolours): a name is a body (every
geom of its subtree), else a geom. Robot: every geom of a body tree (a child of the world
body and its subtree) that holds an actuated joint (Adroit: forearm and hand; Meta-World:
the Sawyer arm and gripper; DMC: the whole cart, arm or body). Objects win where the two
overlap (a DMC pole is both), so the two masks are disjoint.
Injected distractor objects, the table, floor and walls are in neither set.

object_mass(saliency, mask) is the share of a map's total mass that falls on the mask:
1 when all saliency is on those pixels, the mask's area share for a uniform map.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

ROLES = ("object", "robot")


def _subtree(model: mujoco.MjModel, roots: set[int]) -> set[int]:
    out = set(roots)
    for b in range(1, model.nbody):  # bodies are numbered depth first: a parent precedes its children
        if model.body_parentid[b] in out:
            out.add(b)
    return out


def _geoms_of(model: mujoco.MjModel, bodies: set[int]) -> set[int]:
    return {g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies}


def object_geoms(model: mujoco.MjModel, task) -> set[int]:
    """Geoms of the task's objects (TaskSpec.color_targets: bodies or geoms; sites are not rendered as geoms)."""
    geoms: set[int] = set()
    for name in task.color_targets:
        try:
            geoms |= _geoms_of(model, _subtree(model, {model.body(name).id}))
            continue
        except KeyError:
            pass
        try:
            geoms.add(model.geom(name).id)
        except KeyError:
            pass  # a site (e.g. a goal marker): not part of the geom segmentation
    if not geoms:
        raise ValueError(f"{task.id}: none of the color targets {list(task.color_targets)} is a body or geom")
    return geoms


def _top_level(model: mujoco.MjModel, body: int) -> int:
    """The ancestor of `body` that is a child of the world body."""
    while model.body_parentid[body] != 0:
        body = int(model.body_parentid[body])
    return body


def robot_geoms(model: mujoco.MjModel) -> set[int]:
    """Every geom of a robot: the whole tree (under the world body) that holds an actuated joint.

    The whole tree, not only the actuated links: Meta-World's Sawyer arm follows a mocap
    weld and actuates only its gripper, and its links are robot pixels all the same."""
    bodies = {_top_level(model, int(model.jnt_bodyid[model.actuator_trnid[a, 0]])) for a in range(model.nu)
              if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT}
    return _geoms_of(model, _subtree(model, bodies)) if bodies else set()


@dataclass
class Segmenter:
    """Renders (object, robot) masks of one camera view with a renderer of its own."""

    model: mujoco.MjModel
    size: int
    objects: set[int]
    robot: set[int]

    def __post_init__(self):
        self._renderer = mujoco.Renderer(self.model, self.size, self.size)
        self._renderer.enable_segmentation_rendering()
        lookup = np.zeros((len(ROLES), self.model.ngeom + 1), bool)  # last column: background (id -1)
        lookup[0, sorted(self.objects)] = True
        lookup[1, sorted(self.robot - self.objects)] = True
        self._lookup = lookup

    def masks(self, data: mujoco.MjData, camera: int) -> np.ndarray:
        """(2, H, W) bool: object pixels, robot pixels (the geom drawn nearest the camera at each pixel)."""
        self._renderer.update_scene(data, camera=camera)
        seg = self._renderer.render()
        ids = np.where(seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, seg[..., 0], -1)
        return self._lookup[:, ids]

    def close(self) -> None:
        self._renderer.close()


def object_mass(saliency: np.ndarray, mask: np.ndarray) -> float | None:
    """Share of the map's mass on the mask (mask may be soft, in [0, 1]); None for an all-zero map."""
    saliency = np.asarray(saliency, np.float64)
    if saliency.shape != np.shape(mask):
        raise ValueError(f"saliency map {saliency.shape} and mask {np.shape(mask)} differ in shape")
    if (saliency < 0).any():
        raise ValueError("saliency maps must be non-negative (Grad-CAM after ReLU, |guided gradients|)")
    total = saliency.sum()
    if total <= 0:
        return None
    return float(min(1.0, (saliency * np.asarray(mask, np.float64)).sum() / total))
