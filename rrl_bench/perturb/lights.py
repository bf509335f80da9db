"""light-position and light-direction: move the scene's own lights, every episode.

The paper's ranges are for Adroit's single spotlight at (-1, -1, 4) aimed at the table
centre (0, 0, 0): position ~ U([-1, -1, 2], [0.5, 0.5, 5]), direction ~
U([-0.25, -0.25, -1], [0.25, 0.25, -0.5]) (normalised). We move the existing lights, as
the paper did, and add none (the rig has no lights, so clean renders as upstream).
Every light of the model is perturbed, each with its own draw (Adroit and DMC have one,
Meta-World three).

Other scenes get the same ranges through the similarity that carries Adroit's light onto
theirs: each light has an anchor (where its axis meets the ground plane z = 0 of its
frame; the table or floor in all twelve tasks), a scale s = |light - anchor| / sqrt(18)
and a rotation R taking Adroit's light direction onto its own. A sample q from the
paper's box becomes anchor + s * R @ q (position) or R @ q / |q| (direction). For Adroit
s = 1, R = I and anchor = 0, so the draws are exactly the paper's.

Light modes: fixed lights are moved in their body frame (model.light_pos/light_dir);
lights that track a body or its centre of mass (DMC cheetah, walker) keep tracking, with
the offset moved (model.light_pos0 or light_poscom0, and light_dir0). A directional light has no position:
light-position turns it to shine from the sampled position onto the anchor (the sun
moved), light-direction sets its direction. A spotlight keeps its direction under
light-position and its position under light-direction.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.params import Interval, Params, PresetError, Vec3

ADROIT_LIGHT_POS = np.array([-1.0, -1.0, 4.0])
ADROIT_LIGHT_DIR = np.array([1.0, 1.0, -4.0]) / np.sqrt(18.0)
ADROIT_LIGHT_DIST = float(np.sqrt(18.0))  # light to table centre


@dataclass(frozen=True)
class LightPositionParams(Params):
    KIND = "light_position"
    FIELDS = {
        "low": Vec3((-1.0, -1.0, 2.0), "box corner, paper's Adroit frame (metres)"),
        "high": Vec3((0.5, 0.5, 5.0), "box corner, paper's Adroit frame (metres)"),
    }
    NEUTRAL = {"low": (-1.0, -1.0, 4.0), "high": (-1.0, -1.0, 4.0)}  # the light where it is
    low: tuple = FIELDS["low"].default
    high: tuple = FIELDS["high"].default

    def check(self, where):
        if any(a > b for a, b in zip(self.low, self.high)):
            raise PresetError(f"{where}: low {list(self.low)} exceeds high {list(self.high)}")


@dataclass(frozen=True)
class LightDirectionParams(Params):
    KIND = "light_direction"
    FIELDS = {
        "low": Vec3((-0.25, -0.25, -1.0), "box corner of the unnormalised direction"),
        "high": Vec3((0.25, 0.25, -0.5), "box corner of the unnormalised direction"),
    }
    NEUTRAL = {"low": (0.25, 0.25, -1.0), "high": (0.25, 0.25, -1.0)}  # (1, 1, -4) / 4: the light's own
    low: tuple = FIELDS["low"].default
    high: tuple = FIELDS["high"].default

    def check(self, where):
        if any(a > b for a, b in zip(self.low, self.high)):
            raise PresetError(f"{where}: low {list(self.low)} exceeds high {list(self.high)}")
        lo, hi = np.array(self.low), np.array(self.high)
        nearest = np.clip(0.0, lo, hi)
        if np.linalg.norm(nearest) < 0.1:
            raise PresetError(f"{where}: the box must stay at least 0.1 away from the zero vector")


@dataclass(frozen=True)
class LightIntensityParams(Params):
    KIND = "light_intensity"
    FIELDS = {"scale": Interval((0.55, 1.9), lo=0.0, hi=10.0,
                                doc="factor on each light's diffuse and specular colour, one draw per light")}
    NEUTRAL = {"scale": (1.0, 1.0)}
    scale: tuple = FIELDS["scale"].default


@dataclass(frozen=True)
class LightColorParams(Params):
    KIND = "light_color"
    FIELDS = {"tint": Interval((0.6, 1.4), lo=0.0, hi=10.0,
                               doc="factor on each colour channel of each light, drawn per channel")}
    NEUTRAL = {"tint": (1.0, 1.0)}
    tint: tuple = FIELDS["tint"].default


class LightFrame:
    """One light's similarity to the paper's Adroit light, in the frame its fields live in."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, i: int):
        self.index = i
        self.mode = int(model.light_mode[i])
        self.tracking = self.mode in (mujoco.mjtCamLight.mjCAMLIGHT_TRACK, mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM)
        self.directional = bool(model.light_directional[i])
        # where mj_camlight reads them: TRACK adds light_pos0 to the body position,
        # TRACKCOM adds light_poscom0 to the subtree centre of mass; both use light_dir0
        self.pos_field = {mujoco.mjtCamLight.mjCAMLIGHT_TRACK: "light_pos0",
                          mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM: "light_poscom0"}.get(self.mode, "light_pos")
        self.dir_field = "light_dir0" if self.tracking else "light_dir"
        pos = getattr(model, self.pos_field)[i].astype(np.float64)
        direction = getattr(model, self.dir_field)[i].astype(np.float64)
        direction /= np.linalg.norm(direction)
        world_z = float(data.light_xpos[i][2])
        world_dz = float(data.light_xdir[i][2])
        if world_z > 0 and world_dz < -0.1:
            dist = world_z / -world_dz
        else:  # not aimed at the ground: use the distance to the model's centre
            dist = float(np.linalg.norm(data.light_xpos[i] - model.stat.center)) or 1.0
        self.anchor = pos + dist * direction
        self.scale = dist / ADROIT_LIGHT_DIST
        self.rotation = _rotation_between(ADROIT_LIGHT_DIR, direction)

    def position(self, q: np.ndarray) -> np.ndarray:
        return self.anchor + self.scale * (self.rotation @ q)

    def direction(self, v: np.ndarray) -> np.ndarray:
        v = self.rotation @ v
        return v / np.linalg.norm(v)


