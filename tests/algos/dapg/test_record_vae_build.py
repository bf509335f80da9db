"""scripts/record_vae_build.py gives an older RRL(VAE) run the VAE record a run writes today."""
from __future__ import annotations

import json

import pytest


def _fixture(tmp_path, loaded_sha="ab" * 32):
    built = tmp_path / "scratch" / "_vae" / "k123"
    built.mkdir(parents=True)
    meta = {"key": "k123", "config": {"n_images": 500, "epochs": 2}, "collect_s": 12.5, "train_s": 30.0,
            "history": [{"recon_mse": 0.01}, {"recon_mse": 0.004}], "weights_sha256": "ab" * 32}
    (built / "meta.json").write_text(json.dumps(meta))
    run = tmp_path / "reference" / "_store" / "run1"
    run.mkdir(parents=True)
    # the run loaded its VAE by an absolute path in the store that built it
    prov = {"encoder": "vae", "weights": "file", "source": str(built / "weights.pt"), "sha256": loaded_sha}
    (run / "provenance.json").write_text(json.dumps(prov))
    return run


def test_write_records_the_build_and_a_store_relative_source(tmp_path, load_script):
    run = _fixture(tmp_path)
    assert load_script("record_vae_build").main([str(run), "--vae-store", str(tmp_path / "scratch"), "--write"]) == 0
    prov = json.loads((run / "provenance.json").read_text())
    assert prov["source"] == "_vae/k123/weights.pt" and prov["sha256"] == "ab" * 32
    vae = prov["vae"]
    assert (vae["entry"], vae["n_images"], vae["epochs"], vae["collect_s"], vae["train_s"], vae["recon_mse"]) == \
        ("_vae/k123", 500, 2, 12.5, 30.0, 0.004)
    assert "record_vae_build" in vae["recorded"]


def test_an_entry_with_other_weights_is_refused_and_nothing_is_written(tmp_path, load_script):
    run = _fixture(tmp_path, loaded_sha="cd" * 32)
    before = (run / "provenance.json").read_text()
    with pytest.raises(SystemExit, match="holds weights abababababab, the run loaded cdcdcdcdcdcd"):
        load_script("record_vae_build").main([str(run), "--vae-store", str(tmp_path / "scratch"), "--write"])
    assert (run / "provenance.json").read_text() == before


def test_a_missing_entry_names_the_option_to_pass(tmp_path, load_script):
    run = _fixture(tmp_path)
    with pytest.raises(SystemExit, match="--vae-store"):
        load_script("record_vae_build").main([str(run), "--vae-store", str(tmp_path / "elsewhere")])
