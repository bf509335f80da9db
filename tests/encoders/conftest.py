import numpy as np
import pytest

import rrl_bench  # noqa: F401  (MUJOCO_GL before mujoco)


@pytest.fixture
def frames():
    """A few small random uint8 frames (the backbones run at 32 px input here: 37 px frames)."""
    return np.random.default_rng(0).integers(0, 256, (2, 3, 37, 37, 3), dtype=np.uint8)


@pytest.fixture
def torch_home(tmp_path, monkeypatch):
    """An empty torchvision cache: TORCH_HOME=<tmp>, so checkpoints live in <tmp>/hub/checkpoints."""
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch"))
    return tmp_path / "torch"


@pytest.fixture
def no_download(monkeypatch):
    """Any attempt to fetch weights fails the test: our download function and torch.hub's (which torchvision's
    weights API calls for an absent file), down to its urlopen."""
    import torch

    from rrl_bench.encoders import weights

    def refuse(*args, **kwargs):
        raise AssertionError("a download was attempted")

    monkeypatch.setattr(weights, "download_imagenet", refuse)
    monkeypatch.setattr(torch.hub, "download_url_to_file", refuse)
    monkeypatch.setattr(torch.hub, "urlopen", refuse)
