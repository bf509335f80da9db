"""camera-pose: move and turn the policy's cameras (TaskSpec.cameras) around their nominal pose;
camera-fov: widen or narrow their vertical field of view.

Per episode and camera: a position offset of length U(shift) in a uniformly random
direction, and a rotation by U(angle) degrees about a uniformly random axis through the
camera. Shifts are apparent, like random-object's sizes: metres as seen from the paper's
viewing distance (0.86 m, Adroit door's top camera to the table); a camera d metres from
the first surface on its optical axis is moved by shift x d / 0.86, so a far camera
(DMC cartpole) shifts its image as much as a near one.

The camera is part of the model, not of the physics: only runtime camera fields change
(restored to the compiled values at every reset, Scene.restore), so `state` is untouched.
Which fields depends on the camera's mode (what mj_kinematics / mj_camlight read):
  fixed          cam_pos, cam_quat (body frame)
  track          cam_pos0, cam_mat0 (world frame offset from the body, world orientation)
  trackcom       cam_poscom0, cam_mat0 (DMC cheetah and walker's `side`)
  target modes   position only: MuJoCo re-aims these cameras at their target every step.
camera-fov adds U(degrees) to each camera's cam_fovy (kept within 5-170 degrees), another
runtime field the renderer reads; RL-ViGen's Adroit setting varies it by +-5 (easy) and
+-10 (hard) degrees.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.objects import REFERENCE_DISTANCE
from rrl_bench.perturb.params import Interval, Params
from rrl_bench.perturb.placement import VISIBLE_GROUPS

_MODE = mujoco.mjtCamLight


@dataclass(frozen=True)
class CameraPoseParams(Params):
    KIND = "camera_pose"
    FIELDS = {
        "shift": Interval((0.0, 0.05), lo=0.0, hi=0.5, doc="position offset, metres at the reference distance"),
        "angle": Interval((0.0, 5.0), lo=0.0, hi=45.0, doc="rotation about a random axis, degrees"),
    }
    NEUTRAL = {"shift": (0.0, 0.0), "angle": (0.0, 0.0)}  # strength 0 (sweeps)
    shift: tuple = FIELDS["shift"].default
    angle: tuple = FIELDS["angle"].default


@dataclass(frozen=True)
class _Cam:
    id: int
    name: str
    pos_field: str
    rot_field: str | None  # None: the camera re-aims itself (target modes)
    scale: float  # camera-to-surface distance / REFERENCE_DISTANCE


def policy_cameras(scene) -> list[_Cam]:
    m = scene.model
    data = scene.posed_copy()
    out = []
    for name in scene.task.cameras:
        c = m.camera(name).id
        mode = int(m.cam_mode[c])
        pos_field = {_MODE.mjCAMLIGHT_TRACK: "cam_pos0", _MODE.mjCAMLIGHT_TRACKCOM: "cam_poscom0"}.get(mode, "cam_pos")
        rot_field = {_MODE.mjCAMLIGHT_FIXED: "cam_quat", _MODE.mjCAMLIGHT_TRACK: "cam_mat0",
                     _MODE.mjCAMLIGHT_TRACKCOM: "cam_mat0"}.get(mode)
        axis = -data.cam_xmat[c].reshape(3, 3)[:, 2]  # cameras look along their -z
        hit = np.zeros(1, np.int32)
        dist = mujoco.mj_ray(m, data, data.cam_xpos[c], axis, VISIBLE_GROUPS, 1, -1, hit)
        if dist <= 0:  # looking at nothing: the distance to the scene's centre
            dist = float(np.linalg.norm(data.cam_xpos[c] - m.stat.center)) or REFERENCE_DISTANCE
        out.append(_Cam(c, name, pos_field, rot_field, float(dist) / REFERENCE_DISTANCE))
    return out


def turn_camera(m: mujoco.MjModel, cam: _Cam, axis: np.ndarray, degrees: float) -> None:
    """Turn a camera by `degrees` about `axis`, in camera-local axes, in whichever field its mode reads."""
    turn = np.zeros(4)
    mujoco.mju_axisAngle2Quat(turn, axis, np.deg2rad(degrees))
    if cam.rot_field == "cam_quat":  # body-frame quaternion
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, m.cam_quat[cam.id], turn)
        m.cam_quat[cam.id] = q / np.linalg.norm(q)
    elif cam.rot_field == "cam_mat0":
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, turn)
        m.cam_mat0[cam.id] = (m.cam_mat0[cam.id].reshape(3, 3) @ r.reshape(3, 3)).ravel()


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / (np.linalg.norm(v) or 1.0)


class CameraPose:
    def __init__(self, params: CameraPoseParams, scene):
        self.p, self.scene = params, scene
        self.cams = policy_cameras(scene)

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        out = []
        for cam in self.cams:
            # the same five draws per camera whatever the ranges, so a sweep's levels share them
            direction, length = _unit(rng), rng.uniform(*self.p.shift)
            axis, degrees = _unit(rng), rng.uniform(*self.p.angle)
            offset = direction * length * cam.scale
            getattr(m, cam.pos_field)[cam.id] += offset
            turn_camera(m, cam, axis, degrees)
            out.append({"camera": cam.name, "offset": offset.tolist(), "axis": axis.tolist(),
                        "degrees": float(degrees) if cam.rot_field else 0.0})
        return {"cameras": out}

    def on_proprio(self, x, rng):
        return x


@dataclass(frozen=True)
class CameraFovParams(Params):
    KIND = "camera_fov"
    FIELDS = {"degrees": Interval((-7.5, 7.5), lo=-60.0, hi=60.0, doc="change of the vertical field of view, degrees")}
    NEUTRAL = {"degrees": (0.0, 0.0)}
    degrees: tuple = FIELDS["degrees"].default


class CameraFov:
    LIMITS = (5.0, 170.0)  # degrees: a usable perspective camera

    def __init__(self, params: CameraFovParams, scene):
        self.p, self.scene = params, scene
        self.ids = [scene.model.camera(name).id for name in scene.task.cameras]

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        out = []
        for c, name in zip(self.ids, self.scene.task.cameras):
            change = rng.uniform(*self.p.degrees)  # one draw per camera whatever the range (sweeps share it)
            m.cam_fovy[c] = float(np.clip(m.cam_fovy[c] + change, *self.LIMITS))
            out.append({"camera": name, "change": float(change), "fovy": float(m.cam_fovy[c])})
        return {"cameras": out}

    def on_proprio(self, x, rng):
        return x
