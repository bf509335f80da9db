import numpy as np
import pytest

import rrl_bench  # noqa: F401  (MUJOCO_GL before mujoco)

# torch_home and no_download live in tests/conftest.py: tests/bench/test_encoders.py uses them too.


@pytest.fixture
def frames():
    """A few small random uint8 frames (the backbones run at 32 px input here: 37 px frames)."""
    return np.random.default_rng(0).integers(0, 256, (2, 3, 37, 37, 3), dtype=np.uint8)
