"""Scripted experts for the robosuite Panda tasks, on the state the policy sees.

Each `act` is a function of the current `state` vector alone (read through the
simulator's `state_layout`): the stage (reach, descend, close, lift, ...) is decided from
positions and the gripper opening every step, never from a timer or a remembered flag,
so a policy cloned from the demos sees everything the expert decided from. Actions are
robosuite's OSC_POSE deltas: position (1 = 5 cm) and axis-angle rotation (1 = 0.5 rad)
in the robot base frame (aligned with the world in these tasks), then the gripper
(-1 open, +1 close). Quaternions in robosuite's observations are (x, y, z, w).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

POS_SCALE = 0.05  # metres per unit action (robosuite's default OSC output_max)
ROT_SCALE = 0.5  # radians per unit action
OPEN, CLOSE = -1.0, 1.0
DOWN = np.diag([1.0, -1.0, -1.0])  # gripper pointing down, fingers closing along world y at yaw 0


def _rot(quat_xyzw) -> np.ndarray:
    return Rotation.from_quat(quat_xyzw).as_matrix()


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


def _wrap(a: float, period: float) -> float:
    return float((a + period / 2) % period - period / 2)


def _action(eef, target, R_cur, R_target, grip: float, gain: float = 1.0) -> np.ndarray:
    move = np.clip(gain * (np.asarray(target) - eef) / POS_SCALE, -1.0, 1.0)
    turn = np.clip(Rotation.from_matrix(R_target @ R_cur.T).as_rotvec() / ROT_SCALE, -1.0, 1.0)
    return np.concatenate([move, turn, [grip]])


def _down_at_yaw(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ DOWN


def _line_up_descend_close(eef, grasp, R, R_target, near: bool, aligned: float, approach: float,
                           rise_below: float, gain: float = 1.0) -> np.ndarray:
    """A top-down grasp with the fingers open: line up `approach` above the grasp point (rising
    there first if lower than `rise_below` above it), descend, and close once `near`."""
    if float(np.linalg.norm((grasp - eef)[:2])) > aligned:
        target = grasp + [0.0, 0.0, approach]
        if eef[2] < grasp[2] + rise_below:
            target = np.array([eef[0], eef[1], grasp[2] + approach])
        return _action(eef, target, R, R_target, OPEN)
    if near:
        return _action(eef, grasp, R, R_target, CLOSE)
    return _action(eef, grasp, R, R_target, OPEN, gain=gain)


class _PandaExpert:
    version = "1"

    def reset(self, env) -> None:  # stateless: every decision is made from the current state
        self._layout = env.sim.state_layout()

    def _read(self, env) -> dict[str, np.ndarray]:
        s = env.sim.state()
        return {k: s[sl] for k, sl in self._layout.items()}


class _CubeGrasp(_PandaExpert):
    """Reach above a cube, descend with the fingers open and aligned to its faces, close, lift."""

    APPROACH = 0.06  # metres above the grasp point while aligning in x, y
    ALIGNED = 0.012  # x, y error at which the arm descends
    AT_CUBE = 0.015  # per-axis error at which the fingers close
    OPEN_GAP = 0.075  # finger gap above which the gripper counts as open
    GRASP_HEIGHT = 0.0  # grasp this far above the cube's centre

    def grasp(self, o, cube_pos, cube_quat, carry_target) -> np.ndarray:
        eef, R = o["robot0_eef_pos"], _rot(o["robot0_eef_quat"])
        gap = float(o["robot0_gripper_qpos"][0] - o["robot0_gripper_qpos"][1])
        yaw = _yaw(R)
        # the cube is symmetric under quarter turns: align with the face nearest the fingers
        R_target = _down_at_yaw(yaw + _wrap(_yaw(_rot(cube_quat)) - yaw, np.pi / 2))
        cube_pos = cube_pos + [0.0, 0.0, self.GRASP_HEIGHT]  # the grasp point
        err = cube_pos - eef
        near = bool(np.all(np.abs(err) < self.AT_CUBE))
        holding = near and 0.01 < gap < self.OPEN_GAP and err[2] > -0.03
        if holding and gap < 0.05:  # closed on the cube: carry it
            return _action(eef, carry_target, R, R_target, CLOSE)
        if near and gap < self.OPEN_GAP:  # closing around it
            return _action(eef, cube_pos, R, R_target, CLOSE)
        return _line_up_descend_close(eef, cube_pos, R, R_target, near, self.ALIGNED, self.APPROACH, 0.02)


class LiftExpert(_CubeGrasp):
    name = "rrl_bench.demos.experts.panda.LiftExpert"
    LIFT = 0.15  # carry the cube this far above the table (success: 4 cm)

    def act(self, env) -> np.ndarray:
        o = self._read(env)
        table = env.sim.env.model.mujoco_arena.table_offset[2]
        cube = o["cube_pos"]
        carry = np.array([cube[0], cube[1], table + self.LIFT])
        return self.grasp(o, cube, o["cube_quat"], carry)


_EXPERTS = {"robosuite/lift": LiftExpert}


def make_panda_expert(task_id: str, seed: int):
    if task_id not in _EXPERTS:
        raise NotImplementedError(f"no scripted Panda expert for {task_id}")
    return _EXPERTS[task_id]()



class StackExpert(_CubeGrasp):
    """Grasp cube A, carry it over cube B, lower it onto B, let go and back off upward."""

    name = "rrl_bench.demos.experts.panda.StackExpert"
    CLEARANCE = 0.03  # cube A's bottom this far above B's top while moving across
    GRASP_HEIGHT = 0.012  # high on A, so the fingertips stay above its bottom face
    OVER = 0.008  # x, y error at which A is lowered onto B

    def act(self, env) -> np.ndarray:
        o = self._read(env)
        a_pos, b_pos = o["cubeA_pos"], o["cubeB_pos"]
        half = float(env.sim.env.cubeA.size[2] + env.sim.env.cubeB.size[2])  # task constants
        eef, R = o["robot0_eef_pos"], _rot(o["robot0_eef_quat"])
        gap = float(o["robot0_gripper_qpos"][0] - o["robot0_gripper_qpos"][1])
        over = float(np.linalg.norm(a_pos[:2] - b_pos[:2]))
        # the fingertips reach below A and meet B first: A is let go from up to 1.2 cm above B
        on_b = over < 0.015 and -0.004 < a_pos[2] - b_pos[2] - half < 0.012
        if on_b:  # placed: open in place (the command takes five steps), then back off upward
            R_keep = _down_at_yaw(_yaw(R))
            target = eef if gap < self.OPEN_GAP else a_pos + [0.0, 0.0, 0.1]
            return _action(eef, target, R, R_keep, OPEN)
        if over < self.OVER:
            carry = np.array([b_pos[0], b_pos[1], b_pos[2] + half])
        else:
            carry = np.array([b_pos[0], b_pos[1], b_pos[2] + half + self.CLEARANCE])
        # carry_target is where the cube goes; the gripper holds it at its centre
        return self.grasp(o, a_pos, o["cubeA_quat"], carry + (eef - a_pos))


_EXPERTS["robosuite/stack"] = StackExpert


# Door (door_lock.xml), in the door body's frame: the handle turns about the door's y axis
# (+angle: lever tip down), the latch frees past about 1.25 rad, the door swings toward the
# robot (-y) about its hinge, which stops at 0.4 rad (success: 0.3).
_LATCH_AXIS = np.array([-0.175, -0.10, -0.025])  # where the handle's axis meets the lever
_HANDLE_SITE_R = 0.125  # the handle_pos site, this far along the lever
_INTO_DOOR = np.array([0.0, 1.0, 0.0])


def _lever(angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The lever's direction at a handle angle, and the way its tip moves as the angle grows."""
    return np.array([np.cos(angle), 0.0, -np.sin(angle)]), np.array([-np.sin(angle), 0.0, -np.cos(angle)])


