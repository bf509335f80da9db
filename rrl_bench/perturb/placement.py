"""Where an injected object may go: in the camera's view, clear of everything, all episode.

Free space is judged on a private MjData (the live one is never touched) against:
  static geoms    (welded to the world, e.g. table, floor, door frame, moved at reset by
                  some tasks): exact signed distance, mj_geomDistance, at the reset pose;
  moving geoms    (on a jointed tree): a swept box, the union of the geom's box over
                  sampled joint configurations (limited joints: their range; unlimited
                  hinges: a full turn; unlimited slides: the box is infinite along the
                  slide, e.g. the planar DMC bodies, so objects go in front of or behind
                  the plane of motion). Boxes are kept in the frame of the tree's static
                  parent, so tasks that move that parent per episode (Adroit door frame)
                  carry the box along. Where the simulator bounds an end effector
                  (Meta-World's mocap box), configurations outside it are rejected;
  free objects    (a passive tree with a free joint or unlimited slide: pen, hammer, ball,
                  peg): wherever the robot can carry them, i.e. the union of the robot's
                  swept boxes dilated by the object's size (or, where the simulator
                  declares its gripper's box, robosuite, that box dilated by the size and
                  CARRY_PAD), plus everything below it (objects fall), plus its own reset box;
  mocap bodies    (driven from outside the joint tree, Meta-World's hand target): the
                  union of the robot's swept boxes and their own position, dilated;
  marker sites    visible sites of static bodies (Meta-World's goal, relocate's target
                  sphere): their bounding box at the reset pose, so nothing hides a goal.
A distractor's bounding sphere plus a margin must clear all of these, and the other
distractors. Sampling is rejection sampling along camera rays: a pixel position within
`view` of the image centre, a depth fraction of the distance to the first surface that
ray hits (so the object is in front of what it covers and visible at reset).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

G = mujoco.mjtGeom
J = mujoco.mjtJoint
VISIBLE_GROUPS = np.array([1, 1, 1, 0, 0, 0], np.uint8)
SWEEP_SAMPLES = 256
SWEEP_MAX_TRIES = 20000
SWEEP_DILATE = 0.05  # fraction of a swept box's size added on every side
CARRY_PAD = 0.1  # metres from a declared gripper box to the far side of an object it holds


class Geometry:
    def __init__(self, scene):
        self.scene = scene
        m = self.model = scene.model
        self.scratch = mujoco.MjData(m)
        self._sync()
        rig = set(scene.slots.tolist())
        mocap = m.body_mocapid >= 0
        body_static = ((m.body_weldid == 0) | (np.arange(m.nbody) == 0)) & ~mocap
        self.static_geoms = np.array([g for g in range(m.ngeom)
                                      if g not in rig and body_static[m.geom_bodyid[g]]], int)
        # mocap bodies move with whatever drives them (Meta-World's hand): kept out like the robot.
        # Where a simulator declares its workspace (robosuite), a mocap marker that drives
        # nothing and touches nothing (its IK-target markers) is not part of the scene and is
        # left out; elsewhere every mocap geom stays (Adroit's vive tracker), so the draws of
        # existing tasks never move (tests/perturb/test_reference_draws.py).
        welded = {int(b) for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_WELD
                  for b in (m.eq_obj1id[e], m.eq_obj2id[e])}
        declared = getattr(scene.sim, "workspace_hints", None) is not None
        self.mocap_geoms = np.array([g for g in range(m.ngeom) if mocap[m.geom_bodyid[g]]
                                     and (not declared or int(m.geom_bodyid[g]) in welded
                                          or m.geom_contype[g] or m.geom_conaffinity[g])], int)
        # visible static sites are task markers (Meta-World's goal, relocate's target): kept clear too
        self.static_sites = np.array([i for i in range(m.nsite) if body_static[m.site_bodyid[i]]
                                      and m.site_group[i] <= 2 and m.site_rgba[i, 3] > 0], int)
        self.site_radius = np.array([_site_radius(m, i) for i in self.static_sites])
        self.cameras = [m.camera(name).id for name in scene.task.cameras]
        self._build_sweeps()
        cam = self.cameras[0]
        axis = -self.scratch.cam_xmat[cam].reshape(3, 3)[:, 2]
        d = self.ray_static(self.scratch.cam_xpos[cam], axis)
        if d <= 0:
            d = float(np.linalg.norm(self.scratch.cam_xpos[cam] - m.stat.center))
        self.view_distance = float(d)  # camera to the static scene along the optical axis

    # -- scratch state ----------------------------------------------------------------------
    def _sync(self) -> None:
        """Copy the live pose into the scratch data and compute positions, cameras, lights."""
        s, d = self.scratch, self.scene.data
        s.qpos[:] = d.qpos
        s.mocap_pos[:] = d.mocap_pos
        s.mocap_quat[:] = d.mocap_quat
        mujoco.mj_kinematics(self.model, s)
        mujoco.mj_comPos(self.model, s)
        mujoco.mj_camlight(self.model, s)

    def ray_static(self, pnt, vec) -> float:
        """Distance along a ray to the nearest static visible geom, or -1."""
        m, s = self.model, self.scratch
        best = -1.0
        pnt, vec = np.asarray(pnt, float), np.asarray(vec, float)
        for g in self.static_geoms:
            if m.geom_group[g] > 2 or m.geom_rgba[g, 3] == 0:
                continue
            if m.geom_type[g] == G.mjGEOM_MESH:
                x = mujoco.mj_rayMesh(m, s, int(g), pnt, vec)
            elif m.geom_type[g] in (G.mjGEOM_HFIELD, G.mjGEOM_SDF):
                continue
            else:
                x = mujoco.mju_rayGeom(s.geom_xpos[g], s.geom_xmat[g], m.geom_size[g], pnt, vec, int(m.geom_type[g]))
            if x >= 0 and (best < 0 or x < best):
                best = x
        return best

    # -- swept boxes ------------------------------------------------------------------------
    def _build_sweeps(self) -> None:
        m, s = self.model, self.scratch
        rig_body = self.scene.rig_body
        moving = np.array([g for g in range(m.ngeom)
                           if m.body_weldid[m.geom_bodyid[g]] != 0 and m.geom_bodyid[g] != rig_body], int)
        roots = m.body_rootid[m.geom_bodyid[moving]] if len(moving) else np.zeros(0, int)
        actuated = _actuated_roots(m)
        tree_joints: dict[int, list[int]] = {}
        for j in range(m.njnt):
            tree_joints.setdefault(int(m.body_rootid[m.jnt_bodyid[j]]), []).append(j)
        free_trees = set()
        for root, joints in tree_joints.items():
            unbounded = any(m.jnt_type[j] == J.mjJNT_FREE or (m.jnt_type[j] == J.mjJNT_SLIDE and not m.jnt_limited[j])
                            for j in joints)
            if unbounded and root not in actuated:
                free_trees.add(root)
        self.free_geoms = np.array([g for g, r in zip(moving, roots) if r in free_trees], int)
        self.swept_geoms = np.array([g for g, r in zip(moving, roots) if r not in free_trees], int)
        # anchor: the static body each moving geom's tree hangs from
        self.anchor = np.array([_static_parent(m, m.geom_bodyid[g]) for g in self.swept_geoms], int)
        # infinite directions from unlimited slides / free joints of non-free trees (world frame)
        self.inf_mask = np.zeros((len(self.swept_geoms), 3), bool)
        q0 = s.qpos.copy()
        for i, g in enumerate(self.swept_geoms):
            b = m.geom_bodyid[g]
            while b != 0:
                for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                    if m.jnt_type[j] == J.mjJNT_FREE:
                        self.inf_mask[i] = True
                    elif m.jnt_type[j] == J.mjJNT_SLIDE and not m.jnt_limited[j]:
                        axis = s.xmat[b].reshape(3, 3) @ m.jnt_axis[j]
                        self.inf_mask[i] |= np.abs(axis) > 1e-6
                b = m.body_parentid[b]
        hints = _workspace_hints(self.scene.sim, m)
        # a simulator that declares where its gripper works says where objects get carried too
        self.carry_boxes = [(a, z) for _, a, z in hints] if getattr(self.scene.sim, "workspace_hints", None) else []
        rng = np.random.default_rng(0)  # fixed: the sweep is a property of the model
        c, h = self._anchor_boxes(s)  # the current configuration is always in the sweep
        lo, hi = c - h, c + h
        accepted = 1
        sampler = _QposSampler(m, q0)
        for q in sampler.sample(rng, SWEEP_MAX_TRIES if hints else SWEEP_SAMPLES):
            if accepted >= SWEEP_SAMPLES:
                break
            s.qpos[:] = q
            mujoco.mj_kinematics(m, s)
            if hints and not all(np.all(s.xpos[b] >= a) and np.all(s.xpos[b] <= z) for b, a, z in hints):
                continue
            c, h = self._anchor_boxes(s)
            lo, hi = np.minimum(lo, c - h), np.maximum(hi, c + h)
            accepted += 1
        s.qpos[:] = q0
        self._sync()
        size = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
        self.sweep_lo = lo - SWEEP_DILATE * size
        self.sweep_hi = hi + SWEEP_DILATE * size
        self.sweep_samples = accepted

    def _anchor_boxes(self, s):
        """Centre and half-size of each swept geom's box, in its anchor's frame."""
        m, g = self.model, self.swept_geoms
        R = s.geom_xmat[g].reshape(-1, 3, 3)
        centre = s.geom_xpos[g] + np.einsum("nij,nj->ni", R, m.geom_aabb[g, :3])
        RA = s.xmat[self.anchor].reshape(-1, 3, 3)
        local = np.einsum("nji,nj->ni", RA, centre - s.xpos[self.anchor])
        rot = np.abs(np.einsum("nji,njk->nik", RA, R))
        half = np.einsum("nij,nj->ni", rot, m.geom_aabb[g, 3:])
        return local, half

    # -- per episode ------------------------------------------------------------------------
    def begin_episode(self) -> None:
        """Sync to the reset state and compute this episode's keep-out boxes (world frame)."""
        self._sync()
        s = self.scratch
        boxes = []
        if len(self.swept_geoms):
            lo, hi = self.sweep_lo, self.sweep_hi
            c = np.where(np.isfinite(lo + hi), (lo + hi) / 2, 0.0)
            h = np.where(np.isfinite(lo + hi), (hi - lo) / 2, 0.0)
            RA = s.xmat[self.anchor].reshape(-1, 3, 3)
            wc = s.xpos[self.anchor] + np.einsum("nij,nj->ni", RA, c)
            wh = np.einsum("nij,nj->ni", np.abs(RA), h)
            wlo, whi = wc - wh, wc + wh
            wlo[self.inf_mask] = -np.inf
            whi[self.inf_mask] = np.inf
            boxes.append((wlo, whi))
            robot_lo, robot_hi = wlo.min(0), whi.max(0)
        else:
            robot_lo = robot_hi = None
        if len(self.static_sites):
            r = self.site_radius[:, None]
            c = s.site_xpos[self.static_sites]
            boxes.append((c - r, c + r))
        if len(self.mocap_geoms):
            g = self.mocap_geoms
            r = self.model.geom_rbound[g][:, None]
            lo, hi = (s.geom_xpos[g] - r).min(0), (s.geom_xpos[g] + r).max(0)
            if robot_lo is not None:
                pad = float(r.max())
                lo, hi = np.minimum(lo, robot_lo - pad), np.maximum(hi, robot_hi + pad)
            boxes.append((lo[None], hi[None]))
        if len(self.free_geoms):
            g = self.free_geoms
            r = self.model.geom_rbound[g]
            olo, ohi = s.geom_xpos[g] - r[:, None], s.geom_xpos[g] + r[:, None]
            size = float(np.max(r)) * 2
            lo, hi = olo.min(0), ohi.max(0)
            if self.carry_boxes:  # carried in the gripper, which stays in its declared box
                reach = size + CARRY_PAD
                for a, z in self.carry_boxes:
                    lo, hi = np.minimum(lo, a - reach), np.maximum(hi, z + reach)
            elif robot_lo is not None:
                lo, hi = np.minimum(lo, robot_lo - size), np.maximum(hi, robot_hi + size)
            lo = lo.copy()
            lo[2] = -np.inf  # a dropped object falls
            boxes.append((lo[None], hi[None]))
        if boxes:
            self.keepout_lo = np.concatenate([b[0] for b in boxes])
            self.keepout_hi = np.concatenate([b[1] for b in boxes])
        else:
            self.keepout_lo = self.keepout_hi = np.zeros((0, 3))

    def clear_of_keepout(self, centre: np.ndarray, radius: float) -> bool:
        if not len(self.keepout_lo):
            return True
        gap = np.maximum(np.maximum(self.keepout_lo - centre, centre - self.keepout_hi), 0.0)
        gap = np.where(np.isnan(gap), 0.0, gap)
        return bool(np.all(np.linalg.norm(gap, axis=1) > radius))

    def clear_of_static(self, g: int, centre: np.ndarray, xmat: np.ndarray, radius: float, margin: float) -> bool:
        """Exact: rig geom `g` (already shaped in the model) at `centre` clears every static geom."""
        m, s = self.model, self.scratch
        s.geom_xpos[g] = centre
        s.geom_xmat[g] = xmat.ravel()
        for sg in self.static_geoms:
            rb = m.geom_rbound[sg]
            if rb > 0 and np.linalg.norm(s.geom_xpos[sg] - centre) > rb + radius + margin:
                continue
            if mujoco.mj_geomDistance(m, s, int(g), int(sg), margin * 2, None) <= margin:
                return False
        return True

    def camera_ray(self, cam: int, u: float, v: float) -> tuple[np.ndarray, np.ndarray]:
        """World origin and unit direction of the ray through normalised image point (u, v)."""
        s = self.scratch
        t = math.tan(math.radians(self.model.cam_fovy[cam]) / 2)
        local = np.array([u * t, v * t, -1.0])
        direction = s.cam_xmat[cam].reshape(3, 3) @ (local / np.linalg.norm(local))
        return s.cam_xpos[cam].copy(), direction

    def ray_any(self, pnt, vec) -> float:
        """Distance to the first visible geom (static or moving) along a ray, or -1."""
        gid = np.zeros(1, np.int32)
        return float(mujoco.mj_ray(self.model, self.scratch, pnt, vec, VISIBLE_GROUPS, 1, -1, gid))


