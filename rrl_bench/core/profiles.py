"""Budget profiles: how much compute a suite spends.

Each algorithm keeps its own hyperparameter table keyed by profile name (e.g.
rrl_bench.algos.dapg), so this module only holds what every run shares.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Profile:
    name: str
    description: str
    eval_episodes: int  # per condition, same fixed seeds for every method
    image_size: int  # rendered frame size (the encoder crops and resizes from here)
    horizon_cap: int | None  # cap on episode length (None: the task's horizon)
    official: bool  # smoke numbers never pass as results (leaderboard refuses them)
    shadow_size: int = 1024  # render quality for training and evaluation (0: shadows off)

    def horizon(self, task_horizon: int) -> int:
        return min(task_horizon, self.horizon_cap) if self.horizon_cap else task_horizon

    def describe(self) -> dict:
        return {"id": self.name, "description": self.description, "eval_episodes": self.eval_episodes,
                "image_size": self.image_size, "horizon_cap": self.horizon_cap, "official": self.official,
                "shadow_size": self.shadow_size}


PROFILES: dict[str, Profile] = {p.name: p for p in [
    Profile("smoke", "end-to-end plumbing check in minutes; numbers mean nothing", 2, 64, 20, False, 0),
    # quick renders without shadows: on a 2-core CPU that is 2-4x cheaper per frame (README: Render quality)
    Profile("quick", "small budget that fits a 2-core machine in about 90 minutes", 5, 128, None, True, 0),
    # cpu: sized so one run (task, method, seed) trains and evaluates in about 90 min on one
    # core of a 2-core machine, with learning visible; budgets and reasoning: README (Profiles)
    Profile("cpu", "one small machine: learning visible, a run in about 90 minutes on one core", 25, 128, None,
            True, 0),
    Profile("paper", "the paper's budgets (Table II), 75 evaluation episodes", 75, 256, None, True, 1024),
]}

EVAL_BASE_SEED = 1_000_003  # evaluation episodes draw their reset seeds from this stream, never from training seeds
