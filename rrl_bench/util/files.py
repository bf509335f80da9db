"""Atomic file writes: every stored file is written to a temp file beside it, then renamed over.

A killed process leaves either the old file or the new one, never half of one. Callers that
write through a library (numpy, torch, h5py) use `atomic_path`; text and JSON have helpers.
"""
from __future__ import annotations

import errno
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# A store that cannot be written (full disk, quota, read-only or not ours) stops the work: every
# later write would fail the same way. The command line reports it in one line (exit 2); what was
# stored before stays, so a resume after the fix finishes the work.
STORE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM})


class StoreWriteError(OSError):
    """A stored file could not be written; `filename` is the file meant, not a temp file."""

    def __str__(self) -> str:
        return f"cannot write {self.filename}: {self.strerror}"


def is_store_error(exc: BaseException) -> bool:
    return isinstance(exc, OSError) and exc.errno in STORE_ERRNOS


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temp path beside `path` (same suffix, so libraries keep their extension); on a
    clean exit it is made readable as an ordinary new file would be and renamed over `path`;
    on an error it is removed and `path` is untouched."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}")
        os.close(fd)
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes the file private; stored results are not
        os.replace(tmp, path)
    except OSError as exc:
        if is_store_error(exc) and not isinstance(exc, StoreWriteError):
            raise StoreWriteError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path)) from exc
        raise
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike, text: str, newline: str | None = None) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline=newline) as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())


def atomic_write_json(path: str | os.PathLike, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def read_json(path: str | os.PathLike):
    with open(path) as f:
        return json.load(f)
