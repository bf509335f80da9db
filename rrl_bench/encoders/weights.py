"""Where encoder weights come from, and checking that a state dict fits an architecture.

`imagenet`: for the torchvision backbones, torchvision's weights API and cache,
torch.hub.get_dir()/checkpoints/<file> (TORCH_HOME). A file that is absent is downloaded
only by `require_imagenet_file(spec, download=True)` (what `rrl-bench run` and `bench
encoders` do before any work, unless --offline or RRL_BENCH_OFFLINE=1); everything else
only reads the cache. `efficientnet_lite0`'s ImageNet weights come with an installed
package and are never downloaded (rrl_bench.encoders.efficientnet).
`random`: the architecture's own init, seeded. PATH: a torch state dict file.
An --encoder-weights value may also give encoders their own weights: `resnet34=random`
(that one random, the others imagenet), `random,efficientnet_lite0=imagenet`.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Mapping
from urllib.parse import urlparse

import torch

from rrl_bench.util import seeding
from rrl_bench.encoders.errors import EncoderError, WeightsMismatchError, WeightsMissingError
from rrl_bench.encoders.spec import EncoderSpec

KEYWORDS = ("imagenet", "random")


PLUGIN_PREFIX = "plugin:"  # a plug-in's own weights, by content hash: "plugin:<sha256 prefix>"


def weights_kind(weights: str | os.PathLike) -> str:
    """"imagenet", "random", "plugin" or "file"."""
    if str(weights).startswith(PLUGIN_PREFIX):
        return "plugin"
    return str(weights) if str(weights) in KEYWORDS else "file"


def check_choice(spec: EncoderSpec, weights: str | os.PathLike) -> None:
    kind = weights_kind(weights)
    if (kind == "file" and "PATH" not in spec.weight_choices) or (kind != "file" and kind not in spec.weight_choices):
        raise EncoderError(f"encoder {spec.id!r} does not take weights {str(weights)!r}; "
                           f"allowed: {', '.join(spec.weight_choices)}")


# -- per-encoder choices ------------------------------------------------------------------------
def parse_option(option: str | os.PathLike) -> tuple[str, dict[str, str]]:
    """(default, {encoder: weights}) from an --encoder-weights value; the default is imagenet unless a bare
    item names it. A value without '=' (or an existing file) is one choice for every encoder."""
    text = str(option)
    if "=" not in text or Path(text).expanduser().exists():
        return text, {}
    default, overrides = None, {}
    for item in (part.strip() for part in text.split(",")):
        name, sep, value = (s.strip() for s in item.partition("="))
        if not sep:
            if default is not None or not name:
                raise EncoderError(f"--encoder-weights {text!r}: at most one choice without an encoder name "
                                   f"(e.g. random,efficientnet_lite0=imagenet)")
            default = name
        elif not name or not value or name in overrides:
            raise EncoderError(f"--encoder-weights {text!r}: each ENCODER=WEIGHTS item needs an encoder id and a "
                               f"choice, once per encoder (e.g. resnet34=random)")
        else:
            overrides[name] = value
    return default or "imagenet", overrides


TASK_TRAINED = "task-trained"  # RRL(VAE): trained per task by the run store, whatever --encoder-weights says
TRAINED_ENCODERS = ("vae",)


def weights_for(option: str | os.PathLike, encoder: str) -> str:
    """The weights `encoder` gets from an --encoder-weights value."""
    default, overrides = parse_option(option)
    return overrides.get(encoder, default)


def weights_label(encoder: str | None, weights: str) -> str:
    """The weights a run's encoder had, for specs and reports: old RRL(VAE) records read the
    suite's `imagenet`, which never reached the VAE."""
    return TASK_TRAINED if encoder in TRAINED_ENCODERS else str(weights)


# -- imagenet ------------------------------------------------------------------------------
OFFLINE_ENV = "RRL_BENCH_OFFLINE"


def offline_from_env() -> bool:
    """RRL_BENCH_OFFLINE=1 (or true/yes) forbids downloads, like --offline."""
    return os.environ.get(OFFLINE_ENV, "").strip().lower() not in ("", "0", "false", "no")


def imagenet_url(spec: EncoderSpec) -> str:
    from rrl_bench.encoders.backbones import imagenet_weights

    return imagenet_weights(spec).url


def imagenet_file(spec: EncoderSpec) -> Path:
    """The file torchvision would download `spec`'s ImageNet weights to (for efficientnet_lite0: the package's)."""
    if spec.source == "timm":
        from rrl_bench.encoders import efficientnet

        return efficientnet.weights_file()
    return Path(torch.hub.get_dir()) / "checkpoints" / os.path.basename(urlparse(imagenet_url(spec)).path)


def download_imagenet(spec: EncoderSpec) -> None:
    """The one place that opens a connection: torchvision's weights API fills torch.hub's cache (progress bar on
    stderr, hash checked against the file name) and moves the file into place only when complete. torch.hub's
    'Downloading: URL to FILE' notice (stdout) is shown once the file is there, so a download that fails ends
    with the one-line error alone."""
    import contextlib
    import io
    import sys

    from rrl_bench.encoders.backbones import imagenet_weights

    notice = io.StringIO()
    with contextlib.redirect_stdout(notice):
        imagenet_weights(spec).get_state_dict(progress=True, check_hash=True, map_location="cpu", weights_only=True)
    sys.stdout.write(notice.getvalue())


def require_imagenet_file(spec: EncoderSpec, download: bool = False) -> Path:
    """The ImageNet weights file, downloaded first if `download` and absent; else one line saying what to do."""
    if spec.source == "timm":
        from rrl_bench.encoders import efficientnet

        return efficientnet.require_weights_file()
    path = imagenet_file(spec)
    if path.is_file():
        return path
    if download and not offline_from_env():
        try:
            download_imagenet(spec)
        except Exception as exc:  # no network, proxy, HTTP error, bad hash: all end the same way
            why = f"the download failed ({type(exc).__name__}: {_first_line(exc)})"
        else:
            if path.is_file():
                return path
            why = "the download did not leave it there"
    else:
        why = f"downloads are off (--offline or {OFFLINE_ENV}=1)"
    raise WeightsMissingError(
        f"ImageNet weights for {spec.id} not found: {path.name} is not in {path.parent} and {why}; "
        f"put {path.name} ({imagenet_url(spec)}) in {path.parent} (torch.hub.get_dir()/checkpoints; set TORCH_HOME "
        f"to move it), or run without it: encoder efficientnet_lite0 (ImageNet weights installed with the project, "
        f"method RRL(EfficientNet-Lite0)) or --encoder-weights {spec.id}=random (unofficial)")


def load_imagenet(spec: EncoderSpec) -> dict[str, torch.Tensor]:
    """The cached (or installed) file; torchvision's own loader reads it and never downloads it."""
    from rrl_bench.encoders.backbones import imagenet_weights

    if spec.source == "timm":
        from rrl_bench.encoders import efficientnet

        return efficientnet.load_imagenet()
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
