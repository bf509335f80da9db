"""What the maps explain: a frozen encoder's ImageNet top-1 class (the paper's Figure 2).

The frozen encoders have their classifier removed; for the class target the head goes back
on: the ImageNet head with ImageNet weights, the file's head for a state-dict file (it must
have one), a seeded random head with random weights (labelled as such). The backbone is the
encoder module itself, so its weights are exactly the ones the encoder records.
"""
from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field

import torch
import torchvision

from rrl_bench.encoders import EncoderError, FrozenEncoder
from rrl_bench.encoders import weights as W

# Grad-CAM's layer, "the last conv block" of each backbone (module name in the encoder).
GRADCAM_LAYERS = {
    "resnet18": "layer4", "resnet34": "layer4", "resnet50": "layer4",  # the paper's layer 4
    "mobilenet_v2": "features", "shufflenet_v2_x1_0": "conv5",
    "efficientnet_lite0": "bn2",  # conv_head's BatchNorm + ReLU6: the 1280-channel map that is pooled
}
N_CLASSES = 1000


def gradcam_layer(encoder: FrozenEncoder) -> torch.nn.Module:
    if encoder.name not in GRADCAM_LAYERS:
        raise EncoderError(f"saliency supports the ImageNet backbones ({', '.join(GRADCAM_LAYERS)}), "
                           f"not encoder {encoder.name!r}")
    return encoder.module.get_submodule(GRADCAM_LAYERS[encoder.name])


def categories() -> list[str]:
    """ImageNet-1k class names in index order (torchvision's metadata; timm uses the same order)."""
    return list(torchvision.models.ResNet18_Weights.IMAGENET1K_V1.meta["categories"])


def _empty_head(encoder_id: str, prefix: str) -> torch.nn.Module:
    with torch.device("meta"):
        if encoder_id == "efficientnet_lite0":
            from rrl_bench.encoders import efficientnet

            head = efficientnet.classifier().classifier
        else:
            head = getattr(torchvision.models.get_model(encoder_id, weights=None), prefix.rstrip("."))
    return copy.deepcopy(head).to_empty(device="cpu")


def _head_state(encoder: FrozenEncoder, weights: str) -> dict[str, torch.Tensor]:
    spec, kind = encoder.spec, W.weights_kind(weights)
    if kind == "imagenet":
        state = W.load_imagenet(spec)
    else:
        state = W.load_file(W.resolve_file(weights))
    prefix = spec.classifier_prefix
    head = {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}
    if not head:
        raise EncoderError(f"weights {weights} have no classifier ({prefix}*): the ImageNet-class target needs one; "
                           f"use --weights imagenet or random, or give --run for the policy target")
    return head


@dataclass
class ImageNetClassifier:
    """encoder backbone + ImageNet head; `module(x)` gives (N, 1000) logits."""

    module: torch.nn.Module
    head_weights: dict
    names: list[str] = field(default_factory=categories, repr=False)

    def top1(self, x: torch.Tensor) -> list[int]:
        with torch.no_grad():
            return self.module(x).argmax(1).tolist()

    def describe(self) -> dict:
        return {"target": "ImageNet top-1 class of the encoder with its classifier head", **self.head_weights}


def imagenet_classifier(encoder: FrozenEncoder, weights: str | os.PathLike, seed: int = 0) -> ImageNetClassifier:
    weights = W.weights_for(weights, encoder.name)
    gradcam_layer(encoder)  # fail early for encoders without a supported layer
    head = _empty_head(encoder.name, encoder.spec.classifier_prefix)
    kind = W.weights_kind(weights)
    if kind == "random":
        W.reset_seeded(head, f"{encoder.name}-head", seed)
    else:
        state = _head_state(encoder, str(weights))
        try:
            head.load_state_dict(state, strict=True)
        except RuntimeError as exc:
            raise EncoderError(f"classifier in weights {weights} does not fit {encoder.name}: "
                               f"{str(exc).splitlines()[0]}") from None
    head.eval()
    for p in head.parameters():
        p.requires_grad_(False)
    module = torch.nn.Sequential()
    module.add_module("backbone", encoder.module)
    module.add_module("head", head.to(encoder.device))
    head_weights = {"head": kind, "head_sha256": W.state_sha256(head.state_dict())}
    return ImageNetClassifier(module, head_weights)