def _site_radius(m, i: int) -> float:
    size, t = m.site_size[i], m.site_type[i]
    if t == G.mjGEOM_SPHERE:
        return float(size[0])
    if t == G.mjGEOM_CAPSULE:
        return float(size[0] + size[1])
    if t == G.mjGEOM_CYLINDER:
        return float(np.hypot(size[0], size[1]))
    if t == G.mjGEOM_ELLIPSOID:
        return float(np.max(size))
    return float(np.linalg.norm(size))


def _static_parent(m, b: int) -> int:
    while b != 0 and m.body_weldid[b] != 0:
        b = m.body_parentid[b]
    return int(b)


def _actuated_roots(m) -> set[int]:
    T = mujoco.mjtTrn
    roots = set()
    for a in range(m.nu):
        kind, obj = m.actuator_trntype[a], m.actuator_trnid[a, 0]
        if kind in (T.mjTRN_JOINT, T.mjTRN_JOINTINPARENT):
            roots.add(int(m.body_rootid[m.jnt_bodyid[obj]]))
        elif kind == T.mjTRN_TENDON:
            for w in range(m.tendon_adr[obj], m.tendon_adr[obj] + m.tendon_num[obj]):
                if m.wrap_type[w] == mujoco.mjtWrap.mjWRAP_JOINT:
                    roots.add(int(m.body_rootid[m.jnt_bodyid[m.wrap_objid[w]]]))
                elif m.wrap_type[w] == mujoco.mjtWrap.mjWRAP_SITE:
                    roots.add(int(m.body_rootid[m.site_bodyid[m.wrap_objid[w]]]))
        elif kind == T.mjTRN_SITE:
            roots.add(int(m.body_rootid[m.site_bodyid[obj]]))
        elif kind == T.mjTRN_BODY:
            roots.add(int(m.body_rootid[obj]))
    # a tree welded to a mocap body is driven by it (Meta-World's arm)
    for e in range(m.neq):
        if m.eq_type[e] == mujoco.mjtEq.mjEQ_WELD and m.eq_objtype[e] == mujoco.mjtObj.mjOBJ_BODY:
            b1, b2 = m.eq_obj1id[e], m.eq_obj2id[e]
            if m.body_mocapid[b1] >= 0 or m.body_mocapid[b2] >= 0:
                roots.add(int(m.body_rootid[b1]))
                roots.add(int(m.body_rootid[b2]))
    return roots


