"""RadSAC: stable-baselines3's SAC with the RAD/CURL update schedule (paper Table III).

What differs from SB3's SAC.train, and why:
- the critic updates every gradient step; actor and temperature every
  `actor_update_freq` steps, targets every `target_update_freq` steps (Table III: 2, 2);
- the target critic's Q heads move with `tau` (critic_tau 0.01) but its encoder with
  `encoder_tau` (0.05), as RAD/CURL;
- the temperature has its own Adam (lr 1e-4, beta1 0.5) and starts at 0.1;
- FERM's contrastive warm-up runs once, on the buffer as it is when updates begin
  (demos + the random initial steps), before the first SAC update;
- `update_every` env steps between update rounds (smaller budgets);
- seconds spent in updates are counted for the learning curve, and FLOPs
  (torch.utils.flop_counter: convolutions and matmuls, forward and backward) are
  counted on the real update code: the whole CURL warm-up, and the first update round
  of each kind (with and without the actor step), which every later round repeats.
Rollouts, the replay interface, entropy target (-|A|), save and load are SB3's.
"""
from __future__ import annotations

import contextlib
import functools
import time

import numpy as np
import torch
import torch.nn.functional as F
from stable_baselines3 import SAC
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import polyak_update
from torch.utils.flop_counter import FlopCounterMode

from rrl_bench.algos.sac.encoder import contrastive_warmup, soft_update


