"""texture: procedural textures on the table, floor, walls and task objects, every episode.

The bank. Every model, clean included, gets the same textures and materials through
MjSpec (add_texture_bank, called from Condition.edit_spec), built with MuJoCo's texture
builtins: `checker`, `gradient` and `noise` (flat with random marks), VARIANTS colour
pairs each, drawn once from a fixed seed. Each pattern exists as a 2D texture (for planes:
floors, walls, repeated per metre) and a cube texture (every other geom, meshes included:
MuJoCo maps cube textures by object coordinates, so no texture coordinates are needed).
Appended last, the bank shifts no existing texture or material id, and nothing uses it
under `clean`, so clean frames are those of the model without it (tested).

Per episode. The surfaces are grouped: the static scene (geoms welded to the world:
table, floor, walls) by their own material and colour, and each task object
(TaskSpec.color_targets) likewise, so parts that looked alike still look alike. Each
group is retextured with probability `p`: a pattern from `patterns`, one of its colour
variants, and a tint (geom rgba, per channel ~ U(tint), alpha kept) that multiplies the
texture. Only geom_matid and geom_rgba change (restored at reset), so physics is untouched.
The skybox is left alone.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.colors import resolve_targets
from rrl_bench.perturb.params import Choices, Interval, Number, Params
from rrl_bench.perturb.scene import RIG_BODY

PATTERNS = ("checker", "gradient", "noise")
VARIANTS = 4  # colour pairs per pattern
BANK_PREFIX = "rrl_texture_"
BANK_SEED = 20260  # the bank's colours: fixed, the same in every model
PLANE_SIZE, CUBE_SIZE = 64, 32  # texture pixels (per face for cube textures)
PLANE_REPEAT = 4.0  # texture repeats per metre on planes


@dataclass(frozen=True)
class TextureParams(Params):
    KIND = "texture"
    FIELDS = {
        "p": Number(0.7, lo=0.0, hi=1.0, doc="probability that a surface group is retextured"),
        "patterns": Choices(PATTERNS, allowed=PATTERNS),
        "tint": Interval((0.3, 1.0), lo=0.0, hi=1.0, doc="per-channel multiplier of the texture"),
    }
    NEUTRAL = {"p": 0.0}  # strength 0 (sweeps): nothing retextured
    p: float = FIELDS["p"].default
    patterns: tuple = FIELDS["patterns"].default
    tint: tuple = FIELDS["tint"].default


def _name(pattern: str, variant: int, mapping: str) -> str:
    return f"{BANK_PREFIX}{pattern}_{variant}_{mapping}"


def add_texture_bank(spec: mujoco.MjSpec) -> None:
    """Append the texture bank to `spec` (idempotent)."""
    if any(t.name == _name(PATTERNS[0], 0, "plane") for t in spec.textures):
        return
    rng = np.random.default_rng(BANK_SEED)
    B, T = mujoco.mjtBuiltin, mujoco.mjtTexture
    for pattern in PATTERNS:
        for v in range(VARIANTS):
            rgb1, rgb2 = rng.uniform(0.0, 1.0, size=(2, 3))
            rgb2 = 1.0 - rgb1 if np.abs(rgb1 - rgb2).sum() < 0.6 else rgb2  # keep every pattern visible
            for mapping, ttype, size in (("plane", T.mjTEXTURE_2D, PLANE_SIZE), ("cube", T.mjTEXTURE_CUBE, CUBE_SIZE)):
                name = _name(pattern, v, mapping)
                kw = dict(name=name, type=ttype, width=size, height=size, rgb1=list(rgb1), rgb2=list(rgb2))
                if pattern == "checker":
                    kw.update(builtin=B.mjBUILTIN_CHECKER)
                elif pattern == "gradient":
                    kw.update(builtin=B.mjBUILTIN_GRADIENT)
                else:  # noise: flat rgb1 with random marks of rgb2
                    kw.update(builtin=B.mjBUILTIN_FLAT, mark=mujoco.mjtMark.mjMARK_RANDOM, random=0.35,
                              markrgb=list(rgb2))
                spec.add_texture(**kw)
                mat = spec.add_material(name=name, rgba=[1, 1, 1, 1], specular=0.2, shininess=0.2, reflectance=0.0)
                mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
                if mapping == "plane":
                    mat.texuniform = True
                    mat.texrepeat = [PLANE_REPEAT, PLANE_REPEAT]


@dataclass(frozen=True)
class SurfaceGroup:
    label: str
    geoms: tuple[int, ...]
    planes: tuple[bool, ...]  # per geom: planes take the 2D texture, the rest the cube one


def surface_groups(model, task) -> list[SurfaceGroup]:
    """The static scene and the task objects, grouped by (owner, material, colour)."""
    rig = model.body(RIG_BODY).id
    owner: dict[int, str] = {}
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b != rig and model.body_weldid[b] == 0 and model.geom_group[g] <= 2 and model.geom_rgba[g, 3] > 0:
            owner[g] = "scene"
    if task.color_targets:
        for g, name in resolve_targets(model, task)[0].items():
            owner.setdefault(g, name)
    groups: dict[tuple, list[int]] = {}
    for g, who in owner.items():
        groups.setdefault((who, int(model.geom_matid[g]), tuple(np.round(model.geom_rgba[g], 4))), []).append(g)
    plane = mujoco.mjtGeom.mjGEOM_PLANE
    return [SurfaceGroup(f"{who}:{k}", tuple(gs), tuple(bool(model.geom_type[g] == plane) for g in gs))
            for k, ((who, _, _), gs) in enumerate(groups.items())]


class Texture:
    def __init__(self, params: TextureParams, scene):
        self.p, self.scene = params, scene
        m = scene.model
        try:
            self.bank = {(pat, v, mp): m.material(_name(pat, v, mp)).id
                         for pat in PATTERNS for v in range(VARIANTS) for mp in ("plane", "cube")}
        except KeyError:
            raise RuntimeError(f"{scene.task.id}: the model has no texture bank; build it through "
                               "Condition.edit_spec") from None
        self.groups = surface_groups(m, scene.task)
        scene.track_colors([g for grp in self.groups for g in grp.geoms], [])

    def apply(self, rng: np.random.Generator) -> dict:
        m, p = self.scene.model, self.p
        out = []
        for grp in self.groups:
            # the same draws per group whatever the parameters, so a sweep's levels share them
            u, pick, variant = rng.uniform(size=3)
            tint = rng.uniform(size=3)
            if u >= p.p:
                continue
            pattern = p.patterns[min(int(pick * len(p.patterns)), len(p.patterns) - 1)]
            v = min(int(variant * VARIANTS), VARIANTS - 1)
            rgb = p.tint[0] + tint * (p.tint[1] - p.tint[0])
            for g, is_plane in zip(grp.geoms, grp.planes):
                m.geom_matid[g] = self.bank[(pattern, v, "plane" if is_plane else "cube")]
                m.geom_rgba[g, :3] = rgb
            out.append({"surface": grp.label, "pattern": pattern, "variant": v, "tint": rgb.tolist()})
        return {"surfaces": out}

    def on_proprio(self, x, rng):
        return x
