"""`rrl-bench store`: maintenance of a run store (mounted by rrl_bench.cli)."""
from __future__ import annotations

from pathlib import Path

import click


@click.group("store")
def cli():
    """Maintain a run store."""


@cli.command("migrate")
@click.argument("root", metavar="DIR", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--rename", "renames", multiple=True, metavar="OLD=NEW",
              help="a run of method OLD that no longer matches OLD but matches NEW becomes a run of NEW "
                   "(a setting that moved to a method of its own); repeatable")
def migrate(root, renames):
    """Re-key the runs of a store made before run identities: a run whose recorded inputs match
    today's moves to its new id (results.json files follow); one that differs is marked stale,
    with the field that differs. Nothing is deleted."""
    from rrl_bench.core.methods import METHODS
    from rrl_bench.run.migrate import migrate_store

    table = {}
    for item in renames:
        old, sep, new = (part.strip() for part in item.partition("="))
        if not sep or old not in METHODS or new not in METHODS:
            raise click.BadParameter(f"{item!r}: give OLD=NEW with two registered method ids", param_hint="--rename")
        table[old] = new
    try:
        report = migrate_store(root, echo=click.echo, renames=table)
    except FileNotFoundError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(report.summary())


@cli.command("import")
@click.argument("source", metavar="SRC", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--into", "dest", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="the store that receives the runs (e.g. reports/reference)")
@click.option("--run", "run_ids", multiple=True, metavar="ID", help="a run id to import (repeatable; default: every finished run)")
def import_(source, dest, run_ids):
    """Copy finished runs' kept files (spec, identity, status, provenance, policy, curve, evaluation
    records; no checkpoints) from SRC into another store. A rerun of a run that has no policy
    takes its place, the earlier files kept under superseded/; a different training of the same
    id is left alone. Then `rrl-bench run --suite S --store DEST --collect-only` updates results.json."""
    from rrl_bench.run.import_runs import RunImportError, import_runs

    try:
        report = import_runs(source, dest, list(run_ids) or None, echo=click.echo)
    except RunImportError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(report.summary())
    if report.conflicts:
        raise SystemExit(1)
