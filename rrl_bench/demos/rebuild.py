"""Turn an imported episode into a format Episode by running it through our simulator.

Imported data (Minari, hand_dapg pickles) comes from other versions of the environments
and rarely carries every sim-state key per step, so every field the format stores is
recomputed in the task's own clean simulator, which makes replay exact:

- "restored": the data has qpos/qvel per step (Minari `infos/state`, D4RL `infos`): each
  step's state is set (keys that are constant within an episode, such as the door
  position, come from the initial state), observed, and then stepped once with the
  recorded action to get the reward and goal flag of our task.
- "observed": no state per step, but the dataset's observations determine it (tasks with
  a layout in observed_states.py, e.g. hand_dapg's human door demos): each step's qpos is
  solved from its observation, qvel is the finite difference, and the episode is then
  restored as above. The recorded states are the demonstration; open-loop replay drifts.
- "resimulated": only the initial state is known (hand_dapg's `init_state_dict`): it is
  set and the recorded actions are replayed open loop, as Minari did when it converted
  the D4RL Adroit data to the v1 environments.

How far the dataset's own observations (and, when restored, its next-step qpos) are from
ours is kept per episode in `info`, so an import that does not match shows it.

Episodes longer than the task horizon (hand_dapg human demos run 223-300 steps against a
200-step horizon) are kept whole by default: DAPG and BC in the paper train on the full
human demonstrations, truncating would drop the end of the task where its goal is reached,
and splitting would make episodes that do not start from a reset. long="truncate" cuts
them to the horizon instead.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tqdm import tqdm

from rrl_bench.util.progress import bar_disabled
import rrl_bench
from rrl_bench.demos.format import DemoFormatError, DemoSet, Episode, make_episode
from rrl_bench.demos.observed_states import has_layout, states_from_observations

LONG_POLICIES = ("keep", "truncate")


class DemoImportError(DemoFormatError):
    """An imported episode that cannot be turned into a restorable demo."""


@dataclass(frozen=True)
class RawEpisode:
    name: str  # for messages, e.g. "main_data.hdf5 episode_3"
    actions: np.ndarray  # (T, A)
    observations: np.ndarray | None = None  # the dataset's own state observations, T or T+1 rows
    per_step: dict[str, np.ndarray] = field(default_factory=dict)  # sim-state arrays, T or T+1 rows
    initial: dict[str, np.ndarray] = field(default_factory=dict)  # initial sim state (or constants)
    seed: int | None = None


def build_demoset(task_id: str, raws, source: dict, metadata: dict | None = None, long: str = "keep",
                  progress: bool = False) -> DemoSet:
    """Rebuild every raw episode in `task_id`'s clean simulator (sparse reward, as generated sets)."""
    env = rrl_bench.make(task_id, pixels=False)
    episodes = tuple(rebuild(env, raw, long) for raw in tqdm(raws, desc=f"import {task_id}", disable=bar_disabled(progress)))
    if not episodes:
        raise DemoImportError(f"{source.get('path', source.get('id'))}: no episodes to import")
    meta = {"long_policy": long, "n_longer_than_horizon": sum(e.info["original_length"] > env.horizon for e in episodes),
            "success_rate": float(np.mean([e.solved(env.task.success_steps or 0) for e in episodes])), **(metadata or {})}
    return DemoSet(task_id, env.horizon, source, episodes, meta)


def rebuild(env, raw: RawEpisode, long: str = "keep") -> Episode:
    if long not in LONG_POLICIES:
        raise ValueError(f"long must be one of {LONG_POLICIES}, got {long!r}")
    actions = _numeric(raw.actions, f"{raw.name}: actions", ndim=2)
    if actions.shape[1:] != env.action_space.shape:
        raise DemoImportError(f"{raw.name}: actions have width {actions.shape[1]}, "
                              f"{env.task.id} takes {env.action_space.shape[0]}")
    original = len(actions)
    if long == "truncate" and original > env.horizon:
        raw = _truncate(raw, env.horizon)
        actions = actions[: env.horizon]
    env.reset(seed=raw.seed if raw.seed is not None else 0)
    required = set(env.sim.get_sim_state()) - {"obs"}
    per_step = {k: _numeric(v, f"{raw.name}: {k}") for k, v in raw.per_step.items() if k in required}
    initial = {k: _numeric(v, f"{raw.name}: initial {k}") for k, v in raw.initial.items() if k in required}
    if {"qpos", "qvel"} <= set(per_step) and required <= set(per_step) | set(initial):
        ep, info = _restored(env, actions, per_step, {k: initial[k] for k in required - set(per_step)}, raw.name)
    elif raw.observations is not None and has_layout(env.task.id) and required <= set(initial) | {"qpos", "qvel"}:
        ep, info = _observed(env, actions, raw.observations, initial, required, raw.name)
    elif required <= set(initial):
        ep, info = _resimulated(env, actions, initial)
    else:
        raise DemoImportError(
            f"{raw.name}: cannot restore the simulator: needs {sorted(required)} per step or as an initial "
            f"state; found per step {sorted(raw.per_step) or 'nothing'}, initial {sorted(raw.initial) or 'nothing'}")
    info.update(original_length=original, truncated=len(actions) < original,
                obs_max_abs_diff=_obs_diff(ep["states"], raw.observations))
    return make_episode(**ep, seed=raw.seed, info=info)


