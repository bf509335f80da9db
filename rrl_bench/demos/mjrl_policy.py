"""Read the DAPG authors' released policies (mjrl `MLP` pickles) without running their code.

    python -m rrl_bench.demos.mjrl_policy ../shared/third_party/hand_dapg/door-v0.pickle OUT.npz

An mjrl policy pickle holds an `MLP` whose `model` is an `FCNetwork`: torch `Linear`
layers with tanh between them, input/output shift and scale, and a `log_std` vector. A
plain unpickle would import mjrl and torch.nn and call whatever the file names. Here:

- mjrl and torch.nn classes become inert containers that only keep the attributes the
  pickle assigns (`_Inert`); no class of theirs is imported.
- tensors are rebuilt by torch's own rebuild functions from storages that
  `torch.load(..., weights_only=True)` reads out of the legacy bytes (the same functions
  torch's safe loader allows).
- `getattr(torch._C._VariableFunctions, "tanh")` (how mjrl stores its nonlinearity)
  becomes the string "tanh"; getattr on anything else is refused.
- every other global is refused with one line (UnsafePickleError), before it is called.

The result is written as a project-owned npz (`save_policy`): w0, b0, w1, b1, ...,
in_shift, in_scale, out_shift, out_scale, log_std, and a JSON `meta` string (source,
licence, sha256 of the pickle). `PolicyWeights.mean_action` is the policy's forward pass:
out_scale * f((obs - in_shift) / (in_scale + 1e-8)) + out_shift, f = Linear-tanh-...-Linear.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rrl_bench.util.files import atomic_path
from rrl_bench.demos.safe_pickle import UnsafePickleError, _RestrictedUnpickler

NPZ_FORMAT = "rrl-bench-mlp-policy/1"
_INERT_MODULES = ("mjrl.", "torch.nn.modules.")
_TORCH_REBUILD = {("torch._utils", "_rebuild_tensor_v2"), ("torch._utils", "_rebuild_parameter")}


class _Inert:
    """Stands in for a class the pickle names: keeps the pickled attributes, runs nothing."""
    qualname = "?"

    def __setstate__(self, state):
        object.__setattr__(self, "state", state if isinstance(state, dict) else {"_state": state})

    def get(self, key, default=None):
        return getattr(self, "state", {}).get(key, default)


class _TorchFunctions:
    """`torch._C._VariableFunctions`, whose attributes are only ever read as names here."""


def _load_storage(data: bytes):
    import torch

    return torch.load(io.BytesIO(data), weights_only=True)


def _getattr(obj, name: str):
    if obj is _TorchFunctions:
        return str(name)
    raise UnsafePickleError(f"pickle calls getattr on {type(obj).__name__}; only torch function names are allowed")


class _PolicyUnpickler(_RestrictedUnpickler):
    def __init__(self, file, where: str):
        super().__init__(file, where)
        self._inert: dict[str, type] = {}

    def find_class(self, module: str, name: str):
        if module.startswith(_INERT_MODULES):
            qualname = f"{module}.{name}"
            return self._inert.setdefault(qualname, type(name, (_Inert,), {"qualname": qualname}))
        if (module, name) in _TORCH_REBUILD:
            import torch._utils

            return getattr(torch._utils, name)
        if (module, name) == ("torch.storage", "_load_from_bytes"):
            return _load_storage
        if (module, name) == ("torch._C", "_VariableFunctions"):
            return _TorchFunctions
        if (module, name) == ("builtins", "getattr"):
            return _getattr
        if (module, name) == ("torch.nn.backends.thnn", "_get_thnn_function_backend"):
            return lambda *a: None  # a legacy backend handle; the policy does not need it
        return super().find_class(module, name)


@dataclass(frozen=True)
class PolicyWeights:
    """A tanh MLP Gaussian policy: layer weights (out, in) and biases, normalisation, log-std."""
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    in_shift: np.ndarray
    in_scale: np.ndarray
    out_shift: np.ndarray
    out_scale: np.ndarray
    log_std: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def obs_dim(self) -> int:
        return int(self.weights[0].shape[1])

    @property
    def act_dim(self) -> int:
        return int(self.weights[-1].shape[0])

    def mean_action(self, obs: np.ndarray) -> np.ndarray:
        x = (np.asarray(obs, np.float64) - self.in_shift) / (self.in_scale + 1e-8)
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            x = x @ w.T + b
            if i < len(self.weights) - 1:
                x = np.tanh(x)
        return x * self.out_scale + self.out_shift


def read_mjrl_pickle(path: str | os.PathLike) -> PolicyWeights:
    """The policy in an mjrl `MLP` pickle, read with the restricted unpickler above."""
    path = Path(path)
    data = path.read_bytes()
    try:
        obj = _PolicyUnpickler(io.BytesIO(data), str(path)).load()
    except UnsafePickleError:
        raise
    except Exception as e:  # noqa: BLE001  (a truncated or foreign file; no code of its own has run)
        raise UnsafePickleError(f"{path}: not a readable mjrl policy pickle ({type(e).__name__}: {e})") from None
    if not isinstance(obj, _Inert) or obj.qualname != "mjrl.policies.gaussian_mlp.MLP":
        raise UnsafePickleError(f"{path}: expected an mjrl.policies.gaussian_mlp.MLP, got "
                                f"{getattr(obj, 'qualname', type(obj).__name__)}")
    model = obj.get("model")
    if model is None or model.get("nonlinearity") != "tanh":
        raise UnsafePickleError(f"{path}: policy network missing or not tanh "
                                f"(nonlinearity {None if model is None else model.get('nonlinearity')!r})")
    layers = model.get("_modules")["fc_layers"].get("_modules")
    params = [layers[k].get("_parameters") for k in layers]
    arr = lambda t: np.asarray(t.detach().numpy() if hasattr(t, "detach") else t, np.float64)  # noqa: E731
    meta = {"source_file": path.name, "source_sha256": hashlib.sha256(data).hexdigest(),
            "source_class": obj.qualname}
    return _checked(PolicyWeights(tuple(arr(p["weight"]) for p in params), tuple(arr(p["bias"]) for p in params),
                                  arr(model.get("in_shift")), arr(model.get("in_scale")),
                                  arr(model.get("out_shift")), arr(model.get("out_scale")),
                                  arr(obj.get("log_std")), meta), str(path))


def _checked(p: PolicyWeights, where: str) -> PolicyWeights:
    if not p.weights or len(p.weights) != len(p.biases):
        raise ValueError(f"{where}: {len(p.weights)} weight matrices and {len(p.biases)} biases")
    for i, (w, b) in enumerate(zip(p.weights, p.biases)):
        prev = p.weights[i - 1].shape[0] if i else w.shape[1]
        if w.ndim != 2 or w.shape[1] != prev or b.shape != (w.shape[0],):
            raise ValueError(f"{where}: layer {i} has weight {w.shape} and bias {b.shape}, input width {prev}")
    for name, width in (("in_shift", p.obs_dim), ("in_scale", p.obs_dim), ("out_shift", p.act_dim),
                        ("out_scale", p.act_dim), ("log_std", p.act_dim)):
        if getattr(p, name).shape != (width,):
            raise ValueError(f"{where}: {name} has shape {getattr(p, name).shape}, expected ({width},)")
    arrays = (*p.weights, *p.biases, p.in_shift, p.in_scale, p.out_shift, p.out_scale, p.log_std)
    if not all(np.isfinite(a).all() for a in arrays):
        raise ValueError(f"{where}: policy weights contain NaN or inf")
    return p


def save_policy(p: PolicyWeights, path: str | os.PathLike, meta: dict | None = None) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"w{i}": w for i, w in enumerate(p.weights)} | {f"b{i}": b for i, b in enumerate(p.biases)}
    with atomic_path(path) as tmp:
        np.savez(tmp, **arrays, in_shift=p.in_shift, in_scale=p.in_scale, out_shift=p.out_shift,
                 out_scale=p.out_scale, log_std=p.log_std,
                 meta=np.array(json.dumps({"format": NPZ_FORMAT, **p.meta, **(meta or {})}, sort_keys=True)))
    return path


def load_policy(path: str | os.PathLike) -> PolicyWeights:
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            if meta.get("format") != NPZ_FORMAT:
                raise ValueError(f"format {meta.get('format')!r}, expected {NPZ_FORMAT!r}")
            n = sum(1 for k in f.files if k.startswith("w") and k[1:].isdigit())
            p = PolicyWeights(tuple(f[f"w{i}"] for i in range(n)), tuple(f[f"b{i}"] for i in range(n)),
                              f["in_shift"], f["in_scale"], f["out_shift"], f["out_scale"], f["log_std"], meta)
    except (OSError, KeyError, ValueError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a readable policy file ({e})") from None
    return _checked(p, str(path))


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        sys.exit("usage: python -m rrl_bench.demos.mjrl_policy POLICY.pickle OUT.npz")
    try:
        p = read_mjrl_pickle(argv[0])
    except (UnsafePickleError, ValueError, OSError) as e:
        sys.exit(str(e).splitlines()[0])
    out = save_policy(p, argv[1])
    print(f"wrote {out}: layers {[w.shape for w in p.weights]}, sha256 of source {p.meta['source_sha256'][:12]}")


__all__ = ["PolicyWeights", "read_mjrl_pickle", "save_policy", "load_policy", "UnsafePickleError"]

if __name__ == "__main__":
    main()
