"""What the conditions cost: applying them at reset and per step, and rendering with them.

`measure()` returns a dict (medians, milliseconds); `rrl-bench bench render --conditions all`
prints its table, and `python -m rrl_bench.bench.perturb [--tasks ...] [--json FILE]` the whole
dict. Per task:
  attach_ms[cond]       once per env: binding the condition (random-object sweeps the
                        robot's joint ranges here)
  reset_ms[cond]        ActiveCondition.on_reset (restore the clean scene, draw, write fields)
  step_ms[cond]         ActiveCondition.on_step and on_proprio, once per control step (the
                        moving kinds move their lights, cameras, objects and clips here)
  render_ms[variant]    one camera frame: `bare` (the model without the rig), `clean` (rig
                        present, hidden) and each visual condition; rendered round robin
                        so a busy machine slows every variant alike
  render_vs_bare        render_ms / render_ms["bare"]
  physics_ms[cond]      one control step of the simulator (random actions), for clean and each
                        dynamics condition: what resized, heavier or damped objects cost
Per family: the median over its tasks. All conditions share one compiled model per task
(they compile the same structure), so they are attached to one simulator in turn.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from rrl_bench.util import seeding

CONDITIONS = ("clean", "light-position", "light-direction", "light-intensity", "light-color", "moving-light",
              "object-color", "random-object", "random-object@hard", "moving-object", "all-visual", "camera-pose",
              "camera-fov", "camera-jitter", "texture", "moving-background", "sensor-noise", "sensor-dropout",
              "object-mass", "object-friction", "joint-damping", "object-size")


def _ms(samples) -> float:
    return round(1000 * statistics.median(samples), 4)


def measure_task(task_id: str, conditions=CONDITIONS, image_size: int = 84, resets: int = 20, steps: int = 200,
                 frames: int = 3, shadow_size: int | None = None, rounds: int = 6) -> dict:
    from rrl_bench.perturb import Condition, get_condition
    from rrl_bench.tasks import DEFAULT_SHADOW_SIZE, TaskEnv, get_task, make_simulator
    from rrl_bench.envs.factory import make

    shadow = DEFAULT_SHADOW_SIZE if shadow_size is None else shadow_size
    task = get_task(task_id)
    seeds = [seeding.episode_seed(0, i, "bench") for i in range(max(resets, rounds))]
    bare = TaskEnv(task, make_simulator(task, []), Condition("bare"), image_size=image_size, shadow_size=shadow)
    env = make(task_id, image_size=image_size, shadow_size=shadow)
    attach, reset, step, bound = {}, {}, {}, {}
    x = env.sim.proprio()
    for cid in conditions:
        cond = get_condition(cid)
        t0 = time.perf_counter()
        active = cond.attach(env.sim, env.task)
        attach[cid] = round(1000 * (time.perf_counter() - t0), 3)
        bound[cid] = (cond, active)
    for cid, (cond, active) in bound.items():
        times = []
        for s in seeds[:resets]:
            rng = seeding.rng(s, "condition", cond.id)
            t0 = time.perf_counter()
            active.on_reset(rng)
            times.append(time.perf_counter() - t0)
        if active.scene is not None:
            active.scene.restore()
        reset[cid] = _ms(times)
        srng = seeding.rng(0, "sensor", cond.id)
        active.on_reset(seeding.rng(0, "condition", cond.id))
        times = []
        for t in range(1, steps + 1):
            t0 = time.perf_counter()
            active.on_step(t)
            active.on_proprio(x, srng)
            times.append(time.perf_counter() - t0)
        if active.scene is not None:
            active.scene.restore()
        step[cid] = _ms(times)
    # renders, round robin over the variants so that a busy machine slows them alike
    variants = ["bare"] + [c for c in conditions if c == "clean" or bound[c][0].visual]
    samples: dict[str, list[float]] = {v: [] for v in variants}
    for r in range(rounds):
        for v in variants:
            if v == "bare":
                e = bare
            else:
                e = env
                if e.active_condition.scene is not None:
                    e.active_condition.scene.restore()
                e.condition, e.active_condition = bound[v]
            e.reset(seed=seeds[r])
            for _ in range(frames):
                t0 = time.perf_counter()
                e.render_pixels()
                samples[v].append((time.perf_counter() - t0) / len(task.cameras))
    physics = {}
    rng = np.random.default_rng(0)
    for v in [c for c in conditions if c == "clean" or bound[c][0].dynamics]:
        if env.active_condition.scene is not None:
            env.active_condition.scene.restore()
        env.condition, env.active_condition = bound[v]
        env.reset(seed=seeds[0])
        times = []
        for _ in range(steps):
            a = rng.uniform(env.action_space.low, env.action_space.high)
            t0 = time.perf_counter()
            env.sim.step(a)
            times.append(time.perf_counter() - t0)
        physics[v] = _ms(times)
    bare.close()
    env.close()
    render = {v: _ms(t) for v, t in samples.items()}
    return {"attach_ms": attach, "reset_ms": reset, "step_ms": step, "render_ms": render, "physics_ms": physics,
            "render_vs_bare": {v: round(render[v] / render["bare"], 3) for v in variants},
            "cameras": len(task.cameras)}


def measure(tasks=None, conditions=CONDITIONS, image_size: int = 84, resets: int = 20, steps: int = 200,
            frames: int = 3, shadow_size: int | None = None, rounds: int = 6) -> dict:
    """Medians (ms) per task and per family; see the module docstring for the fields."""
    from rrl_bench.tasks import TASKS

    tasks = list(TASKS) if tasks is None else list(tasks)
    per_task = {t: measure_task(t, conditions, image_size, resets, steps, frames, shadow_size, rounds) for t in tasks}
    families: dict[str, dict] = {}
    for fam in sorted({TASKS[t].family for t in tasks}):
        rows = [per_task[t] for t in tasks if TASKS[t].family == fam]
        families[fam] = {
            field: {k: round(statistics.median(r[field][k] for r in rows), 4) for k in rows[0][field]}
            for field in ("attach_ms", "reset_ms", "step_ms", "render_ms", "render_vs_bare", "physics_ms")
        }
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return {
        "settings": {"image_size": image_size, "resets": resets, "steps": steps, "frames": frames, "rounds": rounds,
                     "shadow_size": shadow_size, "render": os.environ.get("MUJOCO_GL"),
                     "cpus": os.cpu_count(), "machine": platform.processor() or platform.machine(),
                     "load_average_1min": load},
        "families": families,
        "tasks": per_task,
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="*", default=None)
    ap.add_argument("--image-size", type=int, default=84)
    ap.add_argument("--resets", type=int, default=20)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--json", default=None, help="also write the result here")
    args = ap.parse_args(argv)
    res = measure(args.tasks, image_size=args.image_size, resets=args.resets, frames=args.frames, rounds=args.rounds)
    text = json.dumps(res, indent=1)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text)
    print(json.dumps({"settings": res["settings"], "families": res["families"]}, indent=1))


if __name__ == "__main__":
    main()
