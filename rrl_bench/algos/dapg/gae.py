"""Returns and generalised advantage estimates per path (mjrl conventions)."""
from __future__ import annotations

import numpy as np


def discount_cumsum(x: np.ndarray, gamma: float) -> np.ndarray:
    out = np.zeros(len(x), dtype=np.float64)
    running = 0.0
    for t in range(len(x) - 1, -1, -1):
        running = x[t] + gamma * running
        out[t] = running
    return out


def gae(rewards: np.ndarray, values: np.ndarray, terminated: bool, gamma: float, lam: float) -> np.ndarray:
    """A_t = sum_k (gamma lam)^k delta_{t+k}; the path bootstraps with its last value unless it terminated."""
    bootstrap = 0.0 if terminated else values[-1]
    v_next = np.append(values[1:], bootstrap)
    deltas = rewards + gamma * v_next - values
    return discount_cumsum(deltas, gamma * lam)
