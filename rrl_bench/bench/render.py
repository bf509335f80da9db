"""`rrl-bench bench render`: physics step and per-frame render cost per task and shadow setting."""
from __future__ import annotations

import json
import statistics
import time

import click
import numpy as np

from rrl_bench.tasks import TASKS
from rrl_bench.envs.factory import make


def measure(task_id: str, shadow_size: int, image_size: int, steps: int) -> dict:
    env = make(task_id, image_size=image_size, shadow_size=shadow_size)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    step_ms, render_ms = [], []
    for _ in range(steps):
        a = rng.uniform(-1, 1, env.action_space.shape)
        t0 = time.perf_counter()
        env.sim.step(a)
        t1 = time.perf_counter()
        env.render_pixels()
        t2 = time.perf_counter()
        step_ms.append(1e3 * (t1 - t0))
        render_ms.append(1e3 * (t2 - t1) / len(env.task.cameras))
    env.close()
    return {"task": task_id, "family": env.task.family, "shadow_size": shadow_size, "image_size": image_size,
            "step_ms": statistics.median(step_ms), "render_ms_per_frame": statistics.median(render_ms)}


@click.command("render")
@click.option("--task", "tasks", multiple=True, help="task ids (default: all)")
@click.option("--family", "families", multiple=True,
              type=click.Choice(sorted({t.family for t in TASKS.values()})), help="every task of these families")
@click.option("--shadow-sizes", default="0,1024,4096", show_default=True, help="comma-separated; 0 = shadows off")
@click.option("--image-size", default=128, show_default=True)
@click.option("--steps", default=30, show_default=True)
@click.option("--conditions", default=None,
              help="per-condition cost instead: comma-separated condition ids, or 'all' (every named factor); "
                   "ms per task family to apply it at reset and every step, to render a frame with it (visual) "
                   "and to step the physics (dynamics), at the default shadow size")
@click.option("--json", "as_json", is_flag=True)
def command(tasks, families, shadow_sizes, image_size, steps, conditions, as_json):
    """Median physics-step and render cost per frame, for each task and shadow map size."""
    sizes = [int(s) for s in shadow_sizes.split(",")]
    chosen = list(tasks) + [t for t, spec in TASKS.items() if spec.family in families and t not in tasks]
    if conditions is not None:
        _condition_costs(chosen or list(TASKS), conditions, image_size, steps, as_json)
        return
    rows = [measure(t, s, image_size, steps) for t in (chosen or TASKS) for s in sizes]
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return
    click.echo(f"{'task':<22}{'shadow':>8}{'step ms':>10}{'render ms/frame':>17}")
    for r in rows:
        click.echo(f"{r['task']:<22}{r['shadow_size']:>8}{r['step_ms']:>10.2f}{r['render_ms_per_frame']:>17.2f}")


def _condition_costs(tasks, conditions, image_size, steps, as_json) -> None:
    from rrl_bench.bench import perturb
    from rrl_bench.perturb import UnknownConditionError, get_condition

    ids = perturb.CONDITIONS if conditions == "all" else tuple(c.strip() for c in conditions.split(",") if c.strip())
    try:
        ids = tuple(dict.fromkeys(("clean", *(get_condition(c).id for c in ids))))
    except UnknownConditionError as exc:
        raise click.UsageError(str(exc)) from None
    res = perturb.measure(tasks, ids, image_size=image_size, steps=steps)
    if as_json:
        click.echo(json.dumps(res, indent=2))
        return
    click.echo(f"{'family':<11}{'condition':<22}{'reset ms':>10}{'step ms':>10}{'render ms':>11}{'x bare':>8}"
               f"{'physics ms':>12}")
    for fam, f in res["families"].items():
        for c in ids:
            render = f"{f['render_ms'][c]:>11.2f}{f['render_vs_bare'][c]:>8.2f}" if c in f["render_ms"] else f"{'-':>11}{'-':>8}"
            physics = f"{f['physics_ms'][c]:>12.3f}" if c in f["physics_ms"] else f"{'-':>12}"
            click.echo(f"{fam:<11}{c:<22}{f['reset_ms'][c]:>10.3f}{f['step_ms'][c]:>10.4f}{render}{physics}")
