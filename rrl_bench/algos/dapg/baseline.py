"""MLP value baseline (mjrl's MLPBaseline): (128, 128) ReLU, Adam with weight decay 1e-3.

Features are clip(obs, -10, 10) / 10 plus (t/1000)^1..4, so the value can use time in
the episode; it is fit on returns after each policy update.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from rrl_bench.algos.dapg.policy import mlp


class ValueBaseline(nn.Module):
    def __init__(self, obs_dim: int, hidden=(128, 128), lr: float = 1e-3, weight_decay: float = 1e-3,
                 batch_size: int = 64, epochs: int = 2, seed: int = 0):
        super().__init__()
        torch.manual_seed(seed + 1)
        self.net = mlp((obs_dim + 4, *hidden, 1), nn.ReLU)  # +4: the time features
        self.optim = torch.optim.Adam(self.net.parameters(), lr=lr, weight_decay=weight_decay)
        self.batch_size, self.epochs = batch_size, epochs

    @staticmethod
    def features(obs: np.ndarray) -> np.ndarray:
        t = np.arange(len(obs))[:, None] / 1000.0
        return np.concatenate([np.clip(obs, -10, 10) / 10.0, t, t ** 2, t ** 3, t ** 4], axis=1).astype(np.float32)

    @torch.no_grad()
    def predict(self, obs: np.ndarray) -> np.ndarray:
        return self.net(torch.as_tensor(self.features(obs))).squeeze(-1).numpy().astype(np.float64)

    def fit(self, paths_obs: list[np.ndarray], paths_returns: list[np.ndarray], rng: np.random.Generator) -> dict:
        x = torch.as_tensor(np.concatenate([self.features(o) for o in paths_obs]))
        y = torch.as_tensor(np.concatenate(paths_returns), dtype=torch.float32)
        with torch.no_grad():
            before = float(((self.net(x).squeeze(-1) - y) ** 2).mean())
        for _ in range(self.epochs):
            order = torch.as_tensor(rng.permutation(len(x)))
            for i in range(0, len(x), self.batch_size):
                idx = order[i:i + self.batch_size]
                loss = ((self.net(x[idx]).squeeze(-1) - y[idx]) ** 2).mean()
                self.optim.zero_grad()
                loss.backward()
                self.optim.step()
        with torch.no_grad():
            after = float(((self.net(x).squeeze(-1) - y) ** 2).mean())
        return {"vf_mse_before": before, "vf_mse_after": after}
