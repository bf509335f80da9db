import pytest

from .synth import make_suite


@pytest.fixture
def suite(tmp_path):
    """A synthetic quick-profile suite (official): results.json path."""
    return make_suite(tmp_path / "store")
