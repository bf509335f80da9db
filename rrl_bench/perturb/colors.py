"""object-color: recolour the task-relevant objects (TaskSpec.color_targets), every episode.

Paper: rgb = U(0.8, 1.2) * rgb + U(-0.52, 0.52), clipped to [0, 1]; each channel draws
its own scale and offset; alpha is kept. A target name is a body (every visible geom and
site of its subtree, group 0-2 and alpha > 0, is recoloured), else a geom, else a site
(e.g. Meta-World reach's goal marker, a site of the world body).

Where a colour comes from: MuJoCo draws a geom in its own rgba unless that rgba is the
default (0.5, 0.5, 0.5, 1) and the geom has a material, in which case the material's rgba
is used (textures are multiplied by either). So a slot is
  material  when the colour comes from a material that only target geoms take their
            colour from: model.mat_rgba changes (one draw for all its geoms);
  geom      otherwise: model.geom_rgba changes, one draw per (target, colour) group, so
            the parts of one object that shared a colour still share one;
  site      site_rgba, grouped the same way.
A textured material (relocate's wooden ball) shows texture x rgba, and its rgba is white:
the paper's formula then clips to white for most draws (no visible change at 2 of 5 seeds).
Its base colour is therefore the colour one sees, the texture's mean times rgba; the
perturbed colour replaces the texture (unbound for the episode, restored at reset). A geom whose
            colour comes from a material shared with non-target geoms (none of the
            twelve tasks) gets its own rgba set from the perturbed material colour,
            which leaves the other users of the material alone.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.perturb.params import Interval, Params

DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], np.float32)


@dataclass(frozen=True)
class ObjectColorParams(Params):
    KIND = "object_color"
    FIELDS = {
        "scale": Interval((0.8, 1.2), lo=0.0, doc="per-channel multiplier"),
        "offset": Interval((-0.52, 0.52), lo=-1.0, hi=1.0, doc="per-channel offset"),
    }
    NEUTRAL = {"scale": (1.0, 1.0), "offset": (0.0, 0.0)}
    scale: tuple = FIELDS["scale"].default
    offset: tuple = FIELDS["offset"].default


@dataclass(frozen=True)
class ColorSlot:
    label: str
    kind: str  # "material" | "geom" | "site"
    index: int | None  # material id (material slots)
    geoms: tuple[int, ...]  # geom ids (geom slots) or site ids (site slots)
    base: tuple[float, float, float, float]
    textured: bool = False  # a material slot whose texture is replaced by the perturbed colour


def _subtree(model, root: int) -> set[int]:
    out = {root}
    for b in range(root + 1, model.nbody):  # bodies are numbered depth first
        if model.body_parentid[b] in out:
            out.add(b)
    return out


def resolve_targets(model, task) -> tuple[dict[int, str], dict[int, str]]:
    """Visible target geoms and sites: a name is a body (its subtree), else a geom, else a site."""
    geoms: dict[int, str] = {}
    sites: dict[int, str] = {}
    for name in task.color_targets:
        for kind in ("body", "geom", "site"):
            try:
                idx = getattr(model, kind)(name).id
            except KeyError:
                continue
            break
        else:
            raise ValueError(f"{task.id}: color target {name!r} is neither a body, a geom nor a site of the model")
        if kind == "body":
            sub = _subtree(model, idx)
            gs = [g for g in range(model.ngeom) if model.geom_bodyid[g] in sub]
            ss = [i for i in range(model.nsite) if model.site_bodyid[i] in sub]
        else:
            gs, ss = ([idx], []) if kind == "geom" else ([], [idx])
        for g in gs:
            if model.geom_group[g] <= 2 and model.geom_rgba[g, 3] > 0:
                geoms.setdefault(g, name)
        for i in ss:
            if model.site_group[i] <= 2 and model.site_rgba[i, 3] > 0:
                sites.setdefault(i, name)
    if not geoms and not sites:
        raise ValueError(f"{task.id}: color targets {list(task.color_targets)} have nothing visible")
    return geoms, sites


def _texture_mean_rgb(model, tex: int) -> np.ndarray:
    """Mean colour (0-1) of a texture's RGB(A) bytes."""
    n = model.tex_width[tex] * model.tex_height[tex] * model.tex_nchannel[tex]
    data = model.tex_data[model.tex_adr[tex]: model.tex_adr[tex] + n].reshape(-1, model.tex_nchannel[tex])
    return data[:, :3].mean(0) / 255.0


def color_slots(model, task) -> list[ColorSlot]:
    target_geoms, target_sites = resolve_targets(model, task)

    def from_material(g):
        return model.geom_matid[g] >= 0 and np.array_equal(model.geom_rgba[g], DEFAULT_RGBA)

    users: dict[int, set[int]] = {}
    for g in range(model.ngeom):
        if from_material(g):
            users.setdefault(int(model.geom_matid[g]), set()).add(g)
    site_mats = {int(model.site_matid[i]) for i in range(model.nsite) if model.site_matid[i] >= 0}
    slots: list[ColorSlot] = []
    seen_mats: set[int] = set()
    groups: dict[tuple, list[int]] = {}
    for g, name in target_geoms.items():
        mat = int(model.geom_matid[g])
        if from_material(g) and users[mat] <= set(target_geoms) and mat not in site_mats:
            if mat not in seen_mats:
                seen_mats.add(mat)
                tex = int(model.mat_texid[mat].max())
                base = model.mat_rgba[mat].copy()
                if tex >= 0:
                    base[:3] *= _texture_mean_rgb(model, tex)
                slots.append(ColorSlot(f"material:{model.material(mat).name or mat}", "material", mat, (),
                                       tuple(float(x) for x in base), textured=tex >= 0))
            continue
        colour = model.mat_rgba[mat] if from_material(g) else model.geom_rgba[g]
        groups.setdefault((name, "geom", tuple(float(x) for x in colour)), []).append(g)
    for i, name in target_sites.items():
        mat = int(model.site_matid[i])
        use_mat = mat >= 0 and np.array_equal(model.site_rgba[i], DEFAULT_RGBA)
        colour = model.mat_rgba[mat] if use_mat else model.site_rgba[i]
        groups.setdefault((name, "site", tuple(float(x) for x in colour)), []).append(i)
    for (name, kind, colour), items in groups.items():
        slots.append(ColorSlot(f"{kind}:{name}:{len(slots)}", kind, None, tuple(items), colour))
    return slots


class ObjectColor:
    def __init__(self, params: ObjectColorParams, scene):
        self.p, self.scene = params, scene
        self.slots = color_slots(scene.model, scene.task)
        scene.track_colors([g for s in self.slots if s.kind == "geom" for g in s.geoms],
                           [s.index for s in self.slots if s.kind == "material"],
                           [i for s in self.slots if s.kind == "site" for i in s.geoms])

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        out = []
        for slot in self.slots:
            scale = rng.uniform(*self.p.scale, size=3)
            offset = rng.uniform(*self.p.offset, size=3)
            rgb = np.clip(scale * np.array(slot.base[:3]) + offset, 0.0, 1.0)
            rgba = np.array([*rgb, slot.base[3]])
            if slot.kind == "material":
                m.mat_rgba[slot.index] = rgba
                if slot.textured:
                    m.mat_texid[slot.index] = -1
            elif slot.kind == "geom":
                m.geom_rgba[list(slot.geoms)] = rgba
            else:
                m.site_rgba[list(slot.geoms)] = rgba
            out.append({"slot": slot.label, "rgb": rgb.tolist()})
        return {"slots": out}

    def on_proprio(self, x, rng):
        return x
