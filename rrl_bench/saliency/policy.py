"""A trained DAPG-family run as an attribution target: frames -> encoder -> policy mean action.

Loads what the DAPG trainer (rrl_bench/algos/dapg/trainer.py) leaves in a run directory:
spec.json (task, method, seed, profile, encoder weights) and train/final.pt, whose
"policy" entry is the GaussianMLP state dict. The encoder is rebuilt the way the trainer
builds it (build_feature_encoder: the method's encoder, the run's weights and seed, input
sized for the profile's frames), so the maps explain the network the policy was trained on.

The target is a scalar per frame: the L2 norm of the mean action ("norm"), or the magnitude
|a_k| of one action dimension (an index). Magnitudes, because Grad-CAM keeps only positive
evidence (its ReLU): for a signed a_k it would keep the evidence for a push towards +1 only,
whichever way the policy acts; |a_k| keeps the evidence for the action the policy takes. Proprioception and the features of the other cameras are held at
the frame's own values; only the attributed camera's image carries gradients.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.features import build_feature_encoder
from rrl_bench.encoders import FrozenEncoder
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.store import RunSpec

DAPG_FAMILY = ("dapg", "npg", "bc")


class RunError(ValueError):
    """A --run directory that is not a finished DAPG-family run on frozen ImageNet features."""


def _policy_from_state(state: dict[str, torch.Tensor]) -> GaussianMLP:
    """GaussianMLP with the layer sizes read off its own state dict."""
    linear = sorted((int(k.split(".")[1]), v.shape) for k, v in state.items()
                    if k.startswith("net.") and k.endswith(".weight"))
    dims = [linear[0][1][1]] + [shape[0] for _, shape in linear]
    policy = GaussianMLP(dims[0], dims[-1], tuple(dims[1:-1]))
    policy.load_state_dict(state, strict=True)
    return policy.eval()


@dataclass
class RunPolicy:
    run_dir: Path
    spec: RunSpec
    encoder: FrozenEncoder
    policy: GaussianMLP
    observations: tuple[str, ...]
    image_size: int
    shadow_size: int

    def describe(self) -> dict:
        return {"run_dir": str(self.run_dir), "run_id": self.spec.run_id, "task": self.spec.task,
                "method": self.spec.method, "seed": self.spec.seed, "profile": self.spec.profile,
                "encoder_weights": self.spec.encoder_weights, "checkpoint": "train/final.pt",
                "policy_obs_dim": self.policy.obs_dim, "policy_act_dim": self.policy.act_dim}

    def target(self, action: str | int, features: np.ndarray, proprio: np.ndarray, camera: int) -> "PolicyTarget":
        """The scalar target module for one camera of a batch of frames.

        features: (N, n_cams, D) of the frames (the attributed camera's slot is recomputed),
        proprio: (N, P)."""
        target = PolicyTarget(self, action, torch.as_tensor(features), torch.as_tensor(proprio), camera)
        return target.to(self.encoder.device)


class PolicyTarget(torch.nn.Module):
    """x (N, 3, h, w), the attributed camera's network input -> (N, 1) action target."""

    def __init__(self, run: RunPolicy, action: str | int, features: torch.Tensor, proprio: torch.Tensor, camera: int):
        super().__init__()
        self.encoder, self.policy = run.encoder.module, run.policy
        self.observations, self.action, self.camera = run.observations, action, camera
        self.register_buffer("features", features.float())
        self.register_buffer("proprio", proprio.float())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        live = self.encoder(x).flatten(1)
        feats = torch.cat([live[:, None] if c == self.camera else self.features[:, c:c + 1]
                           for c in range(self.features.shape[1])], dim=1)
        parts = [feats.flatten(1) if key == "features" else self.proprio for key in self.observations]
        mean = self.policy.mean(torch.cat(parts, dim=1))
        if self.action == "norm":
            return mean.norm(dim=1, keepdim=True)
        return mean[:, int(self.action)].abs()[:, None]


def load_run(run_dir: str | Path, device: str = "cpu") -> RunPolicy:
    run_dir = Path(run_dir)
    spec_path, final = run_dir / "spec.json", run_dir / "train" / "final.pt"
    if not spec_path.is_file():
        raise RunError(f"{run_dir} is not a run directory: no spec.json (give runs/_store/<run-id>)")
    try:
        spec = RunSpec(**json.loads(spec_path.read_text()))
    except (TypeError, json.JSONDecodeError) as exc:
        raise RunError(f"{spec_path} is not a run spec: {str(exc).splitlines()[0]}") from None
    method = get_method(spec.method)
    if method.algorithm not in DAPG_FAMILY or "features" not in method.observations or method.encoder == "vae":
        raise RunError(f"run {run_dir.name} ({spec.method}) is not a DAPG-family run on frozen ImageNet features; "
                       f"saliency's policy target supports RRL methods other than RRL(VAE)")
    if not final.is_file():
        raise RunError(f"run {run_dir.name} has no train/final.pt: it has not finished training")
    state = torch.load(final, map_location="cpu", weights_only=True)
    if not isinstance(state, dict) or "policy" not in state:
        raise RunError(f"{final} has no 'policy' state dict")
    policy = _policy_from_state(state["policy"])
    for p in policy.parameters():
        p.requires_grad_(False)
    profile = PROFILES[spec.profile]
    encoder = build_feature_encoder(method.encoder, spec.encoder_weights, profile.image_size, device, spec.seed)
    policy.to(encoder.device)
    return RunPolicy(run_dir, spec, encoder, policy, method.observations, profile.image_size, profile.shadow_size)
