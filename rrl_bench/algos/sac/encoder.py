"""The RAD/CURL pixel encoder and FERM's contrastive warm-up.

ConvEncoder: 3x3 convolutions (the first with stride 2), then a head: a linear layer to a
small feature vector, LayerNorm and tanh (the RAD/CURL pixel encoder shape: 4 layers x
32 filters -> 50 features). Input is float in [0, 1], channels first, frames of the stack
(and cameras) concatenated along channels.

CURL warm-up: two random crops of one frame stack are a positive pair; the anchor goes
through the online encoder, the positive through the key (momentum) encoder, and a
bilinear similarity z_a^T W z_p over the batch is trained with cross-entropy so that
each anchor picks its own positive. The key encoder follows the online one by EMA.
"""
from __future__ import annotations

from typing import Callable

import torch
import torch.nn.functional as F
from torch import nn


class ConvEncoder(nn.Module):
    def __init__(self, in_channels: int, image_size: int, feature_dim: int = 50, n_filters: int = 32,
                 n_layers: int = 4):
        super().__init__()
        layers: list[nn.Module] = []
        for i in range(n_layers):
            layers += [nn.Conv2d(in_channels if i == 0 else n_filters, n_filters, 3, stride=2 if i == 0 else 1),
                       nn.ReLU()]
        self.convs = nn.Sequential(*layers, nn.Flatten())
        with torch.no_grad():
            self.flat_dim = self.convs(torch.zeros(1, in_channels, image_size, image_size)).shape[1]
        self.head = projection(self.flat_dim, feature_dim)
        self.in_channels, self.image_size, self.feature_dim = in_channels, image_size, feature_dim
        self.convs.apply(_orthogonal_init)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.convs(x))


def projection(in_dim: int, feature_dim: int) -> nn.Sequential:
    """Flattened conv features -> Linear -> LayerNorm -> tanh (the encoder's last stage; RAD's
    actor has its own copy of it on top of the shared convolutions)."""
    head = nn.Sequential(nn.Linear(in_dim, feature_dim), nn.LayerNorm(feature_dim), nn.Tanh())
    head.apply(_orthogonal_init)
    return head


def _orthogonal_init(m: nn.Module) -> None:
    # As RAD/SAC-AE: orthogonal linear layers; "delta-orthogonal" convs (only the centre tap
    # is set), so an untrained conv stack passes its input through roughly unchanged in scale.
    if isinstance(m, nn.Linear):
        nn.init.orthogonal_(m.weight)
        nn.init.zeros_(m.bias)
    elif isinstance(m, nn.Conv2d):
        nn.init.zeros_(m.weight)
        nn.init.zeros_(m.bias)
        centre = m.weight.shape[2] // 2
        nn.init.orthogonal_(m.weight.data[:, :, centre, centre], gain=nn.init.calculate_gain("relu"))


def center_crop(x: torch.Tensor, size: int) -> torch.Tensor:
    """(..., H, W) -> (..., size, size), the middle square (evaluation-time view of a random crop)."""
    h, w = x.shape[-2:]
    if h == size and w == size:
        return x
    if h < size or w < size:
        raise ValueError(f"cannot centre-crop {h}x{w} frames to {size} px")
    top, left = (h - size) // 2, (w - size) // 2
    return x[..., top:top + size, left:left + size]


@torch.no_grad()
def soft_update(source: nn.Module, target: nn.Module, tau: float) -> None:
    """target <- tau * source + (1 - tau) * target, parameters only."""
    for s, t in zip(source.parameters(), target.parameters()):
        t.data.lerp_(s.data, tau)


class CURLHead(nn.Module):
    """Bilinear similarity between anchor and key features."""

    def __init__(self, feature_dim: int):
        super().__init__()
        self.W = nn.Parameter(torch.rand(feature_dim, feature_dim))

    def logits(self, z_anchor: torch.Tensor, z_key: torch.Tensor) -> torch.Tensor:
        logits = z_anchor @ self.W @ z_key.T  # (B, B): row i scores anchor i against every key
        return logits - logits.max(dim=1, keepdim=True).values  # stability; softmax is unchanged


def contrastive_loss(encoder: nn.Module, key_encoder: nn.Module, head: CURLHead,
                     anchor: torch.Tensor, positive: torch.Tensor) -> torch.Tensor:
    z_a = encoder(anchor)
    with torch.no_grad():
        z_p = key_encoder(positive)
    logits = head.logits(z_a, z_p)
    return F.cross_entropy(logits, torch.arange(len(logits), device=logits.device))


def contrastive_warmup(encoder: nn.Module, key_encoder: nn.Module,
                       sample_pairs: Callable[[int], tuple[torch.Tensor, torch.Tensor]], steps: int,
                       batch_size: int, lr: float = 1e-3, key_tau: float = 0.05) -> list[float]:
    """Train `encoder` with the CURL objective for `steps` batches; returns the loss per step.

    sample_pairs(batch) gives (anchor, positive) float tensors in [0, 1]: two independent
    random crops of the same frame stacks. The key encoder moves towards the online
    encoder by EMA `key_tau` after every step (FERM uses the critic's target encoder).
    """
    head = CURLHead(encoder.feature_dim).to(next(encoder.parameters()).device)
    params = [p for p in encoder.parameters() if p.requires_grad] + list(head.parameters())
    opt = torch.optim.Adam(params, lr=lr)
    losses = []
    for _ in range(steps):
        anchor, positive = sample_pairs(batch_size)
        loss = contrastive_loss(encoder, key_encoder, head, anchor, positive)
        opt.zero_grad()
        loss.backward()
        opt.step()
        soft_update(encoder, key_encoder, key_tau)
        losses.append(float(loss.item()))
    return losses
