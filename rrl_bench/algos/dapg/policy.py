"""Gaussian MLP policy as in the code behind the paper (mjrl).

mean = out_shift + out_scale * MLP_tanh((obs - in_shift) / in_scale), with the last
layer scaled by 1e-2 at init (the policy starts near the demo action mean), and a
state-independent log-std clamped from below at min_log_std after every update.
"""
from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn


def mlp(dims: tuple[int, ...], activation: type[nn.Module]) -> nn.Sequential:
    """Linear layers through `dims` with `activation` between them (none after the last)."""
    layers: list[nn.Module] = []
    for i in range(len(dims) - 1):
        layers.append(nn.Linear(dims[i], dims[i + 1]))
        if i < len(dims) - 2:
            layers.append(activation())
    return nn.Sequential(*layers)


class GaussianMLP(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, hidden=(256, 256), init_log_std: float = 0.0,
                 min_log_std: float = -3.0, seed: int = 0):
        super().__init__()
        torch.manual_seed(seed)
        self.net = mlp((obs_dim, *hidden, act_dim), nn.Tanh)
        with torch.no_grad():
            self.net[-1].weight.mul_(1e-2)
            self.net[-1].bias.mul_(1e-2)
        self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std)))
        self.min_log_std = float(min_log_std)
        for name, n in (("in_shift", obs_dim), ("in_scale", obs_dim), ("out_shift", act_dim), ("out_scale", act_dim)):
            self.register_buffer(name, torch.zeros(n) if "shift" in name else torch.ones(n))
        self.obs_dim, self.act_dim = obs_dim, act_dim

    def set_transforms(self, obs: np.ndarray, act: np.ndarray, scale_floor: float = 0.0) -> None:
        """Input/output shift and scale from demonstration statistics. scale_floor > 0 bounds the
        input scale from below (the input_scale_floor option): 0 keeps mjrl's plain std."""
        self.in_shift.copy_(torch.as_tensor(obs.mean(0)))
        self.in_scale.copy_(torch.as_tensor(np.maximum(obs.std(0), scale_floor) if scale_floor > 0 else obs.std(0)))
        self.out_shift.copy_(torch.as_tensor(act.mean(0)))
        self.out_scale.copy_(torch.as_tensor(act.std(0)))

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        x = (obs - self.in_shift) / (self.in_scale + 1e-8)
        return self.net(x) * self.out_scale + self.out_shift

    forward = mean

    def log_prob(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        mu = self.mean(obs)
        z = (act - mu) / torch.exp(self.log_std)
        return -0.5 * (z ** 2).sum(-1) - self.log_std.sum() - 0.5 * self.act_dim * math.log(2 * math.pi)

    def kl_from(self, obs: torch.Tensor, old_mean: torch.Tensor, old_log_std: torch.Tensor) -> torch.Tensor:
        """Mean KL(old || self) over observations."""
        new_mean, new_log_std = self.mean(obs), self.log_std
        num = (old_mean - new_mean) ** 2 + torch.exp(2 * old_log_std) - torch.exp(2 * new_log_std)
        kl = num / (2 * torch.exp(2 * new_log_std) + 1e-8) + new_log_std - old_log_std
        return kl.sum(-1).mean()

    def clamp_log_std(self) -> None:
        with torch.no_grad():
            self.log_std.clamp_(min=self.min_log_std)

    @torch.no_grad()
    def act(self, obs: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """Batched actions; rng None gives the mean (evaluation), else mean + std * N(0, 1)."""
        mu = self.mean(torch.as_tensor(obs, dtype=torch.float32)).numpy()
        if rng is None:
            return mu
        return mu + np.exp(self.log_std.numpy()) * rng.standard_normal(mu.shape).astype(np.float32)

    # flat parameter views for the natural gradient
    def flat_params(self) -> torch.Tensor:
        return torch.cat([p.data.view(-1) for p in self.parameters()])

    def set_flat_params(self, flat: torch.Tensor) -> None:
        i = 0
        for p in self.parameters():
            n = p.numel()
            p.data.copy_(flat[i:i + n].view_as(p))
            i += n
