"""SB3 policy pieces for the RAD/CURL actor-critic layout.

- PixelExtractor: conv encoder on the stacked frames (centre-cropped when handed full
  frames, as at acting time; the buffer hands already random-cropped ones), with the
  vector keys (proprio) concatenated after the encoder -- FERM's hybrid input.
- RadActor: SB3's SAC actor, but it reads the critic's convolutions with gradients
  stopped (RAD/CURL: only the critic loss trains them) through a projection head of its
  own (Linear + LayerNorm + tanh, trained by the actor loss, as RAD/CURL's actor), and
  bounds log-std smoothly with tanh into [min, max] instead of clamping. Over a frozen
  encoder (Fixed RAD Encoder) it reads the frozen encoder's own output.
- RadPolicy: SB3's SACPolicy with that sharing: the critic owns the extractor and its
  optimizer trains it; the actor's optimizer leaves it alone; the target critic keeps
  its own copy. For state and frozen-feature inputs the extractor has no trainable
  parameters and this is plain SAC.
"""
from __future__ import annotations

import torch
from gymnasium import spaces
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.sac.policies import Actor, SACPolicy

from rrl_bench.algos.sac.encoder import ConvEncoder, center_crop, projection


class PixelExtractor(BaseFeaturesExtractor):
    def __init__(self, observation_space: spaces.Dict, crop_size: int, feature_dim: int = 50, n_filters: int = 32,
                 n_layers: int = 4, frozen: bool = False, pixel_key: str = "pixels"):
        channels = observation_space[pixel_key].shape[0]
        self.vector_keys = tuple(k for k in observation_space.spaces if k != pixel_key)
        extra = sum(int(observation_space[k].shape[0]) for k in self.vector_keys)
        super().__init__(observation_space, feature_dim + extra)
        self.pixel_key, self.crop_size, self.frozen = pixel_key, int(crop_size), bool(frozen)
        self.encoder = ConvEncoder(channels, self.crop_size, feature_dim, n_filters, n_layers)
        if frozen:  # Fixed RAD Encoder: weights are loaded once and never trained
            self.encoder.requires_grad_(False)

    def conv(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """Flattened conv features of the (centre-cropped) frames."""
        return self.encoder.convs(center_crop(obs[self.pixel_key], self.crop_size))

    def join(self, z: torch.Tensor, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        parts = [z] + [obs[k] for k in self.vector_keys]
        return torch.cat(parts, dim=1) if len(parts) > 1 else z

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.join(self.encoder.head(self.conv(obs)), obs)


class VectorExtractor(BaseFeaturesExtractor):
    """Concatenate vector keys (state, proprio, stacked frozen features) in a fixed order."""

    def __init__(self, observation_space: spaces.Dict):
        self.keys = tuple(observation_space.spaces)
        super().__init__(observation_space, sum(int(observation_space[k].shape[0]) for k in self.keys))

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return torch.cat([obs[k].float() for k in self.keys], dim=1)


class RadActor(Actor):
    def __init__(self, *args, log_std_bounds: tuple[float, float] = (-10.0, 2.0), **kwargs):
        super().__init__(*args, **kwargs)
        self.log_std_bounds = tuple(log_std_bounds)
        ex = self.features_extractor
        trainable = isinstance(ex, PixelExtractor) and not ex.frozen
        self.head = projection(ex.encoder.flat_dim, ex.encoder.feature_dim) if trainable else None

    def _get_constructor_parameters(self) -> dict:
        return {**super()._get_constructor_parameters(), "log_std_bounds": self.log_std_bounds}

    def actor_features(self, obs, conv: torch.Tensor | None = None) -> torch.Tensor:
        """The actor's input: its own head over the shared convolutions (gradient-stopped)."""
        if self.head is None:
            with torch.no_grad():
                return self.extract_features(obs, self.features_extractor)
        x = preprocess_obs(obs, self.observation_space, normalize_images=self.normalize_images)
        if conv is None:
            with torch.no_grad():  # the critic trains the shared convolutions, not the actor
                conv = self.features_extractor.conv(x)
        return self.features_extractor.join(self.head(conv), x)

    def get_action_dist_params(self, obs):
        return (*self.dist_params(self.actor_features(obs)), {})

    def dist_params(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        latent = self.latent_pi(features)
        lo, hi = self.log_std_bounds
        log_std = lo + 0.5 * (hi - lo) * (torch.tanh(self.log_std(latent)) + 1.0)
        return self.mu(latent), log_std


class RadPolicy(SACPolicy):
    def __init__(self, *args, log_std_bounds: tuple[float, float] = (-10.0, 2.0), **kwargs):
        self._log_std_bounds = tuple(log_std_bounds)
        if kwargs.get("use_sde"):
            raise ValueError("RadPolicy does not support gSDE")
        kwargs["share_features_extractor"] = False  # the critic computes encoder gradients
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict:
        return {**super()._get_constructor_parameters(), "log_std_bounds": self._log_std_bounds}

    def make_actor(self, features_extractor=None) -> RadActor:
        kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return RadActor(**kwargs, log_std_bounds=self._log_std_bounds).to(self.device)

    def _build(self, lr_schedule) -> None:
        self.critic = self.make_critic(features_extractor=None)
        self.actor = self.make_actor(features_extractor=self.critic.features_extractor)
        shared = {id(p) for p in self.critic.features_extractor.parameters()}
        self.actor.optimizer = self.optimizer_class(
            [p for p in self.actor.parameters() if id(p) not in shared], lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic.optimizer = self.optimizer_class(
            [p for p in self.critic.parameters() if p.requires_grad], lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic_target = self.make_critic(features_extractor=None)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.set_training_mode(False)

    def actor_update_features(self, obs) -> tuple[torch.Tensor, torch.Tensor]:
        """(critic features, actor features) of obs for the actor loss, gradient-free up to
        the actor's own head; one conv pass serves both."""
        critic = self.critic
        if self.actor.head is None:
            with torch.no_grad():
                f = critic.extract_features(obs, critic.features_extractor)
            return f, f
        ex = critic.features_extractor
        x = preprocess_obs(obs, critic.observation_space, normalize_images=critic.normalize_images)
        with torch.no_grad():
            conv = ex.conv(x)
            f_q = ex.join(ex.encoder.head(conv), x)
        return f_q, self.actor.actor_features(obs, conv=conv)

    @property
    def encoder(self):
        """The trained conv encoder (None for vector inputs)."""
        return getattr(self.critic.features_extractor, "encoder", None)
