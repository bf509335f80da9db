"""`rrl-bench saliency`: the lead mounts `cli` under the main command."""
from __future__ import annotations

from pathlib import Path

import click


@click.command("saliency")
@click.option("--task", "task_id", required=True, help="task id, e.g. adroit/door")
@click.option("--encoder", default=None, help="ImageNet backbone id (default: the run's encoder, else resnet34)")
@click.option("--weights", default="imagenet", show_default=True,
              help="imagenet | random (unofficial, labelled) | PATH to a state dict with its classifier; "
                   "ignored with --run (the run's weights)")
@click.option("--run", "run_dir", type=click.Path(path_type=Path), default=None,
              help="a DAPG-family run directory (runs/_store/<run-id>): adds maps of the policy's action")
@click.option("--conditions", required=True, help="comma-separated condition ids; clean is added if absent")
@click.option("--episodes", type=int, default=2, show_default=True, help="evaluation-seed episodes per condition")
@click.option("--image-size", type=int, default=None, help="frame size in pixels (default: the run's, else 128)")
@click.option("--steps", default="0,20", show_default=True,
              help="zero-action steps at which frames are taken (0 is the reset frame)")
@click.option("--action", default="norm", show_default=True,
              help="policy target: norm (L2 norm of the mean action) or an action index")
@click.option("--seed", type=int, default=0, show_default=True, help="seed of random weights")
@click.option("--device", default="cpu", show_default=True)
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), required=True)
def cli(task_id, encoder, weights, run_dir, conditions, episodes, image_size, steps, action, seed, device, out_dir):
    """Grad-CAM and guided-backprop maps per frame and condition (PNGs) and the share of
    saliency on object and robot pixels, clean vs each condition (saliency.json)."""
    from rrl_bench.cli.errors import InputError, or_fail
    from rrl_bench.saliency.command import SaliencyConfig, parse_list, parse_steps, run

    cfg = or_fail(lambda: SaliencyConfig(task=task_id, conditions=parse_list(conditions), out=out_dir,
                                          encoder=encoder, weights=weights, run=run_dir, episodes=episodes,
                                          image_size=image_size, steps=parse_steps(steps), action=action,
                                          seed=seed, device=device))
    try:
        summary = run(cfg, progress=lambda msg: click.echo(msg, err=True))
    except ValueError as exc:  # bad weights, run directory, task targets: one line, exit 2
        raise InputError(str(exc).splitlines()[0]) from None
    for name in summary["targets"]:
        for method in ("gradcam", "guided_backprop"):
            cells = [f"{c} {_fmt(summary['summary'][c][name][method])}" for c in summary["conditions"]]
            click.echo(f"object mass, {name} {method}: " + ", ".join(cells))
    click.echo(f"saliency: {out_dir / 'saliency.json'}")


def _fmt(v):
    return "-" if v is None else f"{v:.3f}"
