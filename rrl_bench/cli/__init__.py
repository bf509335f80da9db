"""The `rrl-bench` command line."""
from __future__ import annotations

import importlib
import json
import sys

import click

from rrl_bench.core.profiles import PROFILES
from rrl_bench.util.files import is_store_error
from rrl_bench.cli.errors import InputError, or_fail  # noqa: F401 (InputError: the commands' error type)

# Sub-commands that live beside the code they drive, loaded only when called.
_LAZY = {
    "distractors": ("rrl_bench.cli.distractors", "cli", "preview the evaluation conditions"),
    "demos": ("rrl_bench.cli.demos", "cli", "generate, import and inspect demonstrations"),
    "report": ("rrl_bench.cli.report", "report", "write the HTML/Markdown/JSON report of a suite"),
    "compare": ("rrl_bench.cli.report", "compare", "CI regression gate against a baseline results.json"),
    "leaderboard": ("rrl_bench.cli.report", "leaderboard", "add to and show leaderboard.csv"),
    "saliency": ("rrl_bench.cli.saliency", "cli", "Grad-CAM and guided-backprop maps under each condition"),
    "store": ("rrl_bench.cli.store", "cli", "maintain a run store (migrate: re-key runs made before run identities; import: copy finished runs in)"),
    "evaluate": ("rrl_bench.cli.evaluate", "evaluate", "evaluate kept policies under new conditions (no retraining)"),
}
_BENCH = {
    "render": ("rrl_bench.bench.render", "command", "per-task step and render cost"),
    "encoders": ("rrl_bench.bench.encoders", "command", "encoder throughput, batched vs one at a time"),
    "sampler": ("rrl_bench.bench.sampler", "command", "stage limits, pipeline ceiling, samples/s per layout"),
    "gpu": ("rrl_bench.bench.gpu", "command", "the sampler's stages on CUDA (fp16, EGL), one JSON line"),
    "sac": ("rrl_bench.bench.sac", "command", "SAC-family env and update steps/s"),
    "sac-learn": ("rrl_bench.bench.sac", "learn_command", "train a SAC method to a budget and evaluate"),
}


class LazyGroup(click.Group):
    def __init__(self, *args, lazy: dict, **kwargs):
        super().__init__(*args, **kwargs)
        self.lazy = lazy

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(self.lazy))

    def get_command(self, ctx, name):
        if name in self.lazy:
            module, attr, help_text = self.lazy[name]
            try:
                return getattr(importlib.import_module(module), attr)
            except (ImportError, AttributeError) as exc:
                @click.command(name, help=f"{help_text} (not available: {exc})")
                def unavailable():
                    raise click.ClickException(f"'{name}' is not available in this build: {exc}")

                return unavailable
        return super().get_command(ctx, name)

    def format_commands(self, ctx, formatter):
        rows = [(n, (self.lazy[n][2] if n in self.lazy else self.get_command(ctx, n).get_short_help_str()))
                for n in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, lazy=_LAZY, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="rrl-bench")
def main():
    """rrl-bench: train RRL and its baselines, evaluate them under visual distractors and
    sensor noise, and report scores, compute cost and regressions.

    Start with `rrl-bench run --suite smoke`, then `rrl-bench run --suite adroit-distractors`.
    """


@main.command()
@click.option("--suite", "suite_name", required=True, help="shipped suite name (see `list suites`) or path to a .toml")
@click.option("--profile", default=None, help="override the suite's budget profile: " + " | ".join(PROFILES))
@click.option("--workers", default="auto", show_default=True,
              help="parallel runs on this machine (process pool); auto: one per core, at most one per 2 GiB of RAM")
@click.option("--store", default="runs", show_default=True, help="run store directory (may be a shared filesystem)")
@click.option("--encoder-weights", default="imagenet", show_default=True,
              help="imagenet | random (unofficial, labelled) | PATH to a state dict; per encoder: "
                   "ENCODER=WEIGHTS items, e.g. resnet34=random (the others stay imagenet)")
@click.option("--offline", is_flag=True, envvar="RRL_BENCH_OFFLINE",
              help="never download torchvision ImageNet weights (also RRL_BENCH_OFFLINE=1); an absent file "
                   "stops the command before any work")
