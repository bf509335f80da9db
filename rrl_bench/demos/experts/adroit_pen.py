"""Pen expert: MPPI over the dense pen reward, planning on a private copy of the simulator.

Every control step samples `samples` action sequences around the current plan (noise that
is smooth in time: knots every few steps, linearly interpolated, so the fingers get
sustained pushes rather than jitter), rolls each out for `horizon` env steps on a scratch
MjData that shares the env's model (the target orientation lives in the model, so the copy
sees it), and moves the plan to the exponentially reward-weighted mean. The pen task is only
100 steps, so this stays within ~10-20 s per episode on 2 cores. Rewards are upstream's pen
dense terms (pen has no palm-distance term, so the sign bug of the other tasks does not apply).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class PenConfig:
    samples: int = 24
    horizon: int = 12
    knot_every: int = 4  # noise knots (env steps apart), linearly interpolated
    sigma: float = 0.5  # noise std in normalised action units (0.3 rarely turned the pen far)
    temperature: float = 0.05  # as a fraction of the spread of sampled returns
    drop_height: float = 0.075


class PenExpert:
    def __init__(self, seed: int, config: PenConfig = PenConfig()):
        self.seed, self.cfg = int(seed), config

    def reset(self, env) -> None:
        m, cfg = env.sim.model, self.cfg
        self.model = m
        self.upstream = env.sim.env
        self.scratch = mujoco.MjData(m)
        self.frame_skip = self.upstream.frame_skip
        self.act_mean = np.asarray(self.upstream.act_mean)
        self.act_rng = np.asarray(self.upstream.act_rng)
        self.rng = np.random.default_rng(self.seed)  # re-made here: reset gives a fresh, equal stream
        self.plan = np.zeros((cfg.horizon, m.nu))
        self.obj = m.body("Object").id
        self.sites = [m.site(n).id for n in ("object_top", "object_bottom", "target_top", "target_bottom")]
        self.goal = m.site("eps_ball").id
        knots = np.arange(0, cfg.horizon + cfg.knot_every, cfg.knot_every)
        self._interp = np.stack([np.interp(np.arange(cfg.horizon), knots, np.eye(len(knots))[k])
                                 for k in range(len(knots))], axis=1)  # (horizon, knots)

    def _reward(self, d) -> float:
        ot, ob, tt, tb = (d.site_xpos[i] for i in self.sites)
        dist = float(np.linalg.norm(d.xpos[self.obj] - d.site_xpos[self.goal]))
        sim = float((ot - ob) @ (tt - tb) / (np.linalg.norm(ot - ob) * np.linalg.norm(tt - tb)))
        r = -dist + sim
        if dist < 0.075 and sim > 0.9:
            r += 10.0
        if dist < 0.075 and sim > 0.95:
            r += 50.0
        if d.xpos[self.obj][2] < self.cfg.drop_height:
            r -= 5.0
        return r

    def _rollout(self, data, actions: np.ndarray) -> float:
        m, s = self.model, self.scratch
        s.qpos[:], s.qvel[:], s.act[:], s.time = data.qpos, data.qvel, data.act, data.time
        total = 0.0
        for a in actions:
            s.ctrl[:] = self.act_mean + np.clip(a, -1.0, 1.0) * self.act_rng
            mujoco.mj_step(m, s, nstep=self.frame_skip)
            total += self._reward(s)
        return total

    def act(self, env) -> np.ndarray:
        cfg, d = self.cfg, env.sim.data
        knots = self.rng.normal(0.0, cfg.sigma, (cfg.samples, self._interp.shape[1], self.model.nu))
        noise = np.einsum("hk,skn->shn", self._interp, knots)
        noise[0] = 0.0  # keep the current plan among the candidates
        candidates = np.clip(self.plan[None] + noise, -1.0, 1.0)
        returns = np.array([self._rollout(d, c) for c in candidates])
        spread = max(returns.max() - returns.min(), 1e-6)
        w = np.exp((returns - returns.max()) / (cfg.temperature * spread))
        self.plan = np.tensordot(w / w.sum(), candidates, axes=1)
        action = self.plan[0].copy()
        self.plan = np.vstack([self.plan[1:], self.plan[-1:]])
        return action