def light_frames(scene) -> list[LightFrame]:
    m = scene.model
    data = scene.posed_copy()
    return [LightFrame(m, data, i) for i in range(m.nlight)]


# A moved light sees the table at grazing angles from further away, and MuJoCo's shadow
# depth test then speckles it (shadow acne: 0.5-0.85% of pixels off their neighbours at the
# 1024 map, against 0.42-0.47% with the 4096 map). The shadow pass takes its near plane
# from the scene's znear; 0.001 (of the extent) brings the 1024 map to 0.46-0.50%, and
# the camera views keep a 24-bit depth buffer's worth of precision at their metre range.
SHADOW_ZNEAR = 0.001


def sharpen_shadows(model: mujoco.MjModel) -> None:
    model.vis.map.znear = min(float(model.vis.map.znear), SHADOW_ZNEAR)


def place_light(m: mujoco.MjModel, f: LightFrame, pos: np.ndarray) -> np.ndarray | None:
    """Put light f at pos; a directional light (no position) is turned to shine from there onto
    its anchor (the sun moved), and its new direction returned."""
    getattr(m, f.pos_field)[f.index] = pos
    if not f.directional:
        return None
    d = (f.anchor - pos) / np.linalg.norm(f.anchor - pos)
    getattr(m, f.dir_field)[f.index] = d
    return d


class LightPosition:
    def __init__(self, params: LightPositionParams, scene):
        self.p, self.scene = params, scene
        self.frames = light_frames(scene)
        sharpen_shadows(scene.model)

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        out = []
        for f in self.frames:
            q = rng.uniform(self.p.low, self.p.high)
            pos = f.position(q)
            entry = {"light": f.index, "sample": q.tolist(), "pos": pos.tolist()}
            d = place_light(m, f, pos)
            if d is not None:
                entry["dir"] = d.tolist()
            out.append(entry)
        return {"lights": out}

    def on_proprio(self, x, rng):
        return x


class LightDirection:
    def __init__(self, params: LightDirectionParams, scene):
        self.p, self.scene = params, scene
        self.frames = light_frames(scene)
        sharpen_shadows(scene.model)

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        out = []
        for f in self.frames:
            v = rng.uniform(self.p.low, self.p.high)
            d = f.direction(v)
            getattr(m, f.dir_field)[f.index] = d
            out.append({"light": f.index, "sample": v.tolist(), "dir": d.tolist()})
        return {"lights": out}

    def on_proprio(self, x, rng):
        return x


class _LightColour:
    """Scale every scene light's diffuse and specular colour from the compiled values
    (OpenGL does not clamp a light's colour, so a factor above 1 brightens even a white light):
    factor(rng, n_lights) gives (n_lights, 1 or 3)."""
    FIELDS = ("light_diffuse", "light_specular")

    def __init__(self, params, scene):
        self.p, self.scene = params, scene
        self.base = {f: getattr(scene.model, f).copy() for f in self.FIELDS}

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        factors = self.factor(rng, m.nlight)
        for f in self.FIELDS:
            getattr(m, f)[:] = self.base[f] * factors
        return {"lights": [{"light": i, "factor": factors[i].tolist(), "diffuse": m.light_diffuse[i].tolist()}
                           for i in range(m.nlight)]}

    def on_proprio(self, x, rng):
        return x


class LightIntensity(_LightColour):
    def factor(self, rng, n):
        return rng.uniform(*self.p.scale, size=(n, 1))


class LightColor(_LightColour):
    def factor(self, rng, n):
        return rng.uniform(*self.p.tint, size=(n, 3))


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a onto unit vector b."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:  # opposite: half a turn about any axis perpendicular to a
        p = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        p /= np.linalg.norm(p)
        return 2 * np.outer(p, p) - np.eye(3)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)
