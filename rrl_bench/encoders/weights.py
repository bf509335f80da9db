"""Where encoder weights come from, and checking that a state dict fits an architecture.

`imagenet`: torchvision's weights API and cache, torch.hub.get_dir()/checkpoints/<file>
(TORCH_HOME). The file must already be there: the check runs before any download is
tried, so an offline machine fails at once with a line naming the file and the folder.
`random`: the architecture's own init, seeded. PATH: a torch state dict file.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Mapping
from urllib.parse import urlparse

import torch

from rrl_bench import seeding
from rrl_bench.encoders.errors import EncoderError, WeightsMismatchError, WeightsMissingError
from rrl_bench.encoders.spec import EncoderSpec

KEYWORDS = ("imagenet", "random")


def weights_kind(weights: str | os.PathLike) -> str:
    """"imagenet", "random" or "file"."""
    return str(weights) if str(weights) in KEYWORDS else "file"


def check_choice(spec: EncoderSpec, weights: str | os.PathLike) -> None:
    kind = weights_kind(weights)
    if (kind == "file" and "PATH" not in spec.weight_choices) or (kind != "file" and kind not in spec.weight_choices):
        raise EncoderError(f"encoder {spec.id!r} does not take weights {str(weights)!r}; "
                           f"allowed: {', '.join(spec.weight_choices)}")


# -- imagenet ------------------------------------------------------------------------------
def imagenet_file(spec: EncoderSpec) -> Path:
    """The file torchvision would download `spec`'s ImageNet weights to."""
    from rrl_bench.encoders.backbones import imagenet_weights

    url = imagenet_weights(spec).url
    return Path(torch.hub.get_dir()) / "checkpoints" / os.path.basename(urlparse(url).path)


def require_imagenet_file(spec: EncoderSpec) -> Path:
    from rrl_bench.encoders.backbones import imagenet_weights

    path = imagenet_file(spec)
    if not path.is_file():
        raise WeightsMissingError(
            f"ImageNet weights for {spec.id} not found: put {path.name} ({imagenet_weights(spec).url}) "
            f"in {path.parent} (torch.hub.get_dir()/checkpoints; set TORCH_HOME to move it), "
            f"or use --encoder-weights random for a smoke run")
    return path


def load_imagenet(spec: EncoderSpec) -> dict[str, torch.Tensor]:
    """Through torchvision's own loader, which reads the cached file and never downloads it."""
    from rrl_bench.encoders.backbones import imagenet_weights

    path = require_imagenet_file(spec)
    try:
        return imagenet_weights(spec).get_state_dict(progress=False, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise EncoderError(f"cannot read ImageNet weights {path}: {_first_line(exc)}") from None


# -- files -----------------------------------------------------------------------------------
def resolve_file(weights: str | os.PathLike) -> Path:
    """A state dict file; a directory stands for its weights.pt (a trained VAE's cache entry)."""
    path = Path(weights).expanduser()
    if path.is_dir():
        path = path / "weights.pt"
    if not path.is_file():
        raise EncoderError(f"weights file not found: {path} (--encoder-weights takes imagenet, random or a path)")
    return path


def load_file(path: Path, mmap: bool = False) -> dict[str, torch.Tensor]:
    try:
        state = torch.load(path, map_location="cpu", weights_only=True, mmap=mmap)
    except Exception as exc:
        raise EncoderError(f"cannot read weights file {path} as a torch state dict: {_first_line(exc)}") from None
    if not isinstance(state, Mapping) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise WeightsMismatchError(f"weights file {path} is not a state dict (a mapping of names to tensors)")
    return dict(state)


# -- fitting -------------------------------------------------------------------------------
def fit_check(spec: EncoderSpec, expected: Mapping[str, torch.Tensor], state: Mapping[str, torch.Tensor],
              source: str) -> dict[str, torch.Tensor]:
    """`state` without the removed classifier, or WeightsMismatchError in one line."""
    head = spec.classifier_prefix
    state = {k: v for k, v in state.items() if not (head and k.startswith(head))}
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    wrong = [f"{k} {tuple(state[k].shape)} vs {tuple(v.shape)}" for k, v in expected.items()
             if k in state and state[k].shape != v.shape]
    if missing or unexpected or wrong:
        parts = [f"{len(keys)} {what} ({', '.join(keys[:3])}{', ...' if len(keys) > 3 else ''})"
                 for what, keys in (("missing keys", missing), ("unexpected keys", unexpected),
                                    ("shape mismatches file vs model", wrong)) if keys]
        raise WeightsMismatchError(f"weights {source} do not fit {spec.id}: {'; '.join(parts)}")
    return state


def load_into(spec: EncoderSpec, module: torch.nn.Module, state: Mapping[str, torch.Tensor], source: str) -> None:
    state = fit_check(spec, module.state_dict(), state, source)
    module.load_state_dict(state, strict=True)


def seeded_init(factory, name: str, seed: int) -> torch.nn.Module:
    """Build with torch's global RNG seeded from the run seed, leaving the caller's RNG untouched."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seeding.rng(seed, "encoder-init", name).integers(2**63 - 1)))
        return factory()


def reset_seeded(module: torch.nn.Module, name: str, seed: int) -> None:
    """Re-initialise every submodule that can (plug-ins: their own init, seeded)."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seeding.rng(seed, "encoder-init", name).integers(2**63 - 1)))
        for sub in module.modules():
            if hasattr(sub, "reset_parameters"):
                sub.reset_parameters()


def state_sha256(state: Mapping[str, torch.Tensor]) -> str:
    """Content hash of a state dict: names, dtypes, shapes and bytes, in name order."""
    digest = hashlib.sha256()
    for key in sorted(state):
        tensor = state[key].detach().to("cpu").contiguous()
        digest.update(f"{key}|{tensor.dtype}|{tuple(tensor.shape)}|".encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy().data)
    return digest.hexdigest()


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
