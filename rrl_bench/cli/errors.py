"""How every command reports bad input: one line on stderr, exit code 2, no work done."""
from __future__ import annotations

import click


class InputError(click.ClickException):
    """Bad input (a suite, a preset, missing weights): one line, exit code 2, no work done."""

    exit_code = 2


def or_fail(fn):
    """Turn a validation error into one line on stderr and exit code 2."""
    try:
        return fn()
    except (ValueError, RuntimeError) as exc:  # RuntimeError: e.g. no GL backend
        raise InputError(str(exc).splitlines()[0]) from None
