"""Child processes that end with their parent.

A spawn pool's workers block on a queue whose write end they hold themselves, so when
the driver is killed (SIGKILL, OOM, a closed terminal) they would sleep forever, or
finish their run and start the next one, writing into a store nobody watches. Linux's
parent-death signal ends them instead; elsewhere this is a no-op.
"""
from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int, sig: int = signal.SIGTERM) -> None:
    """Have the kernel send `sig` to this process when the process `parent_pid` exits."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before the request was made
        os.kill(os.getpid(), sig)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def worker_init(parent_pid: int) -> None:
    """Pool initializer: SIGTERM (sent by the kernel when the driver dies) unwinds like Ctrl-C."""
    signal.signal(signal.SIGTERM, _raise_interrupt)
    die_with_parent(parent_pid)
