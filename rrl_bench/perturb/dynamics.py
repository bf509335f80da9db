"""Dynamics factors: object-mass, object-friction, joint-damping. They change the physics by design.

A family apart from the visual and sensor conditions (Kind.family "dynamics", reported as
such): a policy's score under one measures robustness to the task's physics, not to what it
sees. Each scales compiled model fields by a factor drawn per episode, from the values the
scene was compiled with (restored at every reset, Scene.restore), so nothing accumulates:
  object-mass      body_mass and body_inertia of the task objects' bodies (TaskSpec.color_targets:
                   a body and its subtree, or a geom's body), one factor per body;
  object-friction  geom_friction (sliding, torsional, rolling) of every geom of those bodies,
                   one factor per body (MuJoCo takes the larger of two touching geoms' friction);
  joint-damping    dof_damping of every degree of freedom, one factor for the episode.
Nothing here is drawn by the renderer, so at reset the frames equal clean's (tested); after a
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
