"""A tiny frozen conv encoder and the RRL method that uses it: the shape of an rrl-bench plug-in.

Installed, `rrl-bench list encoders` shows `tiny_cnn` and `rrl-bench list methods` shows
`RRL(TinyCNN)`; a suite names the method in `methods` like a built-in one. Its weights are a
fixed-seed initialisation, so every install hashes to the same `plugin:<sha256>` label; a real
plug-in would load its pretrained weights here (docs/encoders.md).
"""
from __future__ import annotations

import torch
from torch import nn


def tiny_cnn() -> nn.Module:
    """(N, 3, 64, 64) ImageNet-normalised frames -> (N, 32) features."""
    with torch.random.fork_rng(devices=[]):  # the same weights in every process, the caller's RNG untouched
        torch.manual_seed(0)
        net = nn.Sequential(
            nn.Conv2d(3, 16, 5, stride=2), nn.ReLU(),
            nn.Conv2d(16, 32, 3, stride=2), nn.ReLU(),
            nn.AdaptiveAvgPool2d(1), nn.Flatten(),
        )
    net.input_size = 64  # rrl-bench resizes and centre-crops frames to this
    return net


# A method: a built-in base with this encoder (and any option the base takes, docs/evaluate-your-own.md).
RRL_TINY_CNN = {
    "base": "RRL(EfficientNet-Lite0)",
    "encoder": "tiny_cnn",
    "description": "RRL with the example package's tiny conv encoder (fixed-seed weights)",
}
