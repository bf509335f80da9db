import time

import pytest
import torch

from rrl_bench.encoders import (ENCODERS, EncoderError, WeightsMismatchError, WeightsMissingError, build_encoder,
                                check_weights_available)
from rrl_bench.encoders.backbones import headless
from rrl_bench.encoders.weights import imagenet_file, state_sha256

NAME = "shufflenet_v2_x1_0"  # the smallest backbone keeps the files small


def classifier_state(seed: int) -> dict:
    """A full torchvision state dict, classifier included, as torchvision ships it."""
    torch.manual_seed(seed)
    import torchvision

    return torchvision.models.get_model(NAME, weights=None).state_dict()


def test_imagenet_file_is_torchvisions_cache_path(torch_home):
    assert imagenet_file(ENCODERS[NAME]) == torch_home / "hub" / "checkpoints" / "shufflenetv2_x1-5666bf0f80.pth"


def test_missing_imagenet_weights_fail_fast_in_one_line(torch_home, no_download):
    start = time.perf_counter()
    for call in (lambda: check_weights_available(NAME, "imagenet"), lambda: build_encoder(NAME, "imagenet")):
        with pytest.raises(WeightsMissingError) as info:
            call()
        message = str(info.value)
        assert "\n" not in message
        assert "shufflenetv2_x1-5666bf0f80.pth" in message and str(torch_home / "hub" / "checkpoints") in message
    assert time.perf_counter() - start < 5


def test_imagenet_loads_the_cached_file_through_torchvision(torch_home, no_download):
    state = classifier_state(7)
    path = imagenet_file(ENCODERS[NAME])
    path.parent.mkdir(parents=True)
    torch.save(state, path)
    assert check_weights_available(NAME, "imagenet") == str(path)
    enc = build_encoder(NAME, "imagenet")
    headless_state = {k: v for k, v in state.items() if not k.startswith("fc.")}
    assert enc.weights_id["weights"] == "imagenet"
    assert enc.weights_id["sha256"] == state_sha256(headless_state)
    for key, value in headless_state.items():
        assert torch.equal(enc.module.state_dict()[key].cpu(), value), key


def test_path_weights_use_the_same_check_and_labels(tmp_path):
    model = headless(NAME)  # a headless state dict (no fc keys) is accepted too
    path = tmp_path / "mine.pt"
    torch.save(model.state_dict(), path)
    assert check_weights_available(NAME, str(path)) == str(path)
    enc = build_encoder(NAME, str(path))
    assert enc.weights_id == {"encoder": NAME, "weights": "file", "source": str(path),
                              "sha256": state_sha256(model.state_dict())}


def test_mismatched_state_dict_is_one_clear_line(tmp_path):
    path = tmp_path / "resnet18.pt"
    torch.save(headless("resnet18").state_dict(), path)
    for call in (lambda: check_weights_available(NAME, str(path)), lambda: build_encoder(NAME, str(path))):
        with pytest.raises(WeightsMismatchError) as info:
            call()
        message = str(info.value)
        assert "\n" not in message and str(path) in message and NAME in message
        assert "missing keys" in message and "unexpected keys" in message


def test_wrong_shapes_are_named(tmp_path):
    state = headless(NAME).state_dict()
    state["conv1.0.weight"] = torch.zeros(8, 3, 3, 3)
    path = tmp_path / "bad.pt"
    torch.save(state, path)
    with pytest.raises(WeightsMismatchError, match=r"conv1\.0\.weight \(8, 3, 3, 3\) vs \(24, 3, 3, 3\)"):
        build_encoder(NAME, str(path))


@pytest.mark.parametrize("content, match", [(None, "weights file not found"), (b"not torch", "cannot read"),
                                            ({"a": 1}, "not a state dict")])
def test_unreadable_files(tmp_path, content, match):
    path = tmp_path / "w.pt"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        torch.save(content, path)
    with pytest.raises(EncoderError, match=match) as info:
        check_weights_available(NAME, str(path))
    assert "\n" not in str(info.value)
