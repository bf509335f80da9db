"""Progress bars on a terminal only: a log file or CI output gets no carriage-return frames."""
from __future__ import annotations

import sys


def bar_disabled(wanted: bool) -> bool | None:
    """tqdm's `disable` argument: True when no bar is wanted; None (tqdm: off unless stderr
    is a terminal) when one is."""
    return None if wanted else True


def on_terminal() -> bool:
    return sys.stderr.isatty()
