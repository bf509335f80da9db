"""Frames -> network input, in batch on tensors: resize, centre crop, normalise.

The paper renders 256 px, resizes to 256 (a no-op) and centre-crops 224. For other
frame or input sizes the crop keeps the same fraction of the frame: the frame's short
side is resized to round(input_size / crop_fraction) and the centre input_size square
is kept (torchvision's ImageClassification(resize_size, crop_size) on float tensors).
"""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from rrl_bench.encoders.errors import EncoderError


class FrameError(EncoderError):
    pass


def resize_size(input_size: int, crop_fraction: float) -> int:
    return int(round(input_size / crop_fraction))


def as_frame_batch(frames) -> torch.Tensor:
    """uint8 frames (..., H, W, 3) as a tensor (N, H, W, 3), no copy where possible."""
    if isinstance(frames, np.ndarray):
        if frames.dtype != np.uint8:
            raise FrameError(f"frames must be uint8 (..., H, W, 3), got dtype {frames.dtype}")
        frames = torch.from_numpy(np.ascontiguousarray(frames))
    elif not isinstance(frames, torch.Tensor) or frames.dtype != torch.uint8:
        raise FrameError(f"frames must be a uint8 numpy array or tensor (..., H, W, 3), got {type(frames).__name__}")
    if frames.ndim < 3 or frames.shape[-1] != 3:
        raise FrameError(f"frames must have shape (..., H, W, 3), got {tuple(frames.shape)}")
    return frames.reshape(-1, *frames.shape[-3:])


def preprocess(frames: torch.Tensor, input_size: int, crop_fraction: float,
               mean: tuple[float, ...], std: tuple[float, ...]) -> torch.Tensor:
    """uint8 (N, H, W, 3) on any device -> float32 (N, 3, input_size, input_size), normalised."""
    x = frames.permute(0, 3, 1, 2).float()
    height, width = x.shape[-2:]
    short = resize_size(input_size, crop_fraction)
    if min(height, width) != short:
        # Same output size rule as torchvision's Resize(int): the short side becomes `short`.
        if height <= width:
            size = (short, int(short * width / height))
        else:
            size = (int(short * height / width), short)
        x = F.interpolate(x, size=size, mode="bilinear", align_corners=False, antialias=True)
        height, width = size
    top = int(round((height - input_size) / 2.0))  # torchvision's CenterCrop offsets
    left = int(round((width - input_size) / 2.0))
    x = x[:, :, top:top + input_size, left:left + input_size]
    # (x / 255 - mean) / std as one multiply-add per pixel.
    scale = torch.tensor([1.0 / (255.0 * s) for s in std], device=x.device).view(1, 3, 1, 1)
    shift = torch.tensor([-m / s for m, s in zip(mean, std)], device=x.device).view(1, 3, 1, 1)
    return torch.addcmul(shift, x, scale)
