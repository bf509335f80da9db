"""Moving factors: change within an episode, every control step (the Distracting Control Suite's
dynamic distractors, RL-ViGen's moving light).

  moving-light    every scene light slides back and forth along a horizontal line through
                  where the episode put it: a span U(range) metres and a speed U(speed)
                  metres per step, in the paper's Adroit frame (carried onto other scenes
                  as light-position's draws are, lights.py); RL-ViGen's Adroit setting
                  moves it over 1.2 m at 0.04 per step (easy) and 3.0 m at 0.12 (hard);
  camera-jitter   every step, each policy camera is shifted by U(shift) (metres at the
                  reference distance, camera.py) and turned by U(angle) degrees about a random
                  axis, around the episode's pose: the jitter never accumulates.

Both draw their episode parameters at reset from the condition's stream (camera-jitter also
seeds its per-step stream there), so every method sees the same motion on the same episode
seeds. They change runtime fields only, then recompute the light and camera frames
(mj_camlight), never the physics: `state` is bit-identical to clean's while the pixels change
from step to step (tested). Position along the light's path is a triangle wave of the steps
taken, so the same step of the same episode is lit the same way in any evaluation layout.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.perturb.camera import policy_cameras, turn_camera
from rrl_bench.perturb.lights import light_frames, place_light, sharpen_shadows
from rrl_bench.perturb.params import Interval, Params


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