class RadSAC(SAC):
    def __init__(self, *args, actor_update_freq: int = 2, target_update_freq: int = 2, encoder_tau: float = 0.05,
                 alpha_lr: float = 1e-4, alpha_beta: float = 0.5, contrastive_steps: int = 0, update_every: int = 1,
                 **kwargs):
        self.actor_update_freq, self.target_update_freq = int(actor_update_freq), int(target_update_freq)
        self.encoder_tau, self.alpha_lr, self.alpha_beta = float(encoder_tau), float(alpha_lr), float(alpha_beta)
        self.contrastive_steps, self.contrastive_done = int(contrastive_steps), 0
        # Updates happen every `update_every` env steps; SB3 still calls train() after every
        # step, so episode ends always fall between calls (checkpoints are taken there).
        self.update_every = int(update_every)
        self.contrastive_losses: list[float] = []
        self.update_seconds = 0.0
        # FLOPs: of the CURL warm-up, and of one update round with the actor step (key True) and one without
        self.flops: dict = {"contrastive": None, "round_with_actor": None, "round_critic_only": None}
        super().__init__(*args, **kwargs)
        # Our callback writes the learning curve; SB3's default logger would make a /tmp/SB3-<date> folder per run.
        self.set_logger(Logger(None, []))

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.log_ent_coef is not None:
            self.ent_coef_optimizer = torch.optim.Adam([self.log_ent_coef], lr=self.alpha_lr,
                                                       betas=(self.alpha_beta, 0.999))

    def _create_aliases(self) -> None:
        super()._create_aliases()
        ex, ex_target = self.critic.features_extractor, self.critic_target.features_extractor
        # Target parameters split by which tau moves them; a frozen encoder never moves.
        trainable = any(p.requires_grad for p in ex.parameters())
        self._encoder_pairs = (list(ex.parameters()), list(ex_target.parameters())) if trainable else ([], [])
        shared = {id(p) for p in ex.parameters()}
        shared_t = {id(p) for p in ex_target.parameters()}
        self._head_pairs = ([p for p in self.critic.parameters() if id(p) not in shared],
                            [p for p in self.critic_target.parameters() if id(p) not in shared_t])

    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + ["_encoder_pairs", "_head_pairs"]

    # -- FERM's contrastive warm-up ----------------------------------------------------------
    def _contrastive_warmup(self) -> None:
        steps = self.contrastive_steps - self.contrastive_done
        encoder = self.policy.encoder
        if steps <= 0 or encoder is None:
            return
        key_encoder = self.critic_target.features_extractor.encoder
        with FlopCounterMode(display=False) as counter:
            self.contrastive_losses += contrastive_warmup(
                encoder, key_encoder, self.replay_buffer.sample_pairs, steps, self.batch_size,
                lr=self.learning_rate if isinstance(self.learning_rate, float) else 1e-3, key_tau=self.encoder_tau)
        self.flops["contrastive"] = (self.flops["contrastive"] or 0) + counter.get_total_flops()
        self.contrastive_done = self.contrastive_steps

    # -- SAC updates -----------------------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        if self.num_timesteps % self.update_every:
            return
        t0 = time.perf_counter()
        self._contrastive_warmup()
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        self._update_learning_rate(optimizers)
        critic_losses, actor_losses, ent_coefs = [], [], []
        for _ in range(gradient_steps):
            key = "round_with_actor" if self._n_updates % self.actor_update_freq == 0 else "round_critic_only"
            counting = self.flops.get(key) is None
            with FlopCounterMode(display=False) if counting else contextlib.nullcontext() as counter:
                self._update(batch_size, critic_losses, actor_losses, ent_coefs)
            if counting:
                self.flops[key] = counter.get_total_flops()
        self.update_seconds += time.perf_counter() - t0
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
        self.logger.record("train/ent_coef", float(np.mean(ent_coefs)))
        if actor_losses:
            self.logger.record("train/actor_loss", float(np.mean(actor_losses)))

    def update_flops(self) -> float | None:
        """FLOPs of all updates so far (CURL warm-up included), from the counted rounds."""
        with_actor, critic_only = self.flops.get("round_with_actor"), self.flops.get("round_critic_only")
        n_actor = -(-self._n_updates // self.actor_update_freq)  # rounds at multiples of actor_update_freq
        n_critic = self._n_updates - n_actor
        if (self._n_updates and (with_actor is None or (n_critic and critic_only is None))) or (
                self.contrastive_done and self.flops.get("contrastive") is None):
            return None  # a run resumed from a checkpoint taken before the counts existed
        return float((self.flops.get("contrastive") or 0) + n_actor * (with_actor or 0) + n_critic * (critic_only or 0))

    def _update(self, batch_size: int, critic_losses: list, actor_losses: list, ent_coefs: list) -> None:
        """One gradient step: the critic; the actor and temperature every actor_update_freq; targets."""
        data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
        ent_coef = torch.exp(self.log_ent_coef.detach()) if self.log_ent_coef is not None else self.ent_coef_tensor
        with torch.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(data.next_observations)
            next_q = _min(self.critic_target(data.next_observations, next_actions))
            next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
            target_q = data.rewards + (1 - data.dones) * self.gamma * next_q
        current_q = self.critic(data.observations, data.actions)
        critic_loss = 0.5 * sum(F.mse_loss(q, target_q) for q in current_q)
        self.critic.optimizer.zero_grad()
        critic_loss.backward()
        self.critic.optimizer.step()
        critic_losses.append(critic_loss.item())

        step = self._n_updates
        if step % self.actor_update_freq == 0:
            # One gradient-free conv pass serves the actor's head and the critic's Q heads
            # (RAD detaches the encoder for both in the actor loss).
            f_q, f_pi = self.policy.actor_update_features(data.observations)
            actions_pi, log_prob = self.actor.action_dist.log_prob_from_params(*self.actor.dist_params(f_pi))
            log_prob = log_prob.reshape(-1, 1)
            q_in = torch.cat([f_q, actions_pi], dim=1)
            q_pi = _min([q(q_in) for q in self.critic.q_networks])
            actor_loss = (ent_coef * log_prob - q_pi).mean()
            self.actor.optimizer.zero_grad()
            actor_loss.backward()
            self.actor.optimizer.step()
            actor_losses.append(actor_loss.item())
            if self.ent_coef_optimizer is not None:
                ent_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                self.ent_coef_optimizer.zero_grad()
                ent_loss.backward()
                self.ent_coef_optimizer.step()
        if step % self.target_update_freq == 0:
            polyak_update(*self._head_pairs, self.tau)
            if self._encoder_pairs[0]:
                soft_update(self.critic.features_extractor, self.critic_target.features_extractor,
                            self.encoder_tau)
        ent_coefs.append(float(ent_coef.item()))
        self._n_updates += 1


def _min(qs) -> torch.Tensor:
    # Elementwise, not Tensor.min(dim): that reduction took ~20 ms per call with 2 threads on
    # a loaded 2-core machine (torch 2.14 CPU), against microseconds for this.
    return functools.reduce(torch.minimum, qs)
