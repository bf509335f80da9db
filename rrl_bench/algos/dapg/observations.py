"""What a policy sees: state, or frozen features of every camera (+ proprioception).

The frames of all envs and cameras of one step go through the encoder in one call, and
only the features are kept.
"""
from __future__ import annotations

import time

import numpy as np

from rrl_bench.core.methods import MethodSpec


class ObservationPipeline:
    def __init__(self, method: MethodSpec, encoder=None):
        if ("features" in method.observations) != (encoder is not None):
            raise ValueError(f"method {method.id!r}: 'features' observations need an encoder and only they do")
        self.keys = method.observations
        self.encoder = encoder
        self.needs_pixels = encoder is not None
        self.encode_seconds = 0.0

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """obs: each key stacked over envs -> (n_envs, obs_dim) float32."""
        parts = []
        for key in self.keys:
            if key == "features":
                pixels = obs["pixels"]  # (n, cams, H, W, 3)
                t0 = time.perf_counter()
                feats = self.encoder.encode(pixels)  # one batched call: (n, cams, D)
                self.encode_seconds += time.perf_counter() - t0
                parts.append(feats.reshape(len(pixels), -1))
            else:
                parts.append(np.asarray(obs[key], dtype=np.float32).reshape(len(obs[key]), -1))
        return np.concatenate(parts, axis=1).astype(np.float32)

    def provenance(self) -> dict:
        if self.encoder is None:
            return {"encoder": None, "weights": None}
        return {**self.encoder.describe(), "flops_per_image": self.encoder.flops_per_image}
