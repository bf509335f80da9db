"""The distractor rig (one MjSpec edit, the same under every condition) and the scene state.

Rig: one static body `rrl_distractors`, appended last to the worldbody, holding N_SLOTS
geoms. A hidden slot is a 1 mm sphere at the origin with alpha 0, in geom group 5 (not
drawn by default renderers, skipped by mj_ray), contype = conaffinity = 0; the body has
an explicit zero inertia. Appending a body last shifts no existing body, geom, joint or
camera id, and a jointless, massless, non-colliding body changes no dynamics: under
`clean`, qpos/qvel/contacts and pixels are bit-identical to the unmodified model (tests).
One visible side effect: DMC observations that list every body (walker `orientations`,
cartpole's pole angles) gain the rig body's constant entries (2 per task).
The rig adds no lights: the light conditions move the scene's own lights (lights.py).

Scene: the runtime fields a condition may touch (lights, colour slots: geom, material and site
rgba, geom materials, camera poses, rig geoms; for the dynamics family masses, frictions and
dampings), with their compiled values, so every episode starts from the clean scene.
"""
from __future__ import annotations

import mujoco
import numpy as np

from rrl_bench.tasks.simulator import Simulator
from rrl_bench.tasks.spec import TaskSpec

RIG_BODY = "rrl_distractors"
SLOT_PREFIX = "rrl_distractor_"
N_SLOTS = 4  # most objects any preset may inject at once (random_object.count <= N_SLOTS)
HIDDEN_GROUP = 5
HIDDEN_SIZE = 1e-3


def add_rig(spec: mujoco.MjSpec) -> None:
    """Append the distractor rig to `spec` (idempotent)."""
    if any(b.name == RIG_BODY for b in spec.bodies):
        return
    # explicit zero inertia at the body origin (ipos given, so the compiler does not derive
    # it from the geoms): geom-derived mass would enter <compiler settotalmass> (DMC
    # cheetah) and rescale every body's mass
    body = spec.worldbody.add_body(name=RIG_BODY, mass=0.0, ipos=[0, 0, 0], inertia=[0, 0, 0],
                                   explicitinertial=True)
    for k in range(N_SLOTS):
        body.add_geom(
            name=f"{SLOT_PREFIX}{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[HIDDEN_SIZE, 0, 0],
            rgba=[0, 0, 0, 0], contype=0, conaffinity=0, group=HIDDEN_GROUP,
        )