def _restored(env, actions, per_step, constants, name):
    T = len(actions)
    rows = {len(v) for v in per_step.values()}
    if not rows <= {T, T + 1}:
        raise DemoImportError(f"{name}: per-step sim state has {sorted(rows)} rows, expected {T} or {T + 1}")
    has_final = rows == {T + 1}
    rec = _Recorder(env)
    step_err = 0.0
    for t in range(T):
        env.sim.set_sim_state({**{k: v[t] for k, v in per_step.items()}, **constants})
        rec.observe()
        rec.act(actions[t])
        if t + 1 < len(per_step["qpos"]):
            step_err = max(step_err, float(np.abs(env.sim.data.qpos - per_step["qpos"][t + 1]).max()))
    if has_final:
        env.sim.set_sim_state({**{k: v[T] for k, v in per_step.items()}, **constants})
    rec.observe()  # with only T rows the final state is the one our simulator reached
    return rec.episode(), {"import_mode": "restored", "step_qpos_max_abs_diff": step_err}


def _observed(env, actions, observations, initial, required, name):
    obs = _numeric(observations, f"{name}: observations", ndim=2)
    if len(obs) not in (len(actions), len(actions) + 1):
        raise DemoImportError(f"{name}: {len(obs)} observations for {len(actions)} actions")
    constants = {k: initial[k] for k in required - {"qpos", "qvel"}}
    solved = states_from_observations(env, obs, constants)
    ep, info = _restored(env, actions, {"qpos": solved["qpos"], "qvel": solved["qvel"]}, constants, name)
    return ep, {**info, "import_mode": "observed", "fit_max_abs_error": float(solved["fit_error"].max())}


def _resimulated(env, actions, initial):
    env.sim.set_sim_state(initial)
    rec = _Recorder(env)
    for a in actions:
        rec.observe()
        rec.act(a)
    rec.observe()
    return rec.episode(), {"import_mode": "resimulated"}


class _Recorder:
    def __init__(self, env):
        self.sim = env.sim
        self.states, self.proprio, self.sims, self.actions, self.rewards, self.success = [], [], [], [], [], []

    def observe(self):
        self.states.append(self.sim.state())
        self.proprio.append(self.sim.proprio())
        self.sims.append(self.sim.get_sim_state())

    def act(self, action):
        reward, goal = self.sim.step(np.asarray(action, np.float64))
        self.actions.append(action)
        self.rewards.append(reward)
        self.success.append(goal)

    def episode(self) -> dict:
        return {"states": self.states, "proprio": self.proprio, "actions": self.actions, "rewards": self.rewards,
                "success": self.success, "sim_states": {k: np.stack([s[k] for s in self.sims]) for k in self.sims[0]}}


def _truncate(raw: RawEpisode, horizon: int) -> RawEpisode:
    cut = lambda a: None if a is None else a[: horizon + 1]  # noqa: E731  (T+1-row arrays keep the next state)
    return RawEpisode(raw.name, raw.actions[:horizon], cut(raw.observations),
                      {k: cut(v) for k, v in raw.per_step.items()}, raw.initial, raw.seed)


def _numeric(arr, what: str, ndim: int | None = None) -> np.ndarray:
    try:
        out = np.asarray(arr, dtype=np.float64)
    except (TypeError, ValueError):
        raise DemoImportError(f"{what} is not a numeric array") from None
    if ndim is not None and out.ndim != ndim:
        raise DemoImportError(f"{what} must be {ndim}-D, got shape {out.shape}")
    if not np.isfinite(out).all():
        raise DemoImportError(f"{what} contains NaN or inf")
    return out


def _obs_diff(states, observations) -> float | None:
    if observations is None:
        return None
    ours = np.asarray(states)
    theirs = np.asarray(observations, dtype=np.float64)
    if theirs.ndim != 2 or theirs.shape[1] != ours.shape[1] or len(theirs) > len(ours):
        return None  # a different observation layout: nothing to compare
    return float(np.abs(ours[: len(theirs)] - theirs).max())


__all__ = ["RawEpisode", "rebuild", "build_demoset", "DemoImportError", "LONG_POLICIES"]
