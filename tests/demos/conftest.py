import pytest

from demo_helpers import synthetic_set as _synthetic_set


@pytest.fixture
def synthetic_set():
    return _synthetic_set()
