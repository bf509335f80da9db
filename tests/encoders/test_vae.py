import json

import numpy as np
import pytest
import torch
from PIL import Image

from rrl_bench.encoders import EncoderError, build_encoder
from rrl_bench.encoders import vae, vae_cache, vae_data

TASK = "dmc/cartpole-swingup"  # the cheapest task to render


def blocks(n: int, seed: int = 0) -> np.ndarray:
    """Synthetic 64 px scenes: a coloured square on a plain background, at random places."""
    rng = np.random.default_rng(seed)
    frames = np.empty((n, 64, 64, 3), np.uint8)
    for i in range(n):
        frames[i] = rng.integers(0, 256, 3)
        x, y, s = rng.integers(0, 40), rng.integers(0, 40), rng.integers(10, 24)
        frames[i, y:y + s, x:x + s] = rng.integers(0, 256, 3)
    return frames


def test_vae_reconstruction_loss_falls(tmp_path):
    frames = blocks(200)
    config = vae.VAETrainConfig(n_images=len(frames), epochs=3, batch_size=32, seed=0)
    model, history = vae.train(frames, config, progress=False)
    assert [h["epoch"] for h in history] == [1, 2, 3]
    assert history[-1]["recon_sse"] < 0.7 * history[0]["recon_sse"]  # measured: 0.54
    with torch.no_grad():
        assert model(vae.to_input(frames[:4])).shape == (4, vae.LATENT_DIM)
    out = vae.reconstruct(model, frames[:3])
    assert out.shape == (3, 64, 64, 3) and out.dtype == np.uint8


def test_recipe_quotas_and_validation():
    assert vae_data.quotas(10, vae_data.PAPER_RECIPE, True) == {
        "expert": 2, "expert+small-noise": 2, "expert+large-noise": 2, "random": 4}
    assert vae_data.quotas(10, vae_data.PAPER_RECIPE, False) == {"random": 10}
    with pytest.raises(EncoderError, match="fractions"):
        vae_data.Recipe(fractions=(0.5, 0.5, 0.5, 0.0))
    with pytest.raises(EncoderError, match="epochs must be >= 1"):
        vae.VAETrainConfig(epochs=0)


def test_collection_is_seeded_and_records_missing_expert():
    a, meta = vae_data.collect_images(TASK, 6, seed=3, progress=False)
    b, _ = vae_data.collect_images(TASK, 6, seed=3, progress=False)
    assert a.shape == (6, 64, 64, 3) and np.array_equal(a, b)
    assert meta["expert"].startswith("none") and meta["streams"] == {"random": {"images": 6, "episodes": 1}}


def test_ensure_vae_trains_once_and_loads_as_frozen_encoder(tmp_path, monkeypatch):
    act_dim = 1  # cartpole
    expert = [(11, np.full((5, act_dim), 0.5)), (12, np.full((5, act_dim), -0.5))]
    config = vae.VAETrainConfig(n_images=24, epochs=1, batch_size=8, seed=0)
    entry = vae_cache.ensure_vae(TASK, tmp_path, config, expert_episodes=expert, progress=False)

    meta = json.loads((entry / "meta.json").read_text())
    assert meta["task"] == TASK and meta["key"] == entry.name
    assert {k: v["images"] for k, v in meta["data"]["streams"].items()} == {
        "expert": 6, "expert+small-noise": 6, "expert+large-noise": 6, "random": 6}
    assert meta["data"]["expert"] == "2 expert episodes replayed open loop"
    grid = Image.open(entry / "recon.png")
    assert grid.size == (8 * 64 + 9 * 2, 2 * 64 + 3 * 2)  # originals over reconstructions

    def no_retrain(*args, **kwargs):
        raise AssertionError("cache miss: trained again")

    monkeypatch.setattr(vae_data, "collect_images", no_retrain)
    assert vae_cache.ensure_vae(TASK, tmp_path, config, expert_episodes=expert) == entry
    other_key, _ = vae_cache.cache_key(TASK, config, vae_data.PAPER_RECIPE, None, meta["shadow_size"])
    assert other_key != entry.name  # no expert is a different dataset

    enc = build_encoder("vae", weights=entry)
    assert enc.weights_id["weights"] == "file" and enc.weights_id["sha256"] == meta["weights_sha256"]
    feats = enc.encode(np.zeros((3, 64, 64, 3), np.uint8))
    assert feats.shape == (3, 512) and feats.dtype == np.float32
    assert build_encoder("vae", weights=entry / "weights.pt").weights_id["sha256"] == meta["weights_sha256"]