class DoorExpert(_PandaExpert):
    """Face the door, pinch the lever top and bottom, turn it down past the latch, pull.

    The gripper points into the door with its fingers across the lever, so turning the lever
    is a roll of the wrist (joint 7); the roll is about +1.5 rad, so the gripper comes in
    rolled the other way (joint 7 near -1) and the lever turns with the grip, not by friction.
    """

    name = "rrl_bench.demos.experts.panda.DoorExpert"
    GRASP_R = 0.10  # grasp the lever this far from its axis (it is 15 cm long)
    BACK = 0.07  # line up this far in front of the lever, then move straight in
    AT = 0.012  # per-axis error (door frame) at which the fingers close
    HELD = 0.02  # ... and within which a closed grip counts as holding the lever
    LEAD = 0.35  # turn the lever toward this much past its current angle
    FREE = 1.3  # handle angle past which the latch is clear: pull
    PULL = 0.08  # pull target, metres out from the door, eased off near the hinge stop

    def act(self, env) -> np.ndarray:
        o = self._read(env)
        eef, R = o["robot0_eef_pos"], _rot(o["robot0_eef_quat"])
        gap = float(o["robot0_gripper_qpos"][0] - o["robot0_gripper_qpos"][1])
        angle, hinge = float(o["handle_qpos"][0]), float(o["hinge_qpos"][0])
        # the door's yaw (placement and hinge) from where the handle site sits around door_pos
        site = _LATCH_AXIS + _HANDLE_SITE_R * _lever(angle)[0]
        d = o["handle_pos"] - o["door_pos"]
        R_door = Rotation.from_euler("z", np.arctan2(d[1], d[0]) - np.arctan2(site[1], site[0])).as_matrix()
        into = R_door @ _INTO_DOOR

        def grasp(a):  # eef pose holding the lever at angle a: fingers along its sweep
            u, sweep = _lever(a)
            y, z = R_door @ sweep, into
            return o["door_pos"] + R_door @ (_LATCH_AXIS + self.GRASP_R * u), np.column_stack([np.cross(y, z), y, z])

        pos, R_grasp = grasp(angle)
        err = R_door.T @ (eef - pos)
        side = float(np.hypot(err[0], err[2]))  # off the grasp point in the door's plane
        if side < self.HELD and abs(err[1]) < self.HELD and gap < 0.06:  # holding: turn, then pull
            target, R_target = grasp(min(angle + self.LEAD, 1.57))
            if angle > self.FREE:
                target = target - self.PULL * np.clip((0.38 - hinge) / 0.1, 0.0, 1.0) * into
            return _action(eef, target, R, R_target, CLOSE)
        if side < self.AT and abs(err[1]) < self.AT:  # at the lever, open: close on it
            return _action(eef, pos, R, R_grasp, CLOSE)
        if side > 0.01 or err[1] < -self.BACK - 0.005 or Rotation.from_matrix(R_grasp @ R.T).magnitude() > 0.1:
            return self._reach(eef, pos - self.BACK * into, R, R_grasp)
        return _action(eef, pos, R, R_grasp, OPEN)  # lined up in front: move in

    @staticmethod
    def _reach(eef, target, R, R_target) -> np.ndarray:
        a = _action(eef, target, R, R_target, OPEN)
        turn = Rotation.from_matrix(R_target @ R.T).as_rotvec()
        angle = float(np.linalg.norm(turn))
        # from the start pose the grasp is about a half turn away either way: take the way that
        # rolls joint 7 (the gripper's own axis) down, or the lever turn would run it into its limit
        if angle > 2.0 and turn @ R[:, 2] > 0:
            a[3:6] = np.clip((turn - 2 * np.pi * turn / angle) / ROT_SCALE, -1.0, 1.0)
        return a


