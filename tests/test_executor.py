import os

import pytest

from rrl_bench.executor import parse_workers


def test_workers_auto_is_one_per_core_at_most():
    n = parse_workers("auto")
    assert 1 <= n <= (os.cpu_count() or 1)
    assert parse_workers("3") == 3 and parse_workers(2) == 2


@pytest.mark.parametrize("bad", ["0", "-1", "two", ""])
def test_workers_rejects_what_is_not_a_positive_count(bad):
    with pytest.raises(ValueError, match="--workers"):
        parse_workers(bad)
