"""Dynamics factors: object-mass, object-friction, joint-damping, object-size. They change the
physics by design.

A family apart from the visual and sensor conditions (Kind.family "dynamics", reported as
such): a policy's score under one measures robustness to the task's physics, not to what it
sees. Each scales compiled model fields by a factor drawn per episode, from the values the
scene was compiled with (restored at every reset, Scene.restore), so nothing accumulates:
  object-mass      body_mass and body_inertia of the task objects' bodies (TaskSpec.color_targets:
                   a body and its subtree, or a geom's body), one factor per body;
  object-friction  geom_friction (sliding, torsional, rolling) of every geom of those bodies,
                   one factor per body (MuJoCo takes the larger of two touching geoms' friction);
  joint-damping    dof_damping of every degree of freedom, one factor for the episode;
  object-size      each task object (a target body and its subtree; a target inside another's
                   subtree belongs to it) scaled about its root body's origin by one factor:
                   geom sizes and offsets, bounding data (rbound, aabb, the body's collision
                   BVH), sites, joint anchors, child-body offsets and centres of mass; masses
                   kept (inertia x factor^2), so it is orthogonal to object-mass. Only objects
                   made of primitive geoms can be resized at runtime (a mesh is compiled into
                   its collision data): a task without one (robosuite pick-place-can) says so
                   in one line when the condition is bound (a suite's preflight binds it first).
Apart from object-size, nothing here is drawn by the renderer, so at reset the frames equal
clean's (tested; object-size changes the objects' pixels only); after a
mass change the model's derived constants (subtree masses, inverse weights) are recomputed with
mj_setConst, keeping the cameras and lights other kinds placed. Ranges follow The Colosseum's
spirit (object mass and friction varied about their nominal values); ours are symmetric in log:
easy 0.8-1.25, medium 0.67-1.5, hard 0.5-2.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.params import Interval, Params


def _scale_field(doc: str) -> Interval:
    return Interval((0.67, 1.5), lo=0.01, hi=100.0, doc=doc)


@dataclass(frozen=True)
class ObjectMassParams(Params):
    KIND = "object_mass"
    FIELDS = {"scale": _scale_field("factor on each task object body's mass and inertia")}
    NEUTRAL = {"scale": (1.0, 1.0)}
    scale: tuple = FIELDS["scale"].default


@dataclass(frozen=True)
class ObjectFrictionParams(Params):
    KIND = "object_friction"
    FIELDS = {"scale": _scale_field("factor on the friction of each task object body's geoms")}
    NEUTRAL = {"scale": (1.0, 1.0)}
    scale: tuple = FIELDS["scale"].default


@dataclass(frozen=True)
class JointDampingParams(Params):
    KIND = "joint_damping"
    FIELDS = {"scale": _scale_field("factor on every degree of freedom's damping")}
    NEUTRAL = {"scale": (1.0, 1.0)}
    scale: tuple = FIELDS["scale"].default


def object_bodies(model: mujoco.MjModel, task) -> list[int]:
    """The bodies of the task's objects: a named body and its subtree, or the body of a named geom."""
    bodies: set[int] = set()
    for name in task.color_targets:
        try:
            root = model.body(name).id
        except KeyError:
            try:
                bodies.add(int(model.geom_bodyid[model.geom(name).id]))
            except KeyError:  # a site (a goal marker): no physics to change
                pass
            continue
        bodies.update(b for b in range(model.nbody) if _descends(model, b, root))
    bodies.discard(0)  # the world
    return sorted(bodies)


def _descends(model, b: int, root: int) -> bool:
    while b != root and b != 0:
        b = int(model.body_parentid[b])
    return b == root


@dataclass(frozen=True)
class ObjectSizeParams(Params):
    KIND = "object_size"
    FIELDS = {"scale": Interval((0.8, 1.25), lo=0.1, hi=10.0, doc="factor on each task object's size (mass kept)")}
    NEUTRAL = {"scale": (1.0, 1.0)}
    scale: tuple = FIELDS["scale"].default


RESIZABLE = {int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_ELLIPSOID,
                              mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX)}


