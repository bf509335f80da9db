"""`rrl-bench distractors ...`: the lead mounts `cli` under the main command."""
from __future__ import annotations

from pathlib import Path

import click

from rrl_bench.envs.gallery import DEFAULT_CONDITIONS


def _split(values) -> list[str]:
    out = []
    for v in values:
        out.extend(p.strip() for p in v.split(",") if p.strip())
    return out


@click.group("distractors", help="Evaluation conditions: visual distractors and sensor perturbations.")
def cli():
    pass


@cli.command("preview")
@click.option("--task", "task_id", required=True, help="Task id, e.g. adroit/door.")
@click.option("--conditions", multiple=True,
              help="Condition ids, comma-separated or repeated (default: clean and the visual ones).")
@click.option("--n", type=click.IntRange(1, 32), default=4, show_default=True, help="Samples (columns).")
@click.option("--size", type=click.IntRange(16, 1024), default=128, show_default=True, help="Image size, pixels.")
@click.option("--seed", type=int, default=0, show_default=True, help="Base seed of the sample episodes.")
@click.option("--steps", default=None,
              help="Columns are these control steps of one episode (zero actions), e.g. 0,10,20: the moving "
                   "factors' motion. Writes <task>_steps.png.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Output folder.")
def preview_cmd(task_id, conditions, n, size, seed, steps, out_dir):
    """Write a PNG grid (rows: conditions, columns: samples) and the sampled parameters."""
    from rrl_bench.perturb import PresetError, UnknownConditionError, get_condition
    from rrl_bench.envs.gallery import preview
    from rrl_bench.tasks import UnknownTaskError, get_task

    conds = _split(conditions) or list(DEFAULT_CONDITIONS)
    try:
        get_task(task_id)
        for c in conds:
            get_condition(c)
    except (UnknownTaskError, UnknownConditionError, PresetError) as exc:
        raise click.UsageError(str(exc)) from None
    try:
        at = [int(t) for t in steps.split(",")] if steps else None
        png, meta = preview(task_id, out_dir, conds, n=n, size=size, seed=seed, steps=at)
    except ValueError as exc:  # not integers, or not ascending from 0
        raise click.UsageError(f"--steps: expected ascending control steps from 0, e.g. 0,10,20 ({exc})") from None
    click.echo(f"{png}\n{meta}")


@cli.command("check")
@click.argument("files", nargs=-1, type=click.Path(exists=True, dir_okay=False, path_type=Path))
def check_cmd(files):
    """Validate preset files (default: every preset on the search path)."""
    from rrl_bench.perturb import PresetError
    from rrl_bench.perturb.presets import load_presets, parse_preset, resolve, SEVERITIES

    try:
        if files:
            for f in files:
                parse_preset(f)
            presets = load_presets()
            for f in files:
                p = parse_preset(f)
                merged = {**presets, p.id: p}
                for sev in SEVERITIES:
                    resolve(p.id, sev, merged)
            names = [f.stem for f in files]
        else:
            names = list(load_presets())
    except PresetError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"ok: {', '.join(names)}")
