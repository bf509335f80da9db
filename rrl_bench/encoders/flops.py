"""FLOPs per image with torch.utils.flop_counter.FlopCounterMode (convolutions and matmuls)."""
from __future__ import annotations

import torch
from torch.utils.flop_counter import FlopCounterMode


def count_flops(module: torch.nn.Module, batch: torch.Tensor) -> tuple[int, torch.Tensor]:
    """(FLOPs per image, output) of one forward of `batch` (meta tensors work and cost nothing)."""
    module = module.eval()
    with torch.no_grad(), FlopCounterMode(display=False) as counter:
        out = module(batch)
    return counter.get_total_flops() // batch.shape[0], out


def measure(spec) -> int:
    """FLOPs per image of `spec` at its input size, on the meta device."""
    with torch.device("meta"):
        module = spec.factory()
        batch = torch.zeros(1, 3, spec.input_size, spec.input_size)
    return count_flops(module, batch)[0]
