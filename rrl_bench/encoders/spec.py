"""EncoderSpec: the registry record of one frozen encoder (listed by `rrl-bench list encoders`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import torch

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
PAPER_CROP = 224 / 256  # the paper renders 256 px and centre-crops 224


@dataclass(frozen=True)
class EncoderSpec:
    id: str
    description: str
    feature_dim: int
    # FLOPs for one image at `input_size`, counted by torch.utils.flop_counter.FlopCounterMode
    # (convolutions and matmuls, 2 per multiply-add); tests recompute them.
    flops_per_image: int | None
    params: int | None
    source: str  # "torchvision" | "timm" (efficientnet_lite0, packaged weights) | "vae" | "plugin"
    # Builds the headless architecture with freshly initialised parameters (any device context).
    factory: Callable[[], torch.nn.Module] = field(repr=False, compare=False)
    input_size: int = 224  # network input after the centre crop
    frame_size: int = 256  # render size the recipe expects; other sizes are resized first
    crop_fraction: float = PAPER_CROP  # side of the centre crop / side of the resized frame
    mean: tuple[float, float, float] = IMAGENET_MEAN
    std: tuple[float, float, float] = IMAGENET_STD
    imagenet_weights: str | None = None  # torchvision weights enum member, e.g. "ResNet34_Weights.IMAGENET1K_V1",
    # or for source "timm" the package and file that carry them
    classifier_prefix: str | None = None  # state-dict keys of the removed head; accepted and ignored in files
    weight_choices: tuple[str, ...] = ("imagenet", "random", "PATH")

    def describe(self) -> dict:
        return {
            "id": self.id,
            "description": self.description,
            "source": self.source,
            "feature_dim": self.feature_dim,
            "input_size": self.input_size,
            "frame_size": self.frame_size,
            "gflops_per_image": None if self.flops_per_image is None else round(self.flops_per_image / 1e9, 3),
            "params_m": None if self.params is None else round(self.params / 1e6, 2),
            "imagenet_weights": self.imagenet_weights,
            "weights": list(self.weight_choices),
        }
