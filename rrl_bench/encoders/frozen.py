"""FrozenEncoder: uint8 frames in, float32 features out, one batched forward per call.

    enc = build_encoder("resnet34", weights="imagenet", device="cpu", seed=run_seed)
    feats = enc.encode(obs_pixels)   # (..., H, W, 3) uint8 -> (..., enc.feature_dim) float32

A sampler passes the frames of all envs and cameras of a step in one call; the encoder
is built once per worker process (`shared_encoder`) and never trained.
"""
from __future__ import annotations

import contextlib
import copy
import os
from functools import lru_cache

import numpy as np
import torch

from rrl_bench.encoders import weights as W
from rrl_bench.encoders.errors import EncoderError
from rrl_bench.encoders.plugins import call_factory, plugin_spec
from rrl_bench.encoders.preprocess import as_frame_batch, preprocess
from rrl_bench.encoders.registry import DEFAULT_ENCODER, ENCODERS, resolve
from rrl_bench.encoders.spec import EncoderSpec

PRECISIONS = {"fp32": None, "bf16": torch.bfloat16, "fp16": torch.float16}


class FrozenEncoder:
    def __init__(self, spec: EncoderSpec, module: torch.nn.Module, weights_id: dict, device: torch.device,
                 precision: str = "fp32", input_size: int | None = None, max_batch: int = 256,
                 channels_last: bool = True):
        self.spec, self.module, self.weights_id = spec, module, weights_id
        self.device, self.precision = device, precision
        self.input_size = int(input_size or spec.input_size)
        self.feature_dim = spec.feature_dim
        self.max_batch = int(max_batch)
        self.channels_last = channels_last

    @property
    def name(self) -> str:
        return self.spec.id

    @property
    def flops_per_image(self) -> int | None:
        """FLOPs per image at this encoder's input size (the registry's figure, or counted on meta tensors)."""
        if self.input_size == self.spec.input_size:
            return self.spec.flops_per_image
        from rrl_bench.encoders.flops import count_flops

        module = copy.deepcopy(self.module).to("meta")
        return count_flops(module, torch.zeros(1, 3, self.input_size, self.input_size, device="meta"))[0]

    def describe(self) -> dict:
        """Provenance record for results: which weights, on what, at which input size."""
        return {**self.weights_id, "feature_dim": self.feature_dim, "input_size": self.input_size,
                "device": str(self.device), "precision": self.precision}

    def _autocast(self):
        dtype = PRECISIONS[self.precision]
        if dtype is None:
            return contextlib.nullcontext()
        return torch.autocast(device_type=self.device.type, dtype=dtype)

    def encode(self, frames) -> np.ndarray:
        """uint8 (..., H, W, 3) -> float32 (..., feature_dim); chunks of max_batch bound the memory."""
        lead = tuple(frames.shape[:-3])
        batch = as_frame_batch(frames)
        out = np.empty((len(batch), self.feature_dim), np.float32)
        pin = self.device.type == "cuda"
        with torch.inference_mode(), self._autocast():
            for i in range(0, len(batch), self.max_batch):
                chunk = batch[i:i + self.max_batch]
                chunk = (chunk.pin_memory() if pin else chunk).to(self.device, non_blocking=pin)
                x = preprocess(chunk, self.input_size, self.spec.crop_fraction, self.spec.mean, self.spec.std)
                if self.channels_last:
                    x = x.contiguous(memory_format=torch.channels_last)
                out[i:i + len(chunk)] = self.module(x).flatten(1).float().cpu().numpy()
        return out.reshape(*lead, self.feature_dim)

    __call__ = encode


def build_encoder(name: str = DEFAULT_ENCODER, weights: str | os.PathLike = "imagenet", device: str = "cpu",
                  seed: int = 0, precision: str = "fp32", input_size: int | None = None,
                  max_batch: int = 256, channels_last: bool = True) -> FrozenEncoder:
    """A frozen encoder. weights: "imagenet" | "random" (seeded by `seed`) | path to a state dict
    (for "vae" also a cache entry directory from ensure_vae) | per-encoder choices ("resnet34=random").
    Never downloads: an absent ImageNet file is a one-line WeightsMissingError."""
    dev = _device(device, precision)
    weights = W.weights_for(weights, name)
    spec, factory = resolve(name)
    if spec is not None:
        W.check_choice(spec, weights)
        if input_size is not None and spec.source == "vae" and int(input_size) != spec.input_size:
            raise EncoderError(f"encoder 'vae' takes {spec.input_size} px input only, got input_size={input_size}")
        module, weights_id = _load_builtin(spec, weights, seed)
    else:
        module = call_factory(name, factory)  # the plug-in's own weights ("imagenet" stands for those)
        spec = plugin_spec(name, factory, module)
        module, weights_id = _load_plugin(spec, module, weights, seed)
    module = _freeze(module)
    weights_id["sha256"] = W.state_sha256(module.state_dict())
    expected = str(weights)[len(W.PLUGIN_PREFIX):] if W.weights_kind(weights) == "plugin" else None
    if expected is not None and not weights_id["sha256"].startswith(expected):
        raise EncoderError(f"encoder plug-in {name!r} now loads weights {weights_id['sha256'][:16]}, the run was "
                           f"defined with {expected}: its factory changed (a new run needs the new weights)")
    module = module.to(dev, memory_format=torch.channels_last if channels_last else torch.preserve_format)
    return FrozenEncoder(spec, module, weights_id, dev, precision, input_size, max_batch, channels_last)


