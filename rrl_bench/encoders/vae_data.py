"""Images for RRL(VAE), collected with the paper's recipe.

A quarter each from: the expert's actions, expert + small Gaussian action noise,
expert + large noise, and uniform random actions. The expert is a list of
(reset seed, action sequence) pairs replayed open loop (e.g. from rrl_bench.demos).
Without one, every image comes from random actions and the metadata says so.
Every camera of the task's rig contributes a frame per step, reset frames included.
"""
from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass

import numpy as np
from tqdm.auto import tqdm

from rrl_bench.util import seeding
from rrl_bench.encoders.errors import EncoderError
from rrl_bench.util.progress import bar_disabled

STREAMS = ("expert", "expert+small-noise", "expert+large-noise", "random")
ExpertEpisodes = list[tuple[int, np.ndarray]]


@dataclass(frozen=True)
class Recipe:
    fractions: tuple[float, float, float, float] = (0.25, 0.25, 0.25, 0.25)  # in STREAMS order
    small_noise: float = 0.1  # action noise std, in units of the action half-range
    large_noise: float = 0.5

    def __post_init__(self):
        if len(self.fractions) != 4 or min(self.fractions) < 0 or abs(sum(self.fractions) - 1) > 1e-9:
            raise EncoderError(f"Recipe.fractions must be 4 non-negative numbers summing to 1, got {self.fractions}")

    def as_dict(self) -> dict:
        return asdict(self)


PAPER_RECIPE = Recipe()


def expert_digest(expert_episodes: ExpertEpisodes | None) -> str:
    """Content hash of the expert's episodes (part of the VAE cache key)."""
    if not expert_episodes:
        return "none"
    digest = hashlib.sha256()
    for seed, actions in expert_episodes:
        actions = np.ascontiguousarray(actions, dtype=np.float64)
        digest.update(f"{int(seed)}|{actions.shape}|".encode())
        digest.update(actions.tobytes())
    return digest.hexdigest()


def quotas(n_images: int, recipe: Recipe, have_expert: bool) -> dict[str, int]:
    if not have_expert:
        return {"random": n_images}
    counts = [int(n_images * f) for f in recipe.fractions]
    counts[-1] += n_images - sum(counts)  # rounding goes to the random stream
    return dict(zip(STREAMS, counts))


def collect_images(task_id: str, n_images: int, seed: int, expert_episodes: ExpertEpisodes | None = None,
                   recipe: Recipe = PAPER_RECIPE, image_size: int = 64, shadow_size: int | None = None,
                   progress: bool = True) -> tuple[np.ndarray, dict]:
    """uint8 frames (n_images, S, S, 3) and a record of where they came from."""
    import rrl_bench

    if expert_episodes is not None and len(expert_episodes) == 0:
        expert_episodes = None
    kwargs = {} if shadow_size is None else {"shadow_size": shadow_size}
    env = rrl_bench.make(task_id, image_size=image_size, **kwargs)
    low, high = env.action_space.low, env.action_space.high
    half = (high - low) / 2
    sigma = {"expert": 0.0, "expert+small-noise": recipe.small_noise, "expert+large-noise": recipe.large_noise}
    frames = np.empty((n_images, image_size, image_size, 3), np.uint8)
    filled, record = 0, {}
    bar = tqdm(total=n_images, desc=f"vae images {task_id}", unit="img", disable=bar_disabled(progress))
    try:
        for stream, quota in quotas(n_images, recipe, expert_episodes is not None).items():
            taken, episodes = 0, 0
            while taken < quota:
                noise_rng = seeding.rng(seed, "vae-data", stream, episodes)
                if stream == "random":
                    reset_seed, actions = seeding.episode_seed(seed, episodes, "vae-random"), None
                else:
                    reset_seed, actions = expert_episodes[episodes % len(expert_episodes)]
                steps = env.horizon if actions is None else min(len(actions), env.horizon)
                obs, _ = env.reset(seed=int(reset_seed))
                for t in range(steps + 1):
                    take = min(len(obs["pixels"]), quota - taken)
                    frames[filled:filled + take] = obs["pixels"][:take]
                    filled, taken = filled + take, taken + take
                    bar.update(take)
                    if taken >= quota or t == steps:
                        break
                    if actions is None:
                        action = noise_rng.uniform(low, high)
                    else:
                        noisy = np.asarray(actions[t], np.float64) + sigma[stream] * half * noise_rng.standard_normal(len(low))
                        action = np.clip(noisy, low, high)
                    obs, _, terminated, truncated, _ = env.step(action)
                    if terminated:
                        break
                episodes += 1
            record[stream] = {"images": taken, "episodes": episodes}
    finally:
        bar.close()
        env.close()
    meta = {
        "task": task_id, "n_images": n_images, "image_size": image_size, "seed": seed,
        "recipe": recipe.as_dict(), "streams": record,
        "expert": (f"{len(expert_episodes)} expert episodes replayed open loop" if expert_episodes
                   else "none: no expert given, all images from random actions"),
        "expert_digest": expert_digest(expert_episodes),
    }
    return frames, meta
