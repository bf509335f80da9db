"""SAC-family hyperparameters per budget profile (paper: Table III and the FERM/RAD defaults).

`config_for(profile, task, kind)` picks the row; `kind` is what the networks see:
"pixels" (trained conv encoder: FERM, RAD, Fixed RAD Encoder), "features" (frozen
ImageNet encoder: SAC+RRL) or "state". Budgets are counted in TaskEnv steps, i.e. after
the task's action repeat; DMC papers count simulator steps (x action repeat), and the
curve carries both.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

from rrl_bench.tasks.spec import TaskSpec

KINDS = ("pixels", "features", "state")


@dataclass(frozen=True)
class SacConfig:
    total_steps: int  # env steps (after action repeat)
    buffer_size: int = 100_000
    learning_starts: int = 1000  # init_steps: uniform random actions, no updates
    batch_size: int = 128
    hidden: tuple[int, ...] = (1024, 1024)
    lr: float = 1e-3  # actor and critic (Adam beta1 0.9)
    alpha_lr: float = 1e-4
    alpha_beta: float = 0.5
    init_temperature: float = 0.1
    gamma: float = 0.99
    critic_tau: float = 0.01
    encoder_tau: float = 0.05
    actor_update_freq: int = 2
    target_update_freq: int = 2
    log_std_bounds: tuple[float, float] = (-10.0, 2.0)
    train_freq: int = 1  # env steps between update rounds
    gradient_steps: int = 1  # updates per round
    frame_stack: int = 3
    # pixel encoder (RAD/CURL): stored frame side, random-crop side, conv stack
    frame_size: int = 100
    crop_size: int = 84
    feature_dim: int = 50
    n_filters: int = 32
    n_layers: int = 4
    contrastive_steps: int = 1600  # FERM's CURL warm-up before SAC updates
    n_demos: int = 25
    checkpoint_every: int = 10_000  # env steps; checkpoints are taken at episode ends
    log_every: int = 1000  # env steps per learning-curve row (rows close at episode ends)

    def __post_init__(self):
        for f in ("total_steps", "buffer_size", "batch_size", "actor_update_freq", "target_update_freq",
                  "train_freq", "gradient_steps", "frame_stack", "checkpoint_every", "log_every"):
            if getattr(self, f) < 1:
                raise ValueError(f"SacConfig.{f} must be >= 1, got {getattr(self, f)}")
        for f in ("learning_starts", "contrastive_steps", "n_demos"):
            if getattr(self, f) < 0:
                raise ValueError(f"SacConfig.{f} must be >= 0, got {getattr(self, f)}")
        if not 0 < self.crop_size <= self.frame_size:
            raise ValueError(f"SacConfig: need 0 < crop_size <= frame_size, got {self.crop_size}, {self.frame_size}")
        for f in ("critic_tau", "encoder_tau"):
            if not 0 < getattr(self, f) <= 1:
                raise ValueError(f"SacConfig.{f} must be in (0, 1], got {getattr(self, f)}")

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


_SMOKE = dict(buffer_size=2_000, learning_starts=40, batch_size=16, hidden=(32, 32), frame_size=36, crop_size=32,
              feature_dim=16, n_filters=8, n_layers=2, contrastive_steps=10, n_demos=2, checkpoint_every=100,
              log_every=40)
# quick: what fits a shared 2-core CPU. A 84 px conv update at batch 128 costs ~2 s there, so
# pixel runs use 48 px crops, batch 64 and one update every 2 env steps (measured: README).
_QUICK_PIXELS = dict(learning_starts=200, batch_size=64, frame_size=56, crop_size=48, train_freq=2,
                     contrastive_steps=100, n_demos=10, checkpoint_every=500, log_every=200)

# (profile, kind) -> (env steps by task family, other settings); "dmc-sim": DMC in simulator steps
_TABLE: dict[tuple[str, str], tuple[dict[str, int], dict]] = {
    ("smoke", "pixels"): ({"*": 200}, _SMOKE),
    ("smoke", "features"): ({"*": 200}, _SMOKE),
    ("smoke", "state"): ({"*": 200}, _SMOKE),
    ("quick", "pixels"): ({"dmc": 2_000, "*": 1_000}, _QUICK_PIXELS),
    ("quick", "features"): ({"dmc": 2_000, "*": 1_000},
                            dict(learning_starts=200, batch_size=128, n_demos=10, checkpoint_every=500, log_every=200)),
    ("quick", "state"): ({"dmc": 5_000, "*": 10_000}, dict(checkpoint_every=2_500, log_every=500)),
    # cpu: the paper's 25 demos and CURL warm-up, the quick profile's small crops (README: Profiles).
    # Adroit gets 40k steps: ~2.5 h beside a second run on the slowest day measured on the 2-core
    # box (20k steps took 43-92 min there, 110-275 s per 1k steps) ([ferm]: at 20k, hammer
    # sampled no success in 19 of 20 rows);
    # the per-step maths (crop, batch, update ratio) is unchanged, so the first 20k steps are
    # the old runs' budget and the two curves compare directly.
    ("cpu", "pixels"): ({"dmc": 20_000, "adroit": 40_000, "*": 20_000},
                        {**_QUICK_PIXELS, "n_demos": 25, "contrastive_steps": 1600, "checkpoint_every": 2_000,
                         "log_every": 1_000}),
    ("cpu", "features"): ({"*": 20_000}, dict(learning_starts=1000, batch_size=128, checkpoint_every=2_000,
                                              log_every=1_000)),
    ("cpu", "state"): ({"dmc": 50_000, "*": 100_000}, dict(checkpoint_every=10_000, log_every=2_000)),
    # paper: DMC Table I at 500k simulator steps; Adroit/Sawyer at the 4M samples of the
    # paper's compute comparison (FERM's own budget was 40 hours per task and seed).
    ("paper", "pixels"): ({"dmc-sim": 500_000, "*": 4_000_000}, {}),
    ("paper", "features"): ({"dmc-sim": 500_000, "*": 4_000_000}, {}),
    ("paper", "state"): ({"dmc-sim": 500_000, "*": 4_000_000}, {}),
}


def config_for(profile: str, task: TaskSpec, kind: str, **overrides) -> SacConfig:
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if (profile, kind) not in _TABLE:
        known = sorted({p for p, _ in _TABLE})
        raise ValueError(f"no SAC settings for profile {profile!r}; known: {', '.join(known)}")
    steps, settings = _TABLE[(profile, kind)]
    if task.family == "dmc" and "dmc-sim" in steps:
        total = steps["dmc-sim"] // task.action_repeat
    else:
        total = steps.get(task.family, steps["*"])
    cfg = SacConfig(total_steps=total, **settings)
    return replace(cfg, **overrides) if overrides else cfg
