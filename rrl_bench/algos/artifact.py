"""Kept policies: one safetensors file per finished run, enough to act exactly as the trained agent.

    policy.safetensors   tensors (policy weights, observation normalisation, an encoder's weights
                         where none can be rebuilt from what is installed) + one JSON metadata
                         string under "rrl_bench" (family, the networks' shapes, the encoder's id
                         and weights hash, the resolved config, the run's spec and provenance)

Never a pickle: loading runs no code from the file. Nothing only training needs is kept (no
optimiser state, value function, critic, replay buffer or frames). Each family writes its own
part (`export`) and rebuilds from it (`from_artifact`); rrl_bench.run.policies dispatches.
"""
from __future__ import annotations

import json
from pathlib import Path

import torch

FORMAT = "rrl-bench-policy"
VERSION = 1
META_KEY = "rrl_bench"


class PolicyFileError(ValueError):
    """A policy file that is missing, unreadable or does not fit what it says it holds."""


def tensors_sha256(tensors: dict[str, torch.Tensor]) -> str:
    from rrl_bench.encoders.weights import state_sha256

    return state_sha256(tensors)


def write(path: Path | str, tensors: dict[str, torch.Tensor], meta: dict) -> Path:
    """Write atomically; the metadata carries the tensors' hash, so a flipped byte is caught on load."""
    from safetensors.torch import save_file

    from rrl_bench.util.files import atomic_path

    path = Path(path)
    tensors = {k: v.detach().to("cpu").contiguous() for k, v in tensors.items()}
    meta = {"format": FORMAT, "version": VERSION, **meta, "tensors_sha256": tensors_sha256(tensors)}
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata={META_KEY: json.dumps(meta, sort_keys=True)})
    return path


def read(path: Path | str) -> tuple[dict[str, torch.Tensor], dict]:
    """(tensors, metadata), or PolicyFileError in one line."""
    from safetensors import safe_open

    path = Path(path)
    if not path.is_file():
        raise PolicyFileError(f"policy file not found: {path}")
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = json.loads((f.metadata() or {})[META_KEY])
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except Exception as exc:  # safetensors raises its own error types, json and KeyError theirs
        raise PolicyFileError(f"{path}: not a readable policy file ({_first_line(exc)})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise PolicyFileError(f"{path}: not an rrl-bench policy file")
    if meta.get("version") != VERSION:
        raise PolicyFileError(f"{path}: policy file version {meta.get('version')}, this code reads {VERSION}")
    if tensors_sha256(tensors) != meta.get("tensors_sha256"):
        raise PolicyFileError(f"{path}: policy file is corrupt (its tensors do not match their recorded hash)")
    return tensors, meta


def prefixed(prefix: str, state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {f"{prefix}/{k}": v for k, v in state.items()}


def unprefixed(prefix: str, tensors: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    head = prefix + "/"
    return {k[len(head):]: v for k, v in tensors.items() if k.startswith(head)}


# -- frozen feature encoders ---------------------------------------------------------------------
# The VAE forward (posterior mean) reads only these; the decoder and log-variance head are training-only.
_VAE_FEATURE_PREFIXES = ("encoder.", "to_mu.")


def encoder_part(encoder) -> tuple[dict, dict[str, torch.Tensor]]:
    """(metadata, tensors) of a FrozenEncoder. ImageNet, random and file weights are rebuilt where
    the policy is loaded and checked against their hash; a task-trained VAE is shipped nowhere,
    so its feature weights travel in the file."""
    meta = {"name": encoder.name, "weights_id": dict(encoder.weights_id), "input_size": encoder.input_size,
            "precision": encoder.precision}
    tensors = {}
    if encoder.spec.source == "vae":
        state = {k: v for k, v in encoder.module.state_dict().items() if k.startswith(_VAE_FEATURE_PREFIXES)}
        tensors = prefixed("encoder", state)
        meta["embedded"] = True
    return meta, tensors


def rebuild_encoder(meta: dict, tensors: dict[str, torch.Tensor], device: str = "cpu"):
    from rrl_bench.encoders import EncoderError, build_encoder

    wid = meta["weights_id"]
    try:
        if meta.get("embedded"):
            # the architecture from the registry (seeded init, then overwritten), the weights from the file
            enc = build_encoder(meta["name"], weights="random", device=device, seed=0, precision=meta["precision"])
            state = unprefixed("encoder", tensors)
            missing, unexpected = enc.module.load_state_dict(state, strict=False)
            if unexpected or any(k.startswith(_VAE_FEATURE_PREFIXES) for k in missing):
                raise PolicyFileError(f"the policy file's {meta['name']} encoder weights do not fit the encoder")
            enc.weights_id = dict(wid)  # as trained: the hash is the full module's, decoder included
            return enc
        weights = {"imagenet": "imagenet", "plugin": "imagenet", "random": "random"}.get(wid["weights"])
        weights = weights or wid.get("source")  # a file: the same path must hold the same weights
        enc = build_encoder(meta["name"], weights=weights, device=device, seed=int(wid.get("seed", 0)),
                            precision=meta["precision"], input_size=meta["input_size"])
    except EncoderError as exc:
        raise PolicyFileError(f"cannot rebuild the policy's encoder {meta['name']}: {_first_line(exc)}") from None
    if enc.weights_id["sha256"] != wid["sha256"]:
        raise PolicyFileError(f"encoder {meta['name']} ({wid['weights']}) here has weights sha256 "
                              f"{enc.weights_id['sha256'][:12]}, the policy was trained on {wid['sha256'][:12]}")
    enc.weights_id = {**enc.weights_id, **wid}  # provenance as recorded (e.g. the VAE's cache entry)
    return enc


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
