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
