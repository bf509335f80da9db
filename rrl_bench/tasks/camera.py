"""Camera rig edits applied to an MjSpec before compilation."""
from __future__ import annotations

import mujoco
import numpy as np

from rrl_bench.tasks.spec import CameraSpec


def look_at_quat(pos, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Quaternion of a MuJoCo camera at `pos` looking at `target` (cameras look along -z)."""
    pos, target, up = (np.asarray(v, dtype=np.float64) for v in (pos, target, up))
    z = pos - target
    z /= np.linalg.norm(z)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-9:  # looking straight down: pick any horizontal x
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, z]).ravel())
    return quat


def add_cameras(spec: mujoco.MjSpec, cameras: tuple[CameraSpec, ...]) -> None:
    """Add fixed world cameras. Added last, so every existing camera keeps its id."""
    existing = {c.name for c in spec.cameras}
    for cam in cameras:
        if cam.name in existing:
            continue
        spec.worldbody.add_camera(
            name=cam.name, pos=list(cam.pos), quat=list(look_at_quat(cam.pos, cam.target)), fovy=cam.fovy
        )