def size_units(model: mujoco.MjModel, task) -> list[tuple[int, list[int]]]:
    """(root body, its subtree) per task object that can be resized: disjoint, primitives only."""
    roots = []
    for name in task.color_targets:
        try:
            roots.append(model.body(name).id)
        except KeyError:
            try:
                roots.append(int(model.geom_bodyid[model.geom(name).id]))
            except KeyError:  # a site: nothing to resize
                pass
    roots = [r for r in dict.fromkeys(roots) if r != 0]
    roots = [r for r in roots if not any(o != r and _descends(model, r, o) for o in roots)]
    units = []
    for r in roots:
        bodies = [b for b in range(model.nbody) if _descends(model, b, r)]
        if all(int(t) in RESIZABLE for t in model.geom_type[np.isin(model.geom_bodyid, bodies)]):
            units.append((r, bodies))
    return units


class _Dynamics:
    def __init__(self, params, scene):
        self.p, self.scene = params, scene
        self.bodies = object_bodies(scene.model, scene.task)

    def on_proprio(self, x, rng):
        return x


class ObjectMass(_Dynamics):
    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        factors = rng.uniform(*self.p.scale, size=len(self.bodies))
        for b, f in zip(self.bodies, factors):
            m.body_mass[b] *= f
            m.body_inertia[b] *= f
        self.scene.dynamics_changed()
        return {"bodies": [{"body": m.body(b).name, "factor": float(f), "mass": float(m.body_mass[b])}
                           for b, f in zip(self.bodies, factors)]}


class ObjectFriction(_Dynamics):
    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        factors = rng.uniform(*self.p.scale, size=len(self.bodies))
        for b, f in zip(self.bodies, factors):
            m.geom_friction[m.geom_bodyid == b] *= f
        self.scene.dynamics_changed()
        return {"bodies": [{"body": m.body(b).name, "factor": float(f)} for b, f in zip(self.bodies, factors)]}


class JointDamping(_Dynamics):
    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        factor = float(rng.uniform(*self.p.scale))
        m.dof_damping[:] *= factor
        self.scene.dynamics_changed()
        return {"factor": factor}


class ObjectSize:
    def __init__(self, params: ObjectSizeParams, scene):
        self.p, self.scene = params, scene
        self.units = size_units(scene.model, scene.task)
        if not self.units:
            raise RuntimeError(f"object-size: {scene.task.id} has no task object made of primitive geoms "
                               "(meshes cannot be resized without recompiling the model)")
        m = scene.model
        bodies = np.array([b for _, bs in self.units for b in bs])
        children = np.array([b for r, bs in self.units for b in bs if b != r], int)  # roots stay: tasks move them
        geoms, sites, joints = (np.flatnonzero(np.isin(ids, bodies)) for ids in (m.geom_bodyid, m.site_bodyid,
                                                                                 m.jnt_bodyid))
        bvh = np.concatenate([np.arange(m.body_bvhadr[b], m.body_bvhadr[b] + m.body_bvhnum[b]) for b in bodies])
        for field, idx in (("geom_size", geoms), ("geom_pos", geoms), ("geom_rbound", geoms), ("geom_aabb", geoms),
                           ("site_pos", sites), ("site_size", sites), ("jnt_pos", joints), ("bvh_aabb", bvh),
                           ("body_ipos", bodies), ("body_pos", children)):
            scene.track_dynamics(field, idx)

    def apply(self, rng: np.random.Generator) -> dict:
        m = self.scene.model
        factors = rng.uniform(*self.p.scale, size=len(self.units))
        for (root, bodies), f in zip(self.units, factors):
            for b in bodies:
                g, s, j = (np.flatnonzero(ids == b) for ids in (m.geom_bodyid, m.site_bodyid, m.jnt_bodyid))
                for field, idx in (("geom_size", g), ("geom_pos", g), ("geom_rbound", g), ("geom_aabb", g),
                                   ("site_pos", s), ("site_size", s), ("jnt_pos", j)):
                    getattr(m, field)[idx] *= f
                n = m.body_bvhnum[b]
                m.bvh_aabb[m.body_bvhadr[b]:m.body_bvhadr[b] + n] *= f  # the mid-phase boxes, in the body's frame
                m.body_ipos[b] *= f
                m.body_inertia[b] *= f * f
                if b != root:
                    m.body_pos[b] *= f
        self.scene.dynamics_changed()
        return {"objects": [{"body": m.body(r).name, "factor": float(f)} for (r, _), f in zip(self.units, factors)]}

    def on_proprio(self, x, rng):
        return x
