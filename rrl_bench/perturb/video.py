"""moving-background: the static scene's surfaces play procedural clips, a new frame every step.

The video-like distractor of DMC-GB and the Distracting Control Suite, made here: no image
or video data ships or downloads. The clips. Every model, clean included, gets CLIPS clips
of FRAMES frames through MjSpec (add_video_bank, called from Condition.edit_spec after the
texture bank), drawn once from a fixed seed: each frame is a sum of three coloured plane
waves travelling across the image, periodic in space (the texture tiles without seams) and
in time (the clip loops without a jump). Each frame exists as a 2D texture (planes) and a
cube texture (every other geom), with a material, as texture.py's bank does; nothing uses
them under `clean`, so clean frames are those of the model without them (tested).

Per episode. texture.py's static-scene groups (table, floor, walls; the task objects are
left alone: this is the background) each play a clip with probability `p`, from a random
start frame at U(speed) frames per control step, tinted (geom rgba ~ U(tint), alpha kept).
Every step only geom_matid changes (restored at reset): the physics is untouched, and
nothing is uploaded to the renderer, which holds every frame from the start.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.params import Interval, Number, Params
from rrl_bench.perturb.textures import surface_groups

CLIPS = 3
FRAMES = 16  # a loop of this many frames
VIDEO_PREFIX = "rrl_video_"
VIDEO_SEED = 20261
PLANE_SIZE, CUBE_SIZE = 32, 16  # texture pixels (per face for cube textures): the waves are at most 3 per side
PLANE_REPEAT = 1.5  # repeats per metre on planes: waves a few tens of centimetres long
WAVES = 3


@dataclass(frozen=True)
class MovingBackgroundParams(Params):
    KIND = "moving_background"
    FIELDS = {
        "p": Number(0.8, lo=0.0, hi=1.0, doc="probability that a static surface group plays a clip"),
        "speed": Interval((0.5, 1.0), lo=0.0, hi=float(FRAMES), doc="clip frames per control step"),
        "tint": Interval((0.5, 1.0), lo=0.0, hi=1.0, doc="per-channel multiplier of the clip"),
    }
    NEUTRAL = {"p": 0.0}  # strength 0 (sweeps): no surface plays
    p: float = FIELDS["p"].default
    speed: tuple = FIELDS["speed"].default
    tint: tuple = FIELDS["tint"].default


def _name(clip: int, frame: int, mapping: str) -> str:
    return f"{VIDEO_PREFIX}{clip}_{frame}_{mapping}"


def clip_frames(clip: int, size: int) -> np.ndarray:
    """(FRAMES, size, size, 3) uint8: three plane waves, integer cycles per image and per loop."""
    rng = np.random.default_rng(VIDEO_SEED + clip)
    y, x = np.mgrid[0:size, 0:size] / size
    t = np.arange(FRAMES)[:, None, None] / FRAMES
    out = np.zeros((FRAMES, size, size, 3))
    for _ in range(WAVES):
        kx, ky = rng.integers(-3, 4, size=2)
        kx = kx if kx or ky else 1
        cycles = int(rng.integers(1, 3)) * rng.choice([-1, 1])
        phase = rng.uniform(0, 2 * np.pi)
        colour = rng.uniform(0.0, 1.0, size=3)
        wave = 0.5 + 0.5 * np.sin(2 * np.pi * (kx * x + ky * y + cycles * t) + phase)
        out += wave[..., None] * colour
    out /= out.max()
    return np.round(out * 255).astype(np.uint8)


def add_video_bank(spec: mujoco.MjSpec) -> None:
    """Append the clips' frames to `spec` (idempotent)."""
    if any(t.name == _name(0, 0, "plane") for t in spec.textures):
        return
    T = mujoco.mjtTexture
    for c in range(CLIPS):
        planes, cubes = clip_frames(c, PLANE_SIZE), clip_frames(c, CUBE_SIZE)
        for k in range(FRAMES):
            for mapping, ttype, img in (("plane", T.mjTEXTURE_2D, planes[k]),
                                        ("cube", T.mjTEXTURE_CUBE, np.tile(cubes[k], (6, 1, 1)))):
                name = _name(c, k, mapping)
                tex = spec.add_texture(name=name, type=ttype, width=img.shape[1], height=img.shape[0], nchannel=3)
                tex.data = img.tobytes()
                mat = spec.add_material(name=name, rgba=[1, 1, 1, 1], specular=0.1, shininess=0.1, reflectance=0.0)
                mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
                if mapping == "plane":
                    mat.texuniform = True
                    mat.texrepeat = [PLANE_REPEAT, PLANE_REPEAT]


class MovingBackground:
    def __init__(self, params: MovingBackgroundParams, scene):
        self.p, self.scene = params, scene
        m = scene.model
        try:
            self.bank = np.array([[[m.material(_name(c, k, mp)).id for mp in ("plane", "cube")]
                                   for k in range(FRAMES)] for c in range(CLIPS)])  # (clip, frame, mapping)
        except KeyError:
            raise RuntimeError(f"{scene.task.id}: the model has no video bank; build it through "
                               "Condition.edit_spec") from None
        self.groups = [g for g in surface_groups(m, scene.task) if g.label.startswith("scene:")]
        if not self.groups:
            raise RuntimeError(f"moving-background: {scene.task.id} has no static surface to play a clip on")
        scene.track_colors([g for grp in self.groups for g in grp.geoms], [])
        self.playing: list[tuple] = []

    def apply(self, rng: np.random.Generator) -> dict:
        m, p = self.scene.model, self.p
        self.playing, out = [], []
        for grp in self.groups:
            u, pick, start, speed_u = rng.uniform(size=4)  # the same draws whatever the parameters
            tint = rng.uniform(size=3)
            if u >= p.p:
                continue
            clip = min(int(pick * CLIPS), CLIPS - 1)
            speed = p.speed[0] + speed_u * (p.speed[1] - p.speed[0])
            rgb = p.tint[0] + tint * (p.tint[1] - p.tint[0])
            geoms = np.array(grp.geoms)
            for g in geoms:
                m.geom_rgba[g, :3] = rgb
            mapping = np.where(np.array(grp.planes), 0, 1)
            self.playing.append((geoms, mapping, clip, start * FRAMES, speed))
            out.append({"surface": grp.label, "clip": clip, "start": float(start * FRAMES), "speed": float(speed),
                        "tint": rgb.tolist()})
        self.on_step(0)
        return {"surfaces": out}

    def on_step(self, t: int) -> None:
        m = self.scene.model
        for geoms, mapping, clip, start, speed in self.playing:
            m.geom_matid[geoms] = self.bank[clip, int(start + t * speed) % FRAMES, mapping]

    def on_proprio(self, x, rng):
        return x
