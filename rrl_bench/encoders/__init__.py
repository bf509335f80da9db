"""Frozen visual encoders: ImageNet backbones, RRL(VAE), plug-ins; the batched pixels-to-features path.

    from rrl_bench.encoders import build_encoder, check_weights_available
    check_weights_available("resnet34", "imagenet")          # fails fast, one line, before any work
    enc = build_encoder("resnet34", weights="imagenet", device="cpu", seed=0)
    feats = enc.encode(frames)        # uint8 (..., H, W, 3) -> float32 (..., 512)
    enc.weights_id                    # {"encoder", "weights": imagenet|random|file|plugin, "sha256", ...}
"""
from rrl_bench.encoders.errors import (EncoderError, PluginError, UnknownEncoderError, WeightsMismatchError,
                                       WeightsMissingError)
from rrl_bench.encoders.frozen import FrozenEncoder, build_encoder, check_weights_available, shared_encoder
from rrl_bench.encoders.plugins import ENTRY_POINT_GROUP
from rrl_bench.encoders.registry import DEFAULT_ENCODER, ENCODERS, describe_all
from rrl_bench.encoders.spec import EncoderSpec

__all__ = [
    "ENCODERS", "DEFAULT_ENCODER", "ENTRY_POINT_GROUP", "EncoderSpec", "FrozenEncoder", "build_encoder",
    "check_weights_available", "shared_encoder", "describe_all", "EncoderError", "UnknownEncoderError",
    "WeightsMissingError", "WeightsMismatchError", "PluginError",
]
