"""Frozen ImageNet (or VAE) features of rendered frames, shared by both algorithm families.

RRL (DAPG) and SAC+RRL build their frozen encoder the same way: one per process, sized
for the profile's frames.
"""
from __future__ import annotations


def encoder_input_size(image_size: int) -> int:
    """The paper renders 256 px and centre-crops 224; smaller profiles keep that ratio."""
    return int(round(image_size * 224 / 256))


def build_feature_encoder(name: str, weights: str, image_size: int, device: str = "cpu", seed: int = 0):
    """A frozen encoder sized for frames of `image_size` (one per worker; never per env)."""
    from rrl_bench.encoders import build_encoder

    return build_encoder(name, weights=weights, device=device, seed=seed, input_size=encoder_input_size(image_size))
