"""RRL(VAE): a convolutional VAE trained on task images, then frozen as a feature extractor.

Architecture (64x64 RGB in [0, 1], 512-d latent): five stride-2 4x4 convolutions
(32-64-128-256-512 channels, BatchNorm, LeakyReLU) down to 2x2, linear heads for the
posterior mean and log-variance; the decoder mirrors it with transposed convolutions
and a sigmoid. Features for the policy are the posterior mean (deterministic).

Objective per image: sum of squared pixel errors + kl_weight * KL(q(z|x) || N(0, I)).
With kl_weight = 0.02 this is the negative ELBO of a Gaussian decoder with pixel
std 0.1 (times 2 * 0.1^2): mostly reconstruction, as the paper's "reconstruction
objective", with enough KL to keep the latent smooth.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from rrl_bench.util import seeding
from rrl_bench.encoders.errors import EncoderError
from rrl_bench.util.progress import bar_disabled

IMAGE_SIZE = 64
LATENT_DIM = 512
_CHANNELS = (32, 64, 128, 256, 512)


def _down(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 4, 2, 1), nn.BatchNorm2d(c_out), nn.LeakyReLU(0.2))


def _up(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.ConvTranspose2d(c_in, c_out, 4, 2, 1), nn.BatchNorm2d(c_out), nn.LeakyReLU(0.2))


class ConvVAE(nn.Module):
    """forward(x) returns the features (posterior mean); `terms` gives the training loss parts."""

    def __init__(self, latent_dim: int = LATENT_DIM):
        super().__init__()
        chans = (3, *_CHANNELS)
        self.encoder = nn.Sequential(*[_down(a, b) for a, b in zip(chans, chans[1:])], nn.Flatten())
        flat = _CHANNELS[-1] * 2 * 2
        self.to_mu = nn.Linear(flat, latent_dim)
        self.to_logvar = nn.Linear(flat, latent_dim)
        self.from_z = nn.Linear(latent_dim, flat)
        rev = _CHANNELS[::-1]
        self.decoder = nn.Sequential(*[_up(a, b) for a, b in zip(rev, rev[1:])],
                                     nn.ConvTranspose2d(rev[-1], 3, 4, 2, 1), nn.Sigmoid())

    def posterior(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.encoder(x)
        return self.to_mu(h), self.to_logvar(h)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.from_z(z).view(-1, _CHANNELS[-1], 2, 2))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.posterior(x)[0]

    def terms(self, x: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(reconstruction SSE, KL), each averaged over the batch, with a reparameterised sample."""
        mu, logvar = self.posterior(x)
        eps = torch.randn(mu.shape, generator=generator, device=mu.device, dtype=mu.dtype)
        recon = self.decode(mu + eps * torch.exp(0.5 * logvar))
        sse = (recon - x).pow(2).flatten(1).sum(1).mean()
        kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp()).sum(1)).mean()
        return sse, kl


@dataclass(frozen=True)
class VAETrainConfig:
    """Training settings (the profile picks epochs and dataset size; the paper: 1M images, 10 epochs)."""

    n_images: int = 10_000
    epochs: int = 10
    batch_size: int = 64
    lr: float = 1e-3
    kl_weight: float = 0.02
    seed: int = 0

    def __post_init__(self):
        for name in ("n_images", "epochs", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise EncoderError(f"VAETrainConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.lr <= 0 or self.kl_weight < 0:
            raise EncoderError(f"VAETrainConfig needs lr > 0 and kl_weight >= 0, got lr={self.lr}, "
                               f"kl_weight={self.kl_weight}")

    def as_dict(self) -> dict:
        return asdict(self)


def to_input(frames: np.ndarray) -> torch.Tensor:
    """uint8 (N, 64, 64, 3) -> float (N, 3, 64, 64) in [0, 1], the encoder's preprocessing for 64 px frames."""
    from rrl_bench.encoders.preprocess import as_frame_batch, preprocess

    return preprocess(as_frame_batch(frames), IMAGE_SIZE, 1.0, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))


def train(frames: np.ndarray, config: VAETrainConfig, device: str = "cpu",
          progress: bool = True) -> tuple[ConvVAE, list[dict]]:
    """Fit a ConvVAE to uint8 frames; returns the model (eval mode) and per-epoch mean losses."""
    data = torch.from_numpy(np.ascontiguousarray(frames))  # uint8; converted batch by batch
    torch_seed = int(seeding.rng(config.seed, "vae", "torch").integers(2**63 - 1))
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(torch_seed)
        model = ConvVAE().to(device)
    optim = torch.optim.Adam(model.parameters(), lr=config.lr)
    gen = torch.Generator().manual_seed(torch_seed)  # shuffling
    noise = torch.Generator(device=device).manual_seed(torch_seed + 1)  # reparameterisation
    n = len(data)
    steps = (n + config.batch_size - 1) // config.batch_size
    history = []
    bar = tqdm(total=config.epochs * steps, desc="vae train", unit="batch", disable=bar_disabled(progress))
    model.train()
    for epoch in range(config.epochs):
        order = torch.randperm(n, generator=gen)
        sums = np.zeros(2)
        for i in range(steps):
            batch = to_input(data[order[i * config.batch_size:(i + 1) * config.batch_size]].to(device))
            sse, kl = model.terms(batch, noise)
            loss = sse + config.kl_weight * kl
            optim.zero_grad(set_to_none=True)
            loss.backward()
            optim.step()
            sums += np.array([sse.item(), kl.item()]) * len(batch)
            bar.update(1)
        history.append({"epoch": epoch + 1, "recon_sse": sums[0] / n, "kl": sums[1] / n,
                        "recon_mse": sums[0] / n / (3 * IMAGE_SIZE * IMAGE_SIZE)})
        bar.set_postfix(mse=f"{history[-1]['recon_mse']:.4f}")
    bar.close()
    return model.eval(), history


@torch.inference_mode()
def reconstruct(model: ConvVAE, frames: np.ndarray) -> np.ndarray:
    """uint8 frames -> uint8 reconstructions from the posterior mean."""
    device = next(model.parameters()).device
    x = to_input(frames).to(device)
    out = model.eval().decode(model(x))
    return (out.clamp(0, 1) * 255).round().to(torch.uint8).permute(0, 2, 3, 1).cpu().numpy()


def save_recon_grid(model: ConvVAE, frames: np.ndarray, path, columns: int = 8) -> None:
    """Originals above reconstructions, like the paper's Figure 11 (rows of `columns` images)."""
    from torchvision.utils import make_grid, save_image

    pick = np.linspace(0, len(frames) - 1, min(columns, len(frames))).astype(int)  # spread over all streams
    originals = frames[pick]
    rows = np.concatenate([originals, reconstruct(model, originals)])
    grid = make_grid(torch.from_numpy(rows).permute(0, 3, 1, 2), nrow=len(pick), padding=2, pad_value=255)
    save_image(grid.float() / 255.0, str(path))
