"""Named, reproducible random streams: every draw comes from (seed, purpose...)."""
from __future__ import annotations

import hashlib

import numpy as np


def stable_hash(text: str) -> int:
    """A 32-bit hash of a string that is the same in every process (unlike hash())."""
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")


def rng(seed: int, *purpose: str | int) -> np.random.Generator:
    """Generator for `seed` and a purpose path, e.g. rng(7, "condition", "light-position")."""
    key = tuple(stable_hash(p) if isinstance(p, str) else int(p) for p in purpose)
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=key))


def episode_seed(base_seed: int, episode: int, purpose: str = "episode") -> int:
    """The reset seed of episode `episode` in a stream started at `base_seed`."""
    return int(rng(base_seed, purpose, episode).integers(0, 2**31 - 1))
