"""Behaviour cloning warm start: MSE on demo actions, then log-std from the demo action spread."""
from __future__ import annotations

import numpy as np
import torch

from rrl_bench.algos.dapg.policy import GaussianMLP


def behaviour_clone(policy: GaussianMLP, obs: np.ndarray, act: np.ndarray, epochs: int = 5, batch_size: int = 32,
                    lr: float = 1e-3, seed: int = 0, scale_floor: float = 0.0) -> dict:
    policy.set_transforms(obs, act, scale_floor)
    x = torch.as_tensor(obs, dtype=torch.float32)
    y = torch.as_tensor(act, dtype=torch.float32)
    params = [p for n, p in policy.named_parameters() if n != "log_std"]
    optim = torch.optim.Adam(params, lr=lr)
    rng = np.random.default_rng(seed)

    def mse() -> float:
        with torch.no_grad():
            return float(((policy.mean(x) - y) ** 2).mean())

    before = mse()
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(x)))
        for i in range(0, len(x), batch_size):
            idx = order[i:i + batch_size]
            loss = ((policy.mean(x[idx]) - y[idx]) ** 2).mean()
            optim.zero_grad()
            loss.backward()
            optim.step()
    with torch.no_grad():  # as mjrl: exploration noise starts at the demos' action spread
        policy.log_std.copy_(torch.log(policy.out_scale + 1e-12))
    policy.clamp_log_std()
    return {"bc_mse_before": before, "bc_mse_after": mse()}