class _QposSampler:
    """Random joint configurations: limited joints in range, unlimited hinges a full turn."""

    def __init__(self, m, q0: np.ndarray):
        self.q0 = q0
        one = [j for j in range(m.njnt) if m.jnt_type[j] in (J.mjJNT_HINGE, J.mjJNT_SLIDE)]
        lim = [j for j in one if m.jnt_limited[j]]
        self.lim_adr = m.jnt_qposadr[lim].astype(int)
        self.lim_lo, self.lim_hi = m.jnt_range[lim, 0], m.jnt_range[lim, 1]
        self.turn_adr = np.array([m.jnt_qposadr[j] for j in one
                                  if not m.jnt_limited[j] and m.jnt_type[j] == J.mjJNT_HINGE], int)
        self.ball_adr = np.array([m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_type[j] == J.mjJNT_BALL], int)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        q = np.repeat(self.q0[None], n, axis=0)
        q[:, self.lim_adr] = rng.uniform(self.lim_lo, self.lim_hi, size=(n, len(self.lim_adr)))
        q[:, self.turn_adr] = rng.uniform(-np.pi, np.pi, size=(n, len(self.turn_adr)))
        for a in self.ball_adr:
            quat = rng.normal(size=(n, 4))
            q[:, a:a + 4] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        return q


def _workspace_hints(sim, m) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Bounds a simulator puts on a body (Meta-World: the hand stays in the mocap box).

    A simulator may declare its own as `workspace_hints`: (body name, low, high) triples
    (robosuite: the gripper kept over the table, see rrl_bench/tasks/panda.py).
    """
    declared = getattr(sim, "workspace_hints", None)
    if declared is not None:
        return [(m.body(name).id, np.asarray(lo, float), np.asarray(hi, float)) for name, lo, hi in declared]
    env = getattr(getattr(sim, "env", None), "unwrapped", None)
    lo, hi = getattr(env, "mocap_low", None), getattr(env, "mocap_high", None)
    if lo is None or hi is None:
        return []
    try:
        hand = m.body("hand").id
    except KeyError:
        return []
    pad = 0.05
    return [(hand, np.asarray(lo, float) - pad, np.asarray(hi, float) + pad)]
