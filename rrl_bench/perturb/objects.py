"""random-object: inject primitives (sphere, capsule, ellipsoid, cylinder, box) into view.

Per episode: `count` objects, each with a random type, size (three values ~ U(size),
used as the primitive's MuJoCo size vector), orientation (uniform), colour (rgb ~
U(rgb)) and position: in view of the task's first camera, within `view` of the image
centre, at a `depth` fraction of the distance to the first surface along that pixel's
ray, and clear of every other geom for the whole episode (see `placement.py`). The
first object is always placed (after many tries at a smaller size, where free space is
scarce: Adroit relocate, Meta-World); further objects are best effort, and an object
left out says `"placed": false` in the episode's parameters.

Sizes are apparent: metres as seen from the paper's viewing distance (0.86 m, Adroit
door's top camera to the table). An object placed t metres from the camera is scaled by
t / 0.86, so it covers as much of the image as the paper's object on Adroit's table,
whether free space puts it near the camera, far behind the workspace, or in cartpole's
distant view. The objects are rig geoms: they never collide (contype = conaffinity = 0);
slots not used are hidden. Strength s scales the size range by s (0: nothing injected).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.params import Choices, Count, Interval, Params
from rrl_bench.perturb.scene import N_SLOTS, bounding_radius, set_slot

TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
}
REFERENCE_DISTANCE = 0.86  # metres: adroit/door's top camera to the table, along its axis
MARGIN = 0.02  # clearance to anything else, metres at the reference distance
FIRST_TRIES = 1500  # the first object is always placed: this many tries, then smaller sizes
EXTRA_TRIES = 300  # further objects are best effort (a crowded view leaves them out, said in params)
SHRINK = (1.0, 0.7, 0.5, 0.35)


@dataclass(frozen=True)
class RandomObjectParams(Params):
    KIND = "random_object"
    FIELDS = {
        "count": Count((1, 1), lo=1, hi=N_SLOTS, doc="objects per episode"),
        "size": Interval((0.03, 0.04), lo=0.001, hi=1.0, doc="metres at the reference distance"),
        "types": Choices(tuple(TYPES), allowed=tuple(TYPES)),
        "rgb": Interval((0.0, 1.0), lo=0.0, hi=1.0, doc="per-channel colour range"),
        "view": Interval((0.0, 0.8), lo=0.0, hi=1.0, doc="|u|, |v| of the centre, fraction of the half-image"),
        "depth": Interval((0.5, 0.95), lo=0.05, hi=1.0, doc="fraction of the distance to the first surface hit"),
    }
    NEUTRAL = {"size": (0.0, 0.0)}  # strength 0 (sweeps): nothing injected; in between, smaller objects
    count: tuple = FIELDS["count"].default
    size: tuple = FIELDS["size"].default
    types: tuple = FIELDS["types"].default
    rgb: tuple = FIELDS["rgb"].default
    view: tuple = FIELDS["view"].default
    depth: tuple = FIELDS["depth"].default


class RandomObject:
    def __init__(self, params: RandomObjectParams, scene):
        self.p, self.scene = params, scene
        self.geo = scene.geometry()

    def apply(self, rng: np.random.Generator) -> dict:
        geo, m, p = self.geo, self.scene.model, self.p
        geo.begin_episode()
        if p.size[1] <= 0.0:  # strength 0: no object, and the scene exactly clean's
            return {"objects": []}
        count = int(rng.integers(p.count[0], p.count[1] + 1))
        margin = MARGIN * self.geo.view_distance / REFERENCE_DISTANCE
        cam = geo.cameras[0]
        placed: list[tuple[np.ndarray, float]] = []
        out = []
        for k in range(count):
            g = int(self.scene.slots[k])
            name = p.types[int(rng.integers(len(p.types)))]
            gtype = TYPES[name]
            size0 = rng.uniform(*p.size, size=3)
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            rgba = np.array([*rng.uniform(*p.rgb, size=3), 1.0])
            xmat = np.zeros(9)
            mujoco.mju_quat2Mat(xmat, quat)
            pos, tries = None, 0
            for shrink in (SHRINK if k == 0 else SHRINK[:1]):
                budget = FIRST_TRIES if k == 0 else EXTRA_TRIES
                while pos is None and budget > 0:
                    budget -= 1
                    tries += 1
                    u, v = (rng.uniform(p.view[0], p.view[1], size=2) * rng.choice([-1.0, 1.0], size=2))
                    origin, ray = geo.camera_ray(cam, u, v)
                    hit = geo.ray_any(origin, ray)
                    far = hit if hit > 0 else 1.5 * geo.view_distance
                    t = rng.uniform(*p.depth) * far
                    c = origin + t * ray
                    size = size0 * shrink * (t / REFERENCE_DISTANCE)
                    radius = bounding_radius(gtype, size)
                    if t - radius < 0.1 * geo.view_distance or (hit > 0 and t + radius + margin > hit):
                        continue
                    if not geo.clear_of_keepout(c, radius + margin):
                        continue
                    if any(np.linalg.norm(c - c2) <= radius + r2 + margin for c2, r2 in placed):
                        continue
                    set_slot(m, g, gtype, size, c, quat, rgba)  # shaped for the exact distance check
                    if not geo.clear_of_static(g, c, xmat, radius, margin):
                        continue
                    pos = c
                if pos is not None:
                    break
            if pos is None:  # no free place found: leave this slot hidden, and say so
                self.scene.restore_slot(k)
                out.append({"type": name, "placed": False})
                continue
            set_slot(m, g, gtype, size, pos, quat, rgba)
            placed.append((pos, radius))
            out.append({"type": name, "placed": True, "size": size.tolist(), "pos": pos.tolist(),
                        "quat": quat.tolist(), "rgba": rgba.tolist(), "distance": float(np.linalg.norm(pos - origin)),
                        "tries": tries})
        return {"objects": out}

    def on_proprio(self, x, rng):
        return x
