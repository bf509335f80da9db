import pytest

from rrl_bench.encoders import ENCODERS, build_encoder
from rrl_bench.encoders.flops import measure


@pytest.mark.parametrize("name", list(ENCODERS))
def test_stored_flops_match_flop_counter(name):
    spec = ENCODERS[name]
    assert measure(spec) == spec.flops_per_image


def test_other_input_sizes_are_measured():
    enc = build_encoder("resnet18", weights="random", input_size=448)
    # Counted again at the new size (on meta tensors): convolutions scale with the pixel count.
    assert enc.flops_per_image == pytest.approx(ENCODERS["resnet18"].flops_per_image * 4, rel=0.01)
