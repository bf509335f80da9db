"""Grad-CAM and guided backpropagation, both from Captum, as plain arrays.

grad_cam: Captum's LayerGradCam on one layer (channel weights = spatially averaged
gradients of the target, ReLU of the weighted channel sum), upsampled bilinearly to the
input size. guided_backprop: Captum's GuidedBackprop (ReLU backward passes only positive
gradients through positive activations), the input-sized gradient image.

Captum overrides the backward of `nn.ReLU` modules only. EfficientNet-Lite and MobileNetV2
use `nn.ReLU6`; `prepare_for_guided_backprop` swaps those for an `nn.ReLU` subclass that still
computes min(max(x, 0), 6), so the same guided rule applies to them (the forward is unchanged).
"""
from __future__ import annotations

import warnings

import numpy as np
import torch
import torch.nn.functional as F
from captum.attr import GuidedBackprop, LayerAttribution, LayerGradCam


class GuidedReLU6(torch.nn.ReLU):
    """ReLU6 that Captum's GuidedBackprop recognises as a ReLU (same output as nn.ReLU6)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu6(x, inplace=self.inplace)


def prepare_for_guided_backprop(module: torch.nn.Module) -> torch.nn.Module:
    """Replace every nn.ReLU6 in `module` (in place) by GuidedReLU6; returns `module`."""
    for parent in list(module.modules()):
        for name, child in list(parent.named_children()):
            if isinstance(child, torch.nn.ReLU6):
                setattr(parent, name, GuidedReLU6(inplace=child.inplace))
    return module


def grad_cam(forward, layer: torch.nn.Module, x: torch.Tensor, target) -> np.ndarray:
    """(N, H, W) float32, non-negative: Grad-CAM of `target` at `layer`, at the input's resolution."""
    cam = LayerGradCam(forward, layer).attribute(x.clone().requires_grad_(True), target=target, relu_attributions=True)
    cam = LayerAttribution.interpolate(cam, tuple(x.shape[-2:]), interpolate_mode="bilinear")
    return cam[:, 0].detach().float().cpu().numpy()


def guided_backprop(model: torch.nn.Module, x: torch.Tensor, target) -> np.ndarray:
    """(N, 3, H, W) float32: the guided-backpropagation gradient of `target` w.r.t. the input."""
    with warnings.catch_warnings():  # Captum announces its ReLU hooks on every call
        warnings.filterwarnings("ignore", message="Setting backward hooks on ReLU")
        grads = GuidedBackprop(model).attribute(x.clone().requires_grad_(True), target=target)
    return grads.detach().float().cpu().numpy()


def magnitude(grads: np.ndarray) -> np.ndarray:
    """(N, 3, H, W) gradients -> (N, H, W) saliency: absolute values summed over colour channels."""
    return np.abs(grads).sum(axis=1)
