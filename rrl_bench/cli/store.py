"""`rrl-bench store`: maintenance of a run store (mounted by rrl_bench.cli)."""
from __future__ import annotations

from pathlib import Path

import click


@click.group("store")
def cli():
    """Maintain a run store."""


@cli.command("migrate")
@click.argument("root", metavar="DIR", type=click.Path(exists=True, file_okay=False, path_type=Path))
def migrate(root):
    """Re-key the runs of a store made before run identities: a run whose recorded inputs match
    today's moves to its new id (results.json files follow); one that differs is marked stale,
    with the field that differs. Nothing is deleted."""
    from rrl_bench.run.migrate import migrate_store

    try:
        report = migrate_store(root, echo=click.echo)
    except FileNotFoundError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(report.summary())
