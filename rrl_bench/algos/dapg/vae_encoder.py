"""The RRL(VAE) encoder of a run: trained once per task (content-hash cache), then frozen."""
from __future__ import annotations

import json
from pathlib import Path

from rrl_bench.util import seeding
from rrl_bench.core.context import RunContext
from rrl_bench.encoders.vae import VAETrainConfig
from rrl_bench.core.profiles import Profile
from rrl_bench.core.store import RunStore
from rrl_bench.tasks.spec import TaskSpec

# The paper: 1M images, 10 epochs. Smaller profiles shrink the data set, not the recipe.
VAE_CONFIGS = {
    "smoke": VAETrainConfig(n_images=200, epochs=1),
    "quick": VAETrainConfig(n_images=4_000, epochs=3),
    "cpu": VAETrainConfig(n_images=20_000, epochs=5),
    "paper": VAETrainConfig(n_images=1_000_000, epochs=10),
}


def vae_entry(task: TaskSpec, profile: Profile, store: RunStore, progress: bool = False,
              demo_set: str = "default") -> Path:
    """The task's cached VAE in the store's VAE folder, trained first if absent; its expert
    quarter replays `demo_set` (the VAE's cache key hashes those actions)."""
    from rrl_bench.encoders.vae_cache import ensure_vae

    expert = None
    if task.family != "dmc":  # the recipe's expert quarter replays the task's demos with noise
        from rrl_bench.algos.dapg.config import config_for
        from rrl_bench.demos import get_demos
        from rrl_bench.demos.generate import DEMO_SEED

        n = config_for(profile.name, task.id, pixels=True).n_demos
        demos = get_demos(task.id, n, seed=DEMO_SEED, cache_dir=store.demos_dir, source=demo_set)
        # a dataset episode has no reset seed (human door demos): its actions replay from the
        # seed demo replay uses for it, which starts near, not at, the human's initial state
        expert = [(ep.seed if ep.seed is not None else seeding.episode_seed(0, i, "replay"), ep.actions)
                  for i, ep in enumerate(demos.episodes)]
    return ensure_vae(task.id, store.vae_dir, VAE_CONFIGS[profile.name], expert_episodes=expert,
                      shadow_size=profile.shadow_size, progress=progress)


def build_record(entry: Path, store_root: Path) -> dict:
    """A VAE's provenance: its cache entry relative to the store (the record stays true when the
    store moves) and what building it cost. One entry serves every run of its task and profile,
    so the cost report shows these seconds beside a run's own, not inside them."""
    meta = json.loads((entry / "meta.json").read_text())
    history = meta.get("history") or [{}]
    return {"entry": entry.resolve().relative_to(store_root.resolve()).as_posix(), "key": meta["key"],
            "n_images": meta["config"]["n_images"], "epochs": meta["config"]["epochs"],
            "collect_s": meta.get("collect_s"), "train_s": meta.get("train_s"),
            "recon_mse": history[-1].get("recon_mse"), "weights_sha256": meta.get("weights_sha256")}


def vae_for_run(ctx: RunContext):
    from rrl_bench.encoders import build_encoder

    entry = vae_entry(ctx.task, ctx.profile, ctx.store, demo_set=ctx.method.demo_set)
    encoder = build_encoder("vae", weights=entry, device=ctx.device)
    record = build_record(entry, ctx.store.root)
    encoder.weights_id.update(source=f"{record['entry']}/weights.pt", vae=record)
    return encoder