_EXPERTS["robosuite/door"] = DoorExpert


class PickPlaceCanExpert(_PandaExpert):
    """Grasp the can from above, lift it clear of the bin walls, carry it over its quadrant of
    the target bin, lower it, let go and rise.

    The can is a cylinder standing upright: the gripper keeps yaw 0 (no alignment to read).
    Where to put it is not in `state`: it is robosuite's target for the can
    (`target_bin_placements`, the centre of the can's quadrant of bin 2), fixed when the env
    is built, moved 3 cm in x and 4 cm in y toward the robot: with the gripper pointing down
    the Panda stops 2-3 cm short of the quadrant's centre at that height (joint 2 at its
    limit). Success needs the can in the quadrant and the gripper over 4 cm from it.
    """

    name = "rrl_bench.demos.experts.panda.PickPlaceCanExpert"
    GRASP_HEIGHT = 0.015  # grasp this far above the can's centre (it is 8 cm tall)
    APPROACH = 0.08  # metres above the grasp point while aligning in x, y
    ALIGNED = 0.01  # x, y error at which the arm descends
    AT_CAN = 0.015  # per-axis error at which the fingers close (they open 1.5 cm either side of it)
    OPEN_GAP = 0.075  # finger gap above which the gripper counts as open (open: 0.079)
    HELD_GAP = 0.06  # ... below which, at the can, it holds it (closed on the can: 0.049)
    CARRY_Z = 1.02  # gripper height while carrying: the can's bottom 4 cm above the walls (0.9)
    CLEAR_Z = 0.95  # can centre height from which it moves across at full speed
    PLACE_Z = 0.885  # lower the can's centre to here (it rests at 0.86) ...
    RELEASE_Z = 0.905  # ... and let go once it is below this, inside its quadrant
    PLACE_OFFSET = np.array([-0.03, -0.04])  # from robosuite's target, toward the robot
    WALL = 0.01  # half the thickness of the bin walls

    def reset(self, env) -> None:
        super().reset(env)
        e = env.sim.env  # task constants, fixed at construction
        self._place = np.asarray(e.target_bin_placements[e.object_id][:2]) + self.PLACE_OFFSET
        low = np.asarray(e.bin2_pos[:2], dtype=float)  # the can's quadrant is bin 2's +x, +y quarter
        self._quadrant = (low + self.WALL, low + np.asarray(e.bin_size[:2]) / 2 - self.WALL)

    def act(self, env) -> np.ndarray:
        o = self._read(env)
        eef, R = o["robot0_eef_pos"], _rot(o["robot0_eef_quat"])
        gap = float(o["robot0_gripper_qpos"][0] - o["robot0_gripper_qpos"][1])
        can = o["Can_pos"]
        in_quadrant = bool(np.all(can[:2] > self._quadrant[0]) and np.all(can[:2] < self._quadrant[1]))
        if in_quadrant and can[2] < self.RELEASE_Z:  # placed: open in place, then rise over it
            target = eef if gap < self.OPEN_GAP else np.array([can[0], can[1], self.CARRY_Z])
            return _action(eef, target, R, DOWN, OPEN)
        grasp = can + [0.0, 0.0, self.GRASP_HEIGHT]
        err = grasp - eef
        if np.all(np.abs(err[:2]) < 0.02) and abs(err[2]) < 0.03 and 0.01 < gap < self.HELD_GAP:  # held: carry
            d = float(np.linalg.norm(self._place - can[:2]))
            # height: down to PLACE_Z over the place point, up to the carry height 4 cm away
            z = self.PLACE_Z + (self.CARRY_Z - self.GRASP_HEIGHT - self.PLACE_Z) * float(np.clip((d - 0.01) / 0.03, 0.0, 1.0))
            # across: only once the can clears the walls (straight up out of the first bin)
            k = 1.0 if d < 0.04 else float(np.clip((can[2] - self.CLEAR_Z + 0.03) / 0.03, 0.0, 1.0))
            xy = can[:2] + k * (self._place - can[:2])
            target = np.array([xy[0], xy[1], z + self.GRASP_HEIGHT]) - err  # where the gripper holds it
            return _action(eef, target, R, DOWN, CLOSE)
        near = bool(np.all(np.abs(err) < self.AT_CAN))
        if near and gap < self.OPEN_GAP:  # closing around it
            return _action(eef, grasp, R, DOWN, CLOSE)
        # the x, y error allowed grows from ALIGNED at the approach height to twice that at the
        # grasp point: near its reach the arm drifts outward as it lowers, and re-aligning from
        # low there straightens the elbow into its limit (a singularity OSC cannot leave)
        lowered = float(np.clip((grasp[2] + self.APPROACH - eef[2]) / self.APPROACH, 0.0, 1.0))
        # descending firmly (gain 2): OSC lags near its reach
        return _line_up_descend_close(eef, grasp, R, DOWN, near, self.ALIGNED * (1.0 + lowered), self.APPROACH, 0.03,
                                      gain=2.0)


_EXPERTS["robosuite/pick-place-can"] = PickPlaceCanExpert
