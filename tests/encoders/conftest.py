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
