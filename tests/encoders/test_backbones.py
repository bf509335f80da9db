import numpy as np
import pytest
import torch

from rrl_bench.encoders import EncoderError, build_encoder, describe_all
from rrl_bench.encoders.backbones import BACKBONES

DIMS = {"resnet18": 512, "resnet34": 512, "resnet50": 2048, "mobilenet_v2": 1280, "shufflenet_v2_x1_0": 1024}


def test_registry_lists_the_paper_backbones_and_vae():
    assert {n: s.feature_dim for n, s in BACKBONES.items()} == DIMS
    rows = {r["id"]: r for r in describe_all()}
    assert set(DIMS) | {"vae"} <= set(rows)
    assert all(r["description"] for r in rows.values())
    assert rows["resnet34"]["imagenet_weights"] == "ResNet34_Weights.IMAGENET1K_V1"


@pytest.mark.parametrize("name", list(DIMS))
def test_shapes_and_frozen(name, frames):
    enc = build_encoder(name, weights="random", seed=3, input_size=32)
    before = enc.weights_id["sha256"]
    out = enc.encode(frames)
    assert out.shape == (2, 3, DIMS[name]) and out.dtype == np.float32 and np.isfinite(out).all()
    assert enc.feature_dim == DIMS[name] and not enc.module.training
    assert not any(p.requires_grad for p in enc.module.parameters())
    enc.encode(frames)  # BatchNorm in eval mode: running statistics stay put
    from rrl_bench.encoders.weights import state_sha256

    assert state_sha256(enc.module.state_dict()) == before
    assert enc.weights_id == {"encoder": name, "weights": "random", "seed": 3, "sha256": before}


def test_batched_equals_one_at_a_time(frames):
    enc = build_encoder("resnet18", weights="random", input_size=32, max_batch=4)
    flat = frames.reshape(-1, *frames.shape[-3:])
    batched = enc.encode(flat)  # 6 frames in chunks of 4 and 2
    single = np.concatenate([enc.encode(f[None]) for f in flat])
    np.testing.assert_allclose(batched, single, rtol=1e-4, atol=1e-4)


def test_random_init_is_seeded_and_leaves_global_rng_alone():
    torch.manual_seed(123)
    expected_next = torch.rand(1)
    torch.manual_seed(123)
    a = build_encoder("shufflenet_v2_x1_0", weights="random", seed=0)
    assert torch.equal(torch.rand(1), expected_next)
    b = build_encoder("shufflenet_v2_x1_0", weights="random", seed=0)
    c = build_encoder("shufflenet_v2_x1_0", weights="random", seed=1)
    assert a.weights_id["sha256"] == b.weights_id["sha256"] != c.weights_id["sha256"]


@pytest.mark.parametrize("kwargs, match", [
    ({"name": "resnet35"}, "unknown encoder 'resnet35'"),
    ({"name": "resnet18", "precision": "fp8"}, "precision must be one of"),
    ({"name": "resnet18", "device": "cpu", "precision": "fp16"}, "fp16 needs a CUDA"),
    ({"name": "vae", "weights": "imagenet"}, "does not take weights 'imagenet'"),
])
def test_bad_arguments_fail_in_one_line(kwargs, match):
    kwargs.setdefault("weights", "random")
    with pytest.raises(EncoderError, match=match) as info:
        build_encoder(**kwargs)
    assert "\n" not in str(info.value)


def test_bad_frames_fail_in_one_line():
    enc = build_encoder("shufflenet_v2_x1_0", weights="random", input_size=32)
    for bad in (np.zeros((2, 37, 37, 3), np.float32), np.zeros((2, 37, 37), np.uint8)):
        with pytest.raises(EncoderError, match="frames must"):
            enc.encode(bad)


def test_bf16_on_cpu_gives_float32_features(frames):
    enc = build_encoder("resnet18", weights="random", input_size=32, precision="bf16")
    ref = build_encoder("resnet18", weights="random", input_size=32)
    out = enc.encode(frames)
    assert out.dtype == np.float32
    assert np.corrcoef(out.ravel(), ref.encode(frames).ravel())[0, 1] > 0.99
