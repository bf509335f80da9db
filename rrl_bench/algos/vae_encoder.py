"""The RRL(VAE) encoder of a run: trained once per task (content-hash cache), then frozen."""
from __future__ import annotations

from rrl_bench.agent import RunContext
from rrl_bench.encoders.vae import VAETrainConfig

# The paper: 1M images, 10 epochs. Smaller profiles shrink the data set, not the recipe.
VAE_CONFIGS = {
    "smoke": VAETrainConfig(n_images=200, epochs=1),
    "quick": VAETrainConfig(n_images=4_000, epochs=3),
    "paper": VAETrainConfig(n_images=1_000_000, epochs=10),
}


def vae_for_run(ctx: RunContext):
    from rrl_bench.encoders import build_encoder
    from rrl_bench.encoders.vae_cache import ensure_vae

    expert = None
    if ctx.task.family != "dmc":  # the recipe's expert quarter replays the task's demos with noise
        from rrl_bench.algos.dapg import config_for, demo_cache_dir
        from rrl_bench.demos import get_demos

        n = config_for(ctx.profile.name, ctx.task.id, pixels=True).n_demos
        demos = get_demos(ctx.task.id, n, seed=0, cache_dir=demo_cache_dir(ctx))
        expert = [(ep.seed, ep.actions) for ep in demos.episodes]
    entry = ensure_vae(ctx.task.id, ctx.run_dir.parent.parent / "_vae", VAE_CONFIGS[ctx.profile.name],
                       expert_episodes=expert, shadow_size=ctx.profile.shadow_size, progress=False)
    return build_encoder("vae", weights=entry, device=ctx.device)
