"""ImageNet backbones from torchvision with the classifier removed (the RRL feature extractors)."""
from __future__ import annotations

import functools

import torch
import torchvision

from rrl_bench.encoders.spec import EncoderSpec

# name -> (attribute holding the classifier, weights enum member, feature dim, FLOPs at 224, params)
# IMAGENET1K_V1 throughout: the weights torchvision shipped when the paper was written
# (resnet50 and mobilenet_v2 have newer V2 weights; V1 keeps the comparison with the paper).
_BACKBONES = {
    "resnet18": ("fc", "ResNet18_Weights.IMAGENET1K_V1", 512, 3_627_122_688, 11_176_512),
    "resnet34": ("fc", "ResNet34_Weights.IMAGENET1K_V1", 512, 7_326_498_816, 21_284_672),
    "resnet50": ("fc", "ResNet50_Weights.IMAGENET1K_V1", 2048, 8_174_272_512, 23_508_032),
    "mobilenet_v2": ("classifier", "MobileNet_V2_Weights.IMAGENET1K_V1", 1280, 598_988_544, 2_223_872),
    "shufflenet_v2_x1_0": ("fc", "ShuffleNet_V2_X1_0_Weights.IMAGENET1K_V1", 1024, 287_767_984, 1_253_604),
}
_DESCRIPTIONS = {
    "resnet18": "ResNet-18, ImageNet, fc removed (RRL ablation)",
    "resnet34": "ResNet-34, ImageNet, fc removed (RRL's default encoder)",
    "resnet50": "ResNet-50, ImageNet, fc removed (RRL ablation)",
    "mobilenet_v2": "MobileNetV2, ImageNet, classifier removed (RRL(MobileNet))",
    "shufflenet_v2_x1_0": "ShuffleNetV2 x1.0, ImageNet, fc removed (RRL(ShuffleNet))",
}


def headless(name: str) -> torch.nn.Module:
    """torchvision's `name` with random init and its classifier replaced by the identity."""
    model = torchvision.models.get_model(name, weights=None)
    setattr(model, _BACKBONES[name][0], torch.nn.Identity())
    return model


def imagenet_weights(spec: EncoderSpec) -> torchvision.models.WeightsEnum:
    enum_name, member = spec.imagenet_weights.split(".")
    return getattr(torchvision.models, enum_name)[member]


BACKBONES: dict[str, EncoderSpec] = {
    name: EncoderSpec(
        id=name, description=_DESCRIPTIONS[name], feature_dim=dim, flops_per_image=flops, params=params,
        source="torchvision", factory=functools.partial(headless, name),
        imagenet_weights=weights, classifier_prefix=head + ".",
    )
    for name, (head, weights, dim, flops, params) in _BACKBONES.items()
}
