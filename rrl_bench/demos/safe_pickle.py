"""Load pickles that may only hold numpy arrays and plain containers.

A pickle names callables that run when it loads (`__reduce__`), so a demo file from the
internet is code. This unpickler resolves only the globals numpy needs to rebuild arrays,
dtypes and scalars, plus a few harmless builtins; any other global stops the load before
anything is called. dict, list, tuple, str, numbers and bytes are pickle opcodes and need
no global at all.
"""
from __future__ import annotations

import io
import pickle
from pathlib import Path

import numpy as np

# (module, name) pairs that rebuild numpy data; numpy 1.x and 2.x spell the module differently
_NUMPY = {"_reconstruct", "scalar", "_frombuffer", "ndarray", "dtype"}
_NUMPY_MODULES = {"numpy", "numpy.core.multiarray", "numpy._core.multiarray", "numpy.core.numeric",
                  "numpy._core.numeric"}
_ALLOWED = {
    ("builtins", "set"), ("builtins", "frozenset"), ("builtins", "complex"), ("builtins", "slice"),
    ("__builtin__", "set"), ("__builtin__", "frozenset"),
    ("collections", "OrderedDict"),
    ("_codecs", "encode"),  # protocol-2 pickles store bytes as _codecs.encode(text, "latin1")
}


class UnsafePickleError(ValueError):
    """The pickle refers to something other than numpy data and plain containers."""


class _RestrictedUnpickler(pickle.Unpickler):
    def __init__(self, file, where: str):
        super().__init__(file, encoding="latin1")  # latin1 reads Python 2 numpy pickles
        self.where = where

    def find_class(self, module: str, name: str):
        if (module in _NUMPY_MODULES and name in _NUMPY) or _is_numpy_type(module, name):
            return _resolve(module, name)
        if (module, name) in _ALLOWED:
            return _latin1_encode if module == "_codecs" else _resolve(module, name)
        raise UnsafePickleError(f"{self.where}: refers to {module}.{name}, which is not numpy data or a plain "
                                "container; refusing to load it (unpickling can run code)")

    def persistent_load(self, pid):
        raise UnsafePickleError(f"{self.where}: uses persistent ids; refusing to load it")


def _is_numpy_type(module: str, name: str) -> bool:
    """numpy scalar types (numpy.float64) and numpy 2's dtype classes (numpy.dtypes.Float64DType)."""
    if module == "numpy":
        obj = getattr(np, name, None)
        return isinstance(obj, type) and issubclass(obj, np.generic)
    return module == "numpy.dtypes" and name.endswith("DType")


def _latin1_encode(text: str, encoding: str = "latin1") -> bytes:
    if encoding.lower().replace("-", "") != "latin1":
        raise UnsafePickleError(f"pickle asks _codecs.encode for encoding {encoding!r}; only latin1 is allowed")
    return text.encode("latin1")


def _resolve(module: str, name: str):
    if module.startswith("numpy"):
        import importlib

        try:
            return getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError):  # a numpy-2 pickle read by numpy 1.x or back
            alt = module.replace("numpy._core", "numpy.core") if "_core" in module else module.replace("numpy.core", "numpy._core")
            return getattr(importlib.import_module(alt), name)
    import builtins
    import collections

    return getattr({"builtins": builtins, "__builtin__": builtins, "collections": collections}[module], name)


def safe_load(data: bytes, where: str = "pickle"):
    try:
        return _RestrictedUnpickler(io.BytesIO(data), where).load()
    except UnsafePickleError:
        raise
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, IndexError, TypeError, ValueError) as e:
        raise UnsafePickleError(f"{where}: not a readable pickle ({type(e).__name__}: {e})") from None


def safe_load_file(path: str | Path):
    path = Path(path)
    return safe_load(path.read_bytes(), str(path))


__all__ = ["safe_load", "safe_load_file", "UnsafePickleError"]
