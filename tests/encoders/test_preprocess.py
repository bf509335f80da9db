import numpy as np
import pytest
import torch
from torchvision.transforms import v2

from rrl_bench.encoders.preprocess import as_frame_batch, preprocess
from rrl_bench.encoders.spec import IMAGENET_MEAN, IMAGENET_STD, PAPER_CROP


def reference(frame: np.ndarray, input_size: int, resize: int, float_first: bool) -> torch.Tensor:
    """torchvision's own transforms, one image at a time (the paper's Resize -> CenterCrop -> Normalize)."""
    to_float = v2.ToDtype(torch.float32, scale=True)
    steps = [v2.Resize(resize, antialias=True), v2.CenterCrop(input_size)]
    steps = [to_float, *steps] if float_first else [*steps, to_float]
    return v2.Compose([*steps, v2.Normalize(IMAGENET_MEAN, IMAGENET_STD)])(torch.from_numpy(frame).permute(2, 0, 1))


@pytest.mark.parametrize("shape, input_size, resize", [
    ((256, 256), 224, 256),   # the paper: resize is a no-op, crop 224
    ((84, 84), 224, 256),     # small render: upsampled, same crop fraction
    ((120, 160), 112, 128),   # other input size and a non-square frame
])
def test_matches_torchvision_transforms(shape, input_size, resize):
    frames = np.random.default_rng(1).integers(0, 256, (3, *shape, 3), dtype=np.uint8)
    ours = preprocess(as_frame_batch(frames), input_size, PAPER_CROP, IMAGENET_MEAN, IMAGENET_STD)
    assert ours.shape == (3, 3, input_size, input_size) and ours.dtype == torch.float32
    exact = torch.stack([reference(f, input_size, resize, float_first=True) for f in frames])
    torch.testing.assert_close(ours, exact, atol=1e-4, rtol=1e-4)
    # torchvision's uint8 path resizes in fixed point and rounds: within one grey level of ours.
    rounded = torch.stack([reference(f, input_size, resize, float_first=False) for f in frames])
    assert (ours - rounded).abs().max() <= 1.01 / 255 / min(IMAGENET_STD)


def test_leading_dimensions_are_flattened():
    frames = np.zeros((2, 3, 8, 8, 3), np.uint8)
    assert tuple(as_frame_batch(frames).shape) == (6, 8, 8, 3)
