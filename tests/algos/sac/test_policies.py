"""The RAD/CURL actor-critic layout on SB3's SACPolicy: who trains the encoder."""
from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces

from rrl_bench.algos.sac.encoder import center_crop
from rrl_bench.algos.sac.policies import PixelExtractor, RadPolicy

SPACE = spaces.Dict({"pixels": spaces.Box(0, 255, (9, 20, 20), np.uint8),
                     "proprio": spaces.Box(-np.inf, np.inf, (4,), np.float32)})
ACTIONS = spaces.Box(-1, 1, (2,), np.float32)


def _policy(frozen: bool = False) -> RadPolicy:
    torch.manual_seed(0)
    return RadPolicy(SPACE, ACTIONS, lambda _: 1e-3, net_arch=[16, 16], features_extractor_class=PixelExtractor,
                     features_extractor_kwargs={"crop_size": 16, "feature_dim": 8, "n_filters": 4, "n_layers": 2,
                                                "frozen": frozen})


def _obs(n: int = 5, size: int = 16) -> dict:
    rng = np.random.default_rng(0)
    return {"pixels": torch.from_numpy(rng.integers(0, 256, (n, 9, size, size), dtype=np.uint8)),
            "proprio": torch.from_numpy(rng.normal(size=(n, 4)).astype(np.float32))}


def _ids(params) -> set[int]:
    return {id(p) for p in params}


def test_critic_owns_the_encoder_actor_has_its_own_head():
    policy = _policy()
    critic_ex = policy.critic.features_extractor
    assert policy.actor.features_extractor is critic_ex  # shared convolutions
    assert policy.critic_target.features_extractor is not critic_ex  # the target keeps a copy
    actor_opt = _ids(p for g in policy.actor.optimizer.param_groups for p in g["params"])
    critic_opt = _ids(p for g in policy.critic.optimizer.param_groups for p in g["params"])
    assert _ids(critic_ex.parameters()) <= critic_opt and not _ids(critic_ex.parameters()) & actor_opt
    assert _ids(policy.actor.head.parameters()) <= actor_opt


def test_actor_loss_does_not_reach_the_convolutions_critic_loss_does():
    policy = _policy()
    obs = _obs()
    actions, log_prob = policy.actor.action_log_prob(obs)
    (log_prob.sum() + actions.sum()).backward()
    convs = list(policy.critic.features_extractor.encoder.convs.parameters())
    assert all(p.grad is None for p in convs)
    assert policy.actor.head[0].weight.grad is not None
    q1, q2 = policy.critic(obs, torch.zeros(5, 2))
    (q1.sum() + q2.sum()).backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in convs)


def test_frozen_encoder_is_not_optimised_and_feeds_the_actor_directly():
    policy = _policy(frozen=True)
    enc = policy.critic.features_extractor.encoder
    critic_opt = _ids(p for g in policy.critic.optimizer.param_groups for p in g["params"])
    assert not _ids(enc.parameters()) & critic_opt and policy.actor.head is None
    assert all(not p.requires_grad for p in enc.parameters())


def test_full_frames_are_centre_cropped_at_acting_time():
    policy = _policy()
    ex = policy.critic.features_extractor
    full = _obs(size=20)
    cropped = {"pixels": center_crop(full["pixels"], 16), "proprio": full["proprio"]}
    with torch.no_grad():
        a = ex({"pixels": full["pixels"].float() / 255, "proprio": full["proprio"]})
        b = ex({"pixels": cropped["pixels"].float() / 255, "proprio": cropped["proprio"]})
    assert torch.equal(a, b)
    actions, _ = policy.predict({k: v.numpy() for k, v in full.items()}, deterministic=True)
    assert actions.shape == (5, 2) and np.abs(actions).max() <= 1