def _load_builtin(spec: EncoderSpec, weights, seed: int) -> tuple[torch.nn.Module, dict]:
    kind = W.weights_kind(weights)
    module = W.seeded_init(spec.factory, spec.id, seed)
    weights_id = {"encoder": spec.id, "weights": kind}
    if kind == "imagenet":
        W.load_into(spec, module, W.load_imagenet(spec), f"ImageNet file {W.imagenet_file(spec)}")
        weights_id["source"] = spec.imagenet_weights
    elif kind == "file":
        path = W.resolve_file(weights)
        W.load_into(spec, module, W.load_file(path), f"file {path}")
        weights_id["source"] = str(path)
    else:
        weights_id["seed"] = int(seed)
    return module, weights_id


def _load_plugin(spec: EncoderSpec, module: torch.nn.Module, weights, seed: int) -> tuple[torch.nn.Module, dict]:
    kind = W.weights_kind(weights)
    weights_id = {"encoder": spec.id, "weights": "plugin" if kind in ("imagenet", "plugin") else kind}
    if kind == "random":
        W.reset_seeded(module, spec.id, seed)
        weights_id["seed"] = int(seed)
    elif kind == "file":
        path = W.resolve_file(weights)
        W.load_into(spec, module, W.load_file(path), f"file {path}")
        weights_id["source"] = str(path)
    return module, weights_id


def _freeze(module: torch.nn.Module) -> torch.nn.Module:
    module.eval()  # BatchNorm uses its running statistics and never updates them
    for p in module.parameters():
        p.requires_grad_(False)
    return module


def _device(device: str, precision: str) -> torch.device:
    if precision not in PRECISIONS:
        raise EncoderError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    dev = torch.device(device)
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise EncoderError(f"device {device!r} asked for but CUDA is not available here; use --device cpu")
    if dev.type not in ("cpu", "cuda"):
        raise EncoderError(f"device must be cpu or cuda, got {device!r}")
    if precision == "fp16" and dev.type != "cuda":
        raise EncoderError("precision fp16 needs a CUDA device; use fp32 or bf16 on the CPU")
    return dev


def check_weights_available(name: str = DEFAULT_ENCODER, weights: str | os.PathLike = "imagenet",
                            download: bool = False) -> str:
    """Pre-flight check (no weights are built): returns where the weights come from, or raises a one-line
    EncoderError (WeightsMissingError for an absent ImageNet file). download=True first fetches an absent
    torchvision file into torch.hub's cache, unless RRL_BENCH_OFFLINE=1."""
    weights = W.weights_for(weights, name)
    spec, factory = resolve(name)
    if spec is None:
        return f"plug-in {name}"
    W.check_choice(spec, weights)
    kind = W.weights_kind(weights)
    if kind == "imagenet":
        return str(W.require_imagenet_file(spec, download=download))
    if kind == "file":
        path = W.resolve_file(weights)
        with torch.device("meta"):
            expected = spec.factory().state_dict()
        W.fit_check(spec, expected, W.load_file(path, mmap=True), f"file {path}")
        return str(path)
    return "random"


_SHARED: dict[tuple, FrozenEncoder] = {}


def shared_encoder(name: str = DEFAULT_ENCODER, weights: str | os.PathLike = "imagenet", device: str = "cpu",
                   seed: int = 0, precision: str = "fp32", input_size: int | None = None) -> FrozenEncoder:
    """build_encoder, once per process for each argument set (samplers call this in every worker)."""
    key = (name, str(weights), device, int(seed), precision, input_size)
    if key not in _SHARED:
        _SHARED[key] = build_encoder(name, weights, device, seed, precision, input_size)
    return _SHARED[key]


@lru_cache(maxsize=None)
def plugin_weights_label(name: str) -> str:
    """`plugin:<sha256 prefix>` of a plug-in's own weights (built once per process; a built-in
    encoder is not a plug-in: ValueError)."""
    if name in ENCODERS:
        raise ValueError(f"{name!r} is a built-in encoder, not a plug-in")
    return W.PLUGIN_PREFIX + build_encoder(name, weights="imagenet").weights_id["sha256"][:16]
