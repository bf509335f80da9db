"""The task registry: sixteen tasks across four simulator families, tagged like dm_control's suite."""
from __future__ import annotations

from rrl_bench.tasks.spec import CameraSpec, TaskSpec

_ADROIT = "gymnasium-robotics 1.4.2 AdroitHand{}-v1"
# Meta-World's own cameras render upside down through a plain mujoco.Renderer; add one.
_SAWYER_RIG = (CameraSpec("front", (0.95, 0.25, 0.55), (0.0, 0.65, 0.05)),)
_SAWYER = "Meta-World 3.1.1 {} (Sawyer, goal observable; stands in for MJRL's Sawyer task)"


def _adroit(name, horizon, cameras, added, color_targets, success_steps, desc):
    return TaskSpec(
        id=f"adroit/{name}", family="adroit", description=desc,
        backend=_ADROIT.format(name.capitalize()), horizon=horizon, cameras=cameras,
        metric="success", success_steps=success_steps, added_cameras=added,
        color_targets=color_targets, tags=("adroit", "manipulation", "hand", "demos"),
    )


def _robosuite(name, env, horizon, color_targets, desc):
    return TaskSpec(
        id=f"robosuite/{name}", family="robosuite", description=desc,
        backend=f"robosuite 1.5.2 {env} (Panda, OSC_POSE, 20 Hz)", upstream=env,
        horizon=horizon, cameras=("agentview",),
        metric="success", success_steps=0, color_targets=color_targets,
        tags=("robosuite", "manipulation", "panda", "demos"),
    )


def _dmc(domain, task, repeat, camera, joints, color_targets, desc):
    return TaskSpec(
        id=f"dmc/{domain.replace('ball_in_cup', 'cup')}-{task}", family="dmc", description=desc,
        backend=f"dm_control 1.0.28 suite {domain}/{task}", dmc_task=(domain, task), horizon=1000 // repeat,
        cameras=(camera,),
        metric="return", action_repeat=repeat, proprio_joints=joints, color_targets=color_targets,
        tags=("dmc", "locomotion" if domain in ("cheetah", "walker") else "control"),
    )


TASKS: dict[str, TaskSpec] = {t.id: t for t in [
    _adroit("pen", 100, ("vil_camera",), (), ("Object", "target"), 20,
            "Reorient a pen in hand to match a target orientation"),
    _adroit("door", 200, ("top",), (CameraSpec("top", (0.0, -0.35, 1.15), (-0.15, 0.05, 0.25)),),
            ("frame", "door", "latch"), 25, "Undo the latch and swing the door open"),
    _adroit("hammer", 200, ("top",), (CameraSpec("top", (0.0, -0.45, 1.05), (0.05, 0.05, 0.15)),),
            ("Object", "nail_board", "nail"), 25, "Pick up the hammer and drive the nail into the board"),
    _adroit("relocate", 200, ("cam1", "cam2", "cam3"), (
        CameraSpec("cam1", (0.0, -0.9, 0.75), (0.0, 0.0, 0.1)),
        CameraSpec("cam2", (-0.65, -0.1, 0.5), (0.0, 0.0, 0.1)),
        CameraSpec("cam3", (0.65, -0.1, 0.5), (0.0, 0.0, 0.1)),
    ), ("Object",), 25, "Pick up the ball and move it to the target position"),
    TaskSpec(
        id="mjrl/peg-insertion", family="mjrl", description="Sawyer arm inserts a peg into a hole in a box",
        backend=_SAWYER.format("peg-insert-side-v3"), upstream="peg-insert-side-v3",
        horizon=200, cameras=("front",), added_cameras=_SAWYER_RIG,
        metric="success", success_steps=0, color_targets=("peg", "box"),
        tags=("mjrl", "metaworld", "manipulation", "sawyer", "demos"),
    ),
    TaskSpec(
        id="mjrl/reacher", family="mjrl", description="Sawyer arm moves its end effector to a goal position",
        backend=_SAWYER.format("reach-v3"), upstream="reach-v3",
        horizon=150, cameras=("front",), added_cameras=_SAWYER_RIG,
        metric="success", success_steps=0, color_targets=("obj", "goal"),
        tags=("mjrl", "metaworld", "reaching", "sawyer", "demos"),
    ),
    _robosuite("lift", "Lift", 100, ("cube_main",), "Panda arm picks up a cube and lifts it"),
    _robosuite("door", "Door", 150, ("Door_main",), "Panda arm turns the handle and pulls the door open"),
    _robosuite("stack", "Stack", 150, ("cubeA_main", "cubeB_main"), "Panda arm stacks one cube on another"),
    _robosuite("pick-place-can", "PickPlaceCan", 200, ("Can_main", "VisualCan_main"),
               "Panda arm picks a can out of one bin and places it in its quadrant of the other"),
    _dmc("cartpole", "swingup", 8, "fixed", ("slider", "hinge_1"), ("cart", "pole_1"), "Swing up and balance a pole on a cart"),
    _dmc("reacher", "easy", 4, "fixed", ("shoulder", "wrist"), ("arm", "hand", "finger", "target"), "Two-link arm reaches a large target"),
    _dmc("cheetah", "run", 4, "side", ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"),
         ("torso", "bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"), "Planar cheetah runs forward"),
    _dmc("walker", "walk", 2, "side", ("right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle"),
         ("torso", "right_thigh", "right_leg", "right_foot", "left_thigh", "left_leg", "left_foot"),
         "Planar biped walks forward"),
    _dmc("ball_in_cup", "catch", 4, "cam0", ("cup_x", "cup_z"), ("cup", "ball"), "Swing a tethered ball into a cup"),
    _dmc("finger", "spin", 2, "cam0", ("proximal", "distal"), ("proximal", "distal", "spinner"), "Finger spins a hinged body"),
]}


class UnknownTaskError(ValueError):
    pass


def get_task(task_id: str) -> TaskSpec:
    if task_id not in TASKS:
        raise UnknownTaskError(f"unknown task {task_id!r}; available: {', '.join(TASKS)}")
    return TASKS[task_id]
