"""Moving factors: change within an episode, every control step (the Distracting Control Suite's
dynamic distractors, RL-ViGen's moving light).

  moving-light    every scene light slides back and forth along a horizontal line through
                  where the episode put it: a span U(range) metres and a speed U(speed)
                  metres per step, in the paper's Adroit frame (carried onto other scenes
                  as light-position's draws are, lights.py); RL-ViGen's Adroit setting
                  moves it over 1.2 m at 0.04 per step (easy) and 3.0 m at 0.12 (hard);
  camera-jitter   every step, each policy camera is shifted by U(shift) (metres at the
                  reference distance, camera.py) and turned by U(angle) degrees about a random
                  axis, around the episode's pose: the jitter never accumulates;
  moving-object   random-object's primitives, each sliding back and forth across the view
                  from where it was placed (a direction square to the camera ray, a span
                  U(range) and a speed U(speed), metres at the reference distance like its
                  sizes): the whole path is checked as the reset position is (in view,
                  clear of everything); where it is not, the next of 12 drawn directions is
                  tried, then 1/2, 1/4 and 1/8 of the span, then the object stays still (the
                  episode's parameters say the span it got);
  moving-background (video.py) the static surfaces play procedural clips.

Each draws its episode parameters at reset from the condition's stream (camera-jitter also
seeds its per-step stream there), so every method sees the same motion on the same episode
seeds. They change runtime fields only (then the light and camera frames are recomputed,
mj_camlight; a moved object's frame position is written directly), never the physics: `state`
is bit-identical to clean's while the pixels change from step to step (tested). Positions along
a light's or an object's path are a triangle wave of the steps taken, so the same step of the
same episode looks the same in any evaluation layout.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import mujoco

from rrl_bench.perturb.camera import policy_cameras, turn_camera
from rrl_bench.perturb.lights import light_frames, place_light, sharpen_shadows
from rrl_bench.perturb.objects import MARGIN, REFERENCE_DISTANCE, TYPES, RandomObject, RandomObjectParams
from rrl_bench.perturb.params import Interval, Params
from rrl_bench.perturb.placement import VISIBLE_GROUPS
from rrl_bench.perturb.scene import bounding_radius, set_slot


@dataclass(frozen=True)
class MovingLightParams(Params):
    KIND = "moving_light"
    FIELDS = {
        "range": Interval((2.1, 2.1), lo=0.0, hi=20.0, doc="span of the light's path, metres in the Adroit frame"),
        "speed": Interval((0.08, 0.08), lo=0.0, hi=2.0, doc="metres per control step along the path"),
    }
    NEUTRAL = {"range": (0.0, 0.0), "speed": (0.0, 0.0)}
    range: tuple = FIELDS["range"].default
    speed: tuple = FIELDS["speed"].default


@dataclass(frozen=True)
class CameraJitterParams(Params):
    KIND = "camera_jitter"
    FIELDS = {
        "shift": Interval((0.0, 0.01), lo=0.0, hi=0.2, doc="per-step offset, metres at the reference distance"),
        "angle": Interval((0.0, 1.0), lo=0.0, hi=15.0, doc="per-step rotation about a random axis, degrees"),
    }
    NEUTRAL = {"shift": (0.0, 0.0), "angle": (0.0, 0.0)}
    shift: tuple = FIELDS["shift"].default
    angle: tuple = FIELDS["angle"].default


@dataclass(frozen=True)
class MovingObjectParams(RandomObjectParams):
    KIND = "moving_object"
    FIELDS = {
        **RandomObjectParams.FIELDS,
        "range": Interval((0.2, 0.3), lo=0.0, hi=5.0, doc="span of each object's path, metres at the reference distance"),
        "speed": Interval((0.01, 0.02), lo=0.0, hi=1.0, doc="metres per control step at the reference distance"),
    }
    NEUTRAL = {"size": (0.0, 0.0), "range": (0.0, 0.0), "speed": (0.0, 0.0)}
    range: tuple = FIELDS["range"].default
    speed: tuple = FIELDS["speed"].default


PATH_POINTS = 9  # checked along each object's path
PATH_HEADINGS = 12  # directions tried, in order, at each length
PATH_SHRINK = (1.0, 0.5, 0.25, 0.125)  # lengths tried; where no direction is clear at any, the object stays still


def _triangle(x: float) -> float:
    """0 -> 1 -> 0 over each unit of x."""
    return 1.0 - abs(2.0 * (x % 1.0) - 1.0)


class MovingLight:
    def __init__(self, params: MovingLightParams, scene):
        self.p, self.scene = params, scene
        self.frames = light_frames(scene)
        sharpen_shadows(scene.model)
        self.paths: list[tuple] = []

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        self.paths, out = [], []
        for f in self.frames:  # the same four draws per light whatever the ranges (sweeps share them)
            heading, phase = rng.uniform(0.0, 2 * np.pi), rng.uniform()
            span, speed = rng.uniform(*self.p.range), rng.uniform(*self.p.speed)
            axis = f.scale * (f.rotation @ np.array([np.cos(heading), np.sin(heading), 0.0]))
            centre = getattr(m, f.pos_field)[f.index].copy()  # where the episode (or an earlier kind) put it
            self.paths.append((f, centre, axis, span, speed, phase))
            out.append({"light": f.index, "heading": float(heading), "phase": float(phase), "span": float(span),
                        "speed": float(speed)})
        self.on_step(0)
        return {"lights": out}

    def on_step(self, t: int) -> None:
        m = self.scene.model
        for f, centre, axis, span, speed, phase in self.paths:
            along = span * (_triangle(phase + t * speed / (2 * span)) - 0.5) if span > 0 else 0.0
            place_light(m, f, centre + along * axis)

    def on_proprio(self, x, rng):
        return x


class CameraJitter:
    def __init__(self, params: CameraJitterParams, scene):
        self.p, self.scene = params, scene
        self.cams = policy_cameras(scene)
        self.rng = np.random.default_rng(0)
        self.base: dict = {}

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        fields = {c.pos_field for c in self.cams} | {c.rot_field for c in self.cams if c.rot_field}
        self.base = {f: getattr(m, f).copy() for f in fields}  # the episode's pose (camera-pose may have moved it)
        seed = int(rng.integers(2**63))
        self.rng = np.random.default_rng(seed)
        self.on_step(0)
        return {"step_seed": seed}

    def on_step(self, t: int) -> None:
        m = self.scene.model
        for f, v in self.base.items():
            getattr(m, f)[:] = v
        for cam in self.cams:
            direction = self.rng.normal(size=3)
            direction /= np.linalg.norm(direction) or 1.0
            getattr(m, cam.pos_field)[cam.id] += direction * self.rng.uniform(*self.p.shift) * cam.scale
            axis = self.rng.normal(size=3)
            axis /= np.linalg.norm(axis) or 1.0
            degrees = self.rng.uniform(*self.p.angle)
            if cam.rot_field:
                turn_camera(m, cam, axis, degrees)

    def on_proprio(self, x, rng):
        return x


class MovingObject(RandomObject):
    """random-object's placement, then a path per object; on_step slides it along."""

    def __init__(self, params: MovingObjectParams, scene):
        super().__init__(params, scene)
        self.paths: list[tuple] = []

    def apply(self, rng: np.random.Generator) -> dict:
        out = super().apply(rng)
        geo, m, p = self.geo, self.scene.model, self.p
        origin = geo.camera_ray(geo.cameras[0], 0.0, 0.0)[0]
        self.paths = []
        for k, obj in enumerate(out["objects"]):
            # the same draws per object whatever the ranges (sweeps share them)
            headings, phase = rng.normal(size=(PATH_HEADINGS, 3)), float(rng.uniform())
            span_u, speed_u = rng.uniform(size=2)
            if not obj["placed"]:
                continue
            g, start = int(self.scene.slots[k]), np.array(obj["pos"])
            ray = (start - origin) / np.linalg.norm(start - origin)
            axes = headings - np.outer(headings @ ray, ray)  # square to the view ray: the object crosses the image
            axes /= np.maximum(np.linalg.norm(axes, axis=1, keepdims=True), 1e-12)
            scale = obj["distance"] / REFERENCE_DISTANCE
            full = (p.range[0] + span_u * (p.range[1] - p.range[0])) * scale
            speed = (p.speed[0] + speed_u * (p.speed[1] - p.speed[0])) * scale
            gtype, size, quat = TYPES[obj["type"]], np.array(obj["size"]), np.array(obj["quat"])
            axis, span = axes[0], 0.0
            if full > 0:  # the first heading whose path is clear, at the longest span that is
                axis, span = next(((a, full * f) for f in PATH_SHRINK for a in axes
                                   if self._path_clear(g, gtype, size, quat, start, a, full * f, origin)), (axes[0], 0.0))
            set_slot(m, g, gtype, size, start, quat, np.array(obj["rgba"]))
            self.paths.append((g, start, axis, span, speed, phase))
            obj.update(path={"axis": axis.tolist(), "span": float(span), "speed": float(speed), "phase": phase})
        self.on_step(0)
        return out

    def _path_clear(self, g, gtype, size, quat, start, axis, span, origin) -> bool:
        """Every checked point of the path as clear as a reset position must be (objects.py)."""
        geo, m = self.geo, self.scene.model
        margin = MARGIN * geo.view_distance / REFERENCE_DISTANCE
        radius = bounding_radius(gtype, size)
        xmat = np.zeros(9)
        mujoco.mju_quat2Mat(xmat, quat)
        for f in np.linspace(0.0, 1.0, PATH_POINTS)[1:]:  # the start is the placed, clear position
            c = start + f * span * axis
            t = float(np.linalg.norm(c - origin))
            hit = mujoco.mj_ray(m, geo.scratch, origin, (c - origin) / t, VISIBLE_GROUPS, 1, self.scene.rig_body,
                                np.zeros(1, np.int32))  # the rig excluded: the object never hides itself
            if t - radius < 0.1 * geo.view_distance or (hit > 0 and t + radius + margin > hit):
                return False
            if not self._in_view(c):
                return False
            if not geo.clear_of_keepout(c, radius + margin):
                return False
            set_slot(m, g, gtype, size, c, quat, np.zeros(4))
            if not geo.clear_of_static(g, c, xmat, radius, margin):
                return False
        return True

    def _in_view(self, c) -> bool:
        """The point projects inside the first camera's image (random-object's `view` at most 1)."""
        geo = self.geo
        cam = geo.cameras[0]
        local = geo.scratch.cam_xmat[cam].reshape(3, 3).T @ (c - geo.scratch.cam_xpos[cam])
        if local[2] >= 0:  # behind the camera
            return False
        half = np.tan(np.radians(self.scene.model.cam_fovy[cam]) / 2) * -local[2]
        return bool(max(abs(local[0]), abs(local[1])) <= self.p.view[1] * half)

    def on_step(self, t: int) -> None:
        m, d = self.scene.model, self.scene.data
        for g, start, axis, span, speed, phase in self.paths:
            along = span * _triangle(phase + t * speed / (2 * span)) if span > 0 else 0.0
            m.geom_pos[g] = start + along * axis
            d.geom_xpos[g] = m.geom_pos[g]  # the rig body sits at the world origin, unrotated: this
            # frame's position without re-running kinematics (which would move the robot's frames)