class Scene:
    """One simulator's model as the visual perturbations see it."""

    def __init__(self, sim: Simulator, task: TaskSpec):
        self.sim, self.task = sim, task
        self.model, self.data = sim.model, sim.data
        m = self.model
        try:
            self.rig_body = m.body(RIG_BODY).id
            self.slots = np.array([m.geom(f"{SLOT_PREFIX}{k}").id for k in range(N_SLOTS)])
        except KeyError:
            raise RuntimeError(
                f"{task.id}: the model has no distractor rig; build it through Condition.edit_spec"
            ) from None
        self._light0 = {f: getattr(m, f).copy() for f in ("light_pos", "light_dir", "light_pos0", "light_poscom0", "light_dir0",
                                                          "light_diffuse", "light_specular")}
        self._slot0 = {f: getattr(m, f)[self.slots].copy() for f in _SLOT_FIELDS}
        self._color_geoms: np.ndarray = np.zeros(0, int)
        self._color_mats: np.ndarray = np.zeros(0, int)
        self._color_sites: np.ndarray = np.zeros(0, int)
        self._site_rgba0 = m.site_rgba.copy()
        self._geom_rgba0 = m.geom_rgba.copy()
        self._mat_rgba0 = m.mat_rgba.copy()
        self._mat_texid0 = self.model.mat_texid.copy()  # object-color unbinds textures it recolours
        self._geom_matid0 = m.geom_matid.copy()  # texture swaps materials
        self._cam0 = {f: getattr(m, f).copy() for f in _CAM_FIELDS}  # camera-pose moves cameras, camera-fov zooms them
        self._dyn0 = {f: getattr(m, f).copy() for f in _DYNAMICS_FIELDS}  # the dynamics factors (dynamics.py)
        self._dyn_tracked: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # object-size's entries (track_dynamics)
        self._dynamics_dirty = False
        self._scratch: mujoco.MjData | None = None
        self._geometry = None

    def posed_copy(self) -> mujoco.MjData:
        """A private MjData at the live pose, with body, camera and light frames computed
        (mj_kinematics, mj_comPos, mj_camlight): the live data is never touched."""
        m = self.model
        data = mujoco.MjData(m)
        data.qpos[:] = self.data.qpos
        data.mocap_pos[:] = self.data.mocap_pos
        data.mocap_quat[:] = self.data.mocap_quat
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        mujoco.mj_camlight(m, data)
        return data

    # -- restore -------------------------------------------------------------------------
    def track_colors(self, geoms, mats, sites=()) -> None:
        """Declare the geom, material and site colours a condition changes (restored every reset)."""
        self._color_geoms = np.union1d(self._color_geoms, np.asarray(geoms, int)).astype(int)
        self._color_mats = np.union1d(self._color_mats, np.asarray(mats, int)).astype(int)
        self._color_sites = np.union1d(self._color_sites, np.asarray(sites, int)).astype(int)

    def track_dynamics(self, field: str, index) -> None:
        """Declare entries of a model field a dynamics kind changes beyond the four every scene
        keeps (restored at reset after a dynamics episode). Only these entries: a task may move
        others at its own reset (Adroit's door frame body, relocate's target site)."""
        index = np.asarray(index, int)
        if field in self._dyn_tracked:
            index = np.union1d(self._dyn_tracked[field][0], index).astype(int)
        self._dyn_tracked[field] = (index, getattr(self.model, field)[index].copy())

    def dynamics_changed(self) -> None:
        """A dynamics kind scaled masses, frictions or dampings: recompute the model's derived
        constants (mj_setConst: subtree masses, inverse weights), keeping the cameras, lights
        and scene statistics as they were (mj_setConst re-derives camera and light offsets and
        model.stat, whose extent sets the renderer's clip planes: DMC walker's frames changed)."""
        m = self.model
        keep = {f: getattr(m, f).copy() for f in (*_CAM_FIELDS, *self._light0)}
        stat = (m.stat.center.copy(), float(m.stat.extent), float(m.stat.meansize))
        if self._scratch is None:  # mj_setConst works in the data it is given: never the live one
            self._scratch = mujoco.MjData(m)
        mujoco.mj_setConst(m, self._scratch)
        for f, v in keep.items():
            getattr(m, f)[:] = v
        m.stat.center[:], m.stat.extent, m.stat.meansize = stat
        self._dynamics_dirty = True

    def restore(self) -> None:
        m = self.model
        if self._dynamics_dirty:  # only after a dynamics kind: clean never calls mj_setConst
            for f, v in self._dyn0.items():
                getattr(m, f)[:] = v
            for f, (idx, v) in self._dyn_tracked.items():
                getattr(m, f)[idx] = v
            self.dynamics_changed()
            self._dynamics_dirty = False
        for f, v in self._light0.items():
            getattr(m, f)[:] = v
        for f, v in self._slot0.items():
            getattr(m, f)[self.slots] = v
        m.geom_rgba[self._color_geoms] = self._geom_rgba0[self._color_geoms]
        m.mat_rgba[self._color_mats] = self._mat_rgba0[self._color_mats]
        m.mat_texid[self._color_mats] = self._mat_texid0[self._color_mats]
        m.site_rgba[self._color_sites] = self._site_rgba0[self._color_sites]
        m.geom_matid[:] = self._geom_matid0
        for f, v in self._cam0.items():
            getattr(m, f)[:] = v

    def restore_slot(self, k: int) -> None:
        for f, v in self._slot0.items():
            getattr(self.model, f)[self.slots[k]] = v[k]

    # -- placement geometry (built on first use: only random_object needs it) -------------
    def geometry(self):
        if self._geometry is None:
            from rrl_bench.perturb.placement import Geometry

            self._geometry = Geometry(self)
        return self._geometry


_CAM_FIELDS = ("cam_pos", "cam_quat", "cam_pos0", "cam_poscom0", "cam_mat0", "cam_fovy")
_DYNAMICS_FIELDS = ("body_mass", "body_inertia", "geom_friction", "dof_damping")
_SLOT_FIELDS = ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_rgba", "geom_group",
                "geom_rbound", "geom_aabb", "geom_sameframe")


def set_slot(model: mujoco.MjModel, g: int, gtype: int, size, pos, quat, rgba) -> None:
    """Show rig geom `g` as primitive `gtype`; bounding data kept consistent for mj_ray/distance."""
    size = np.asarray(size, dtype=np.float64)
    model.geom_type[g] = gtype
    model.geom_size[g] = size
    model.geom_pos[g] = pos
    model.geom_quat[g] = quat
    model.geom_rgba[g] = rgba
    model.geom_group[g] = 0
    model.geom_sameframe[g] = 0  # the compiler marked the hidden slot "same frame as body": pos ignored
    half = primitive_half_extents(gtype, size)
    model.geom_aabb[g] = np.concatenate([np.zeros(3), half])
    model.geom_rbound[g] = bounding_radius(gtype, size)


def primitive_half_extents(gtype: int, size: np.ndarray) -> np.ndarray:
    G = mujoco.mjtGeom
    if gtype == G.mjGEOM_SPHERE:
        return np.full(3, size[0])
    if gtype == G.mjGEOM_CAPSULE:
        return np.array([size[0], size[0], size[0] + size[1]])
    if gtype == G.mjGEOM_CYLINDER:
        return np.array([size[0], size[0], size[1]])
    return np.array(size[:3], dtype=np.float64)  # ellipsoid, box


def bounding_radius(gtype: int, size: np.ndarray) -> float:
    G = mujoco.mjtGeom
    if gtype == G.mjGEOM_SPHERE:
        return float(size[0])
    if gtype == G.mjGEOM_CAPSULE:
        return float(size[0] + size[1])
    if gtype == G.mjGEOM_CYLINDER:
        return float(np.hypot(size[0], size[1]))
    if gtype == G.mjGEOM_ELLIPSOID:
        return float(np.max(size[:3]))
    return float(np.linalg.norm(size[:3]))  # box
