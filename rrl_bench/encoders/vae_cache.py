"""Train-once cache for RRL(VAE): one entry per content hash of everything that shapes the weights.

    entry = ensure_vae("adroit/door", cache_dir, VAETrainConfig(n_images=..., epochs=...),
                       expert_episodes=demos)          # trains only if the entry is missing
    enc = build_encoder("vae", weights=entry)        # frozen, like any other encoder

An entry is a directory <cache_dir>/<key>/ with weights.pt (the ConvVAE state dict),
meta.json (task, recipe, sizes, seed, expert source, losses, timings) and recon.png
(originals above reconstructions, like the paper's Figure 11). It is written to a
temporary directory and renamed into place, so a killed run leaves no half entry.
"""
from __future__ import annotations

import ast
import hashlib
import json
import os
import shutil
import time
from pathlib import Path

import torch

import rrl_bench
from rrl_bench.encoders import vae, vae_data
from rrl_bench.encoders.weights import state_sha256
from rrl_bench.util.locks import locked


TRAIN_THREADS = 1  # fixed, so one cache key means one set of weights (see _train_entry)

def code_version() -> str:
    """Hash of the code that collects the images and trains the VAE: each module's syntax tree
    without its import statements, so moving a module or renaming what it imports keeps the key."""
    digest = hashlib.sha256(rrl_bench.__version__.encode())
    for module in (vae, vae_data):
        tree = ast.parse(Path(module.__file__).read_text())
        tree.body = [node for node in tree.body if not isinstance(node, (ast.Import, ast.ImportFrom))]
        digest.update(ast.dump(tree).encode())
    return digest.hexdigest()[:16]


# Code versions that ran what code_version() hashes today. Keys of VAEs built under one of them
# still name today's VAE (store migration checks recorded keys against each). 6239d3d6b36ea2e0:
# the files' bytes as of 4e410d5 (before code_version ignored imports); the layer move (1b0acc0)
# changed only their import lines.
EQUIVALENT_CODE_VERSIONS = ("6239d3d6b36ea2e0",)


def cache_key(task_id: str, config: vae.VAETrainConfig, recipe: vae_data.Recipe,
              expert_episodes: vae_data.ExpertEpisodes | None, shadow_size: int | None,
              code: str | None = None) -> tuple[str, dict]:
    """(key, what it hashes); `code` replaces today's code_version() (to check an older key)."""
    identity = {
        "task": task_id, "config": config.as_dict(), "recipe": recipe.as_dict(),
        "expert_digest": vae_data.expert_digest(expert_episodes), "image_size": vae.IMAGE_SIZE,
        "latent_dim": vae.LATENT_DIM, "shadow_size": shadow_size, "code_version": code or code_version(),
    }
    text = json.dumps(identity, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20], identity


def ensure_vae(task_id: str, cache_dir: str | os.PathLike, config: vae.VAETrainConfig,
               expert_episodes: vae_data.ExpertEpisodes | None = None,
               recipe: vae_data.Recipe = vae_data.PAPER_RECIPE, device: str = "cpu",
               shadow_size: int | None = None, progress: bool = True) -> Path:
    """The cache entry for this task and settings, collecting images and training first if absent."""
    if shadow_size is None:  # key on the effective value, so a changed default is a new entry
        from rrl_bench.tasks.env import DEFAULT_SHADOW_SIZE

        shadow_size = DEFAULT_SHADOW_SIZE
    key, identity = cache_key(task_id, config, recipe, expert_episodes, shadow_size)
    entry = Path(cache_dir) / key
    with locked(entry):  # a second process training the same entry waits for the first, then reuses it
        if not ((entry / "weights.pt").is_file() and (entry / "meta.json").is_file()):
            _train_entry(entry, key, identity, task_id, config, recipe, expert_episodes, device, shadow_size,
                         progress)
    return entry


def _train_entry(entry: Path, key: str, identity: dict, task_id: str, config: vae.VAETrainConfig,
                 recipe: vae_data.Recipe, expert_episodes, device: str, shadow_size: int, progress: bool) -> None:
    tmp = entry.parent / f".tmp-{key}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()

    start = time.perf_counter()
    frames, data_meta = vae_data.collect_images(task_id, config.n_images, config.seed, expert_episodes, recipe,
                                                vae.IMAGE_SIZE, shadow_size, progress)
    collected = time.perf_counter()
    # One thread whoever builds it (the driver on all cores or a pool worker on one): CPU
    # reductions sum in a thread-dependent order, so the weights would depend on the build mode.
    threads = torch.get_num_threads()
    torch.set_num_threads(TRAIN_THREADS)
    try:
        model, history = vae.train(frames, config, device, progress)
    finally:
        torch.set_num_threads(threads)
    trained = time.perf_counter()
    state = {k: v.cpu() for k, v in model.state_dict().items()}
    torch.save(state, tmp / "weights.pt")
    vae.save_recon_grid(model, frames, tmp / "recon.png")
    meta = {
        "key": key, **identity, "data": data_meta, "history": history, "weights_sha256": state_sha256(state),
        "device": device, "train_threads": TRAIN_THREADS, "collect_s": round(collected - start, 3), "train_s": round(trained - collected, 3),
        "train_s_per_1k_images_per_epoch": round((trained - collected) / config.epochs / config.n_images * 1000, 3),
    }
    (tmp / "meta.json").write_text(json.dumps(meta, indent=2))
    shutil.rmtree(entry, ignore_errors=True)  # an incomplete entry left by hand; complete ones never reach here
    os.replace(tmp, entry)  # atomic: readers see no entry or a whole one