@click.option("--executor", type=click.Choice(["local", "ray"]), default="local", show_default=True)
@click.option("--address", default=None, help="Ray cluster address (auto | ray://host:10001); ray executor only")
@click.option("--cpus-per-run", default=1.0, show_default=True, help="Ray resources per run")
@click.option("--gpus-per-run", default=0.0, show_default=True, help="Ray resources per run (fractions allowed)")
@click.option("--retries", default=2, show_default=True, help="Ray: retries of a run whose worker died")
@click.option("--no-report", is_flag=True, help="skip writing the report after the runs")
@click.option("--collect-only", is_flag=True,
              help="train and evaluate nothing: write results.json from the runs already in the store "
                   "(a suite made in pieces; unfinished runs are listed with their status)")
@click.option("--quiet", is_flag=True, help="no progress bars")
@click.option("--task", "tasks", multiple=True, help="train and evaluate only this task of the suite (repeatable)")
@click.option("--method", "methods", multiple=True, help="only this method of the suite (repeatable)")
@click.option("--seed", "seeds", multiple=True, type=int, help="only this seed of the suite (repeatable); "
              "results.json still lists the whole suite, the runs not in the store as missing")
def run(suite_name, profile, workers, store, encoder_weights, offline, executor, address, cpus_per_run,
        gpus_per_run, retries, no_report, collect_only, quiet, tasks, methods, seeds):
    """Train and evaluate every run of a suite; finished runs are skipped, killed ones resume."""
    from rrl_bench.run import preflight
    from rrl_bench.run.executor import parse_workers, run_suite
    from rrl_bench.run.suites import RunSelection, load_suite

    suite = or_fail(lambda: load_suite(suite_name, profile))
    selection = or_fail(lambda: RunSelection(tasks, methods, seeds).check(suite))
    workers = or_fail(lambda: parse_workers(workers))
    if not collect_only:  # what would be trained: the selected part of the grid
        or_fail(lambda: preflight.check(selection.narrow(suite), encoder_weights, executor, offline=offline))
    options = {}
    if executor == "ray":
        options = {"address": address, "cpus_per_run": cpus_per_run, "gpus_per_run": gpus_per_run, "retries": retries}
    out = run_suite(suite, store, workers, encoder_weights, executor, progress=not quiet, collect_only=collect_only,
                    selection=selection, **options)
    results = json.loads(out.read_text())
    click.echo(f"results: {out}")
    for run_id, err in results["failures"].items():
        click.echo(f"failed run {run_id}: {err}", err=True)
    if not no_report:
        try:
            from rrl_bench.report import write_report
        except ImportError:
            pass
        else:
            click.echo(f"report: {write_report(out.parent)}")
    if results["failures"]:
        sys.exit(1)


@main.command("list")
@click.argument("what", type=click.Choice(["tasks", "methods", "encoders", "distractors", "suites", "profiles"]))
@click.option("--json", "as_json", is_flag=True, help="print a JSON list of objects (each has id and description)")
def list_(what, as_json):
    """List the registries."""
    from rrl_bench.cli import listing as registries

    items = or_fail(lambda: registries.describe(what))  # e.g. a malformed user preset
    if as_json:
        click.echo(json.dumps(items, indent=2))
        return
    width = max((len(i["id"]) for i in items), default=0)
    for item in items:
        click.echo(f"{item['id']:<{width}}  {item['description']}")
        for line in item.get("details", ()):  # e.g. a condition's ranges per severity
            click.echo(f"{'':<{width}}    {line}")


@main.group(cls=LazyGroup, lazy=_BENCH)
def bench():
    """Measure the expensive parts (render, encode, sample) as ratios within one command."""


def entry():
    """Console entry point: a broken GL backend is one line, not a PyOpenGL traceback."""
    from rrl_bench.util import gl as _gl

    if _gl.IMPORT_ERROR:
        click.echo(f"Error: {_gl.IMPORT_ERROR}", err=True)
        sys.exit(2)
    try:
        main()
    except OSError as exc:  # a full disk, a read-only store, no permission: one line, and a resume finishes
        if not is_store_error(exc):
            raise
        click.echo(f"Error: cannot write {exc.filename or 'to the store'}: {exc.strerror or exc} "
                   "(what was stored before is kept; fix it and run the same command again)", err=True)
        sys.exit(2)

