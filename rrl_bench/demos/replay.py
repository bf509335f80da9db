"""Replay a demo set to pixels by restoring the recorded simulator state at every step.

Frames are not produced by replaying actions open loop: each step's sim state is set
with `Simulator.set_sim_state` and rendered through the same TaskEnv camera rig and
renderer the policy sees, under any evaluation condition. Frames stream out in batches,
so a 25-episode set never sits in memory as images.

A condition may append bodies, geoms or sites to the model (distractors). The recorded
model arrays (body_pos, geom_pos, site_pos: tasks move goals by editing the model) are
then mapped onto the edited model by element identity, and the condition's own elements
keep the values its reset gave them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import mujoco
import numpy as np
from tqdm import tqdm

from rrl_bench.util.progress import bar_disabled
import rrl_bench
from rrl_bench.util import seeding
from rrl_bench.demos.format import DemoSet

# sim-state keys that hold a model array with one row per body / geom / site
_LAYOUT_KEYS = {"body_pos": mujoco.mjtObj.mjOBJ_BODY, "body_quat": mujoco.mjtObj.mjOBJ_BODY,
                "geom_pos": mujoco.mjtObj.mjOBJ_GEOM,
                "site_pos": mujoco.mjtObj.mjOBJ_SITE}
# keys a restore may do without (the simulator recomputes them)
_OPTIONAL_KEYS = {"obs"}


class DemoReplayError(ValueError):
    """A demo set that cannot be restored in the requested environment."""


@dataclass(frozen=True)
class FrameBatch:
    episode: int  # index into demoset.episodes
    start: int  # time index of frames[0]; an episode of T actions has frames 0..T
    frames: np.ndarray  # uint8 (B, n_cams, H, W, 3)

    @property
    def stop(self) -> int:
        return self.start + len(self.frames)


def render_demos(demos: DemoSet, condition: str = "clean", *, image_size: int = 84, batch_size: int = 64,
                 episodes: list[int] | None = None, verify_state: bool = True, progress: bool = False,
                 max_steps: int | None = None, workers: int = 0, render_threads: int | None = None,
                 **make_kwargs) -> Iterator[FrameBatch]:
    """Yield the frames of every (or the listed) episode, in time order, `batch_size` at a time.

    max_steps: render only states 0..max_steps of each episode (a profile's horizon cap).
    workers: render in that many worker processes (episodes dealt round robin), ahead of
    the consumer, which meanwhile encodes the last batch; the same batches in the same
    order as workers=0 (rendering in this process). render_threads: Mesa's LP_NUM_THREADS
    in those workers.

    The env is reset with the episode's seed first, so a condition draws the same
    per-episode parameters it would for a live episode with that seed. With
    verify_state, every restored step is checked against the recorded `state`.
    """
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    if max_steps is not None and max_steps < 0:
        raise ValueError(f"max_steps must be >= 0, got {max_steps}")
    order = list(range(len(demos.episodes)) if episodes is None else episodes)
    if workers > 0 and len(order) > 1:
        return _render_in_workers(demos, condition, order, min(int(workers), len(order)), render_threads,
                                  image_size=image_size, batch_size=batch_size, verify_state=verify_state,
                                  progress=progress, max_steps=max_steps, **make_kwargs)
    return _render_here(demos, condition, image_size=image_size, batch_size=batch_size, episodes=order,
                        verify_state=verify_state, progress=progress, max_steps=max_steps, **make_kwargs)


def _last(ep, max_steps: int | None) -> int:
    """Index of the last state rendered."""
    return ep.length if max_steps is None else min(ep.length, max_steps)


def _render_in_workers(demos: DemoSet, condition: str, order: list[int], workers: int, render_threads,
                       batch_size: int, max_steps: int | None, progress: bool, **kwargs) -> Iterator[FrameBatch]:
    from rrl_bench.envs.lockstep import Prefetch

    streams = [Prefetch(_render_here, demos, condition, episodes=order[w::workers], batch_size=batch_size,
                        max_steps=max_steps, render_threads=render_threads, depth=8, **kwargs)
               for w in range(workers)]  # each renders up to 8 batches ahead (~an episode at 64 per batch)
    total = sum(_last(demos.episodes[i], max_steps) + 1 for i in order)
    try:
        with tqdm(total=total, desc=f"replay {demos.task_id}", unit="frame", disable=bar_disabled(progress)) as bar:
            for p, i in enumerate(order):
                for _ in range(0, _last(demos.episodes[i], max_steps) + 1, batch_size):
                    batch = next(streams[p % workers])
                    bar.update(len(batch.frames))
                    yield batch
    finally:
        for stream in streams:
            stream.close()


def _render_here(demos: DemoSet, condition: str = "clean", *, image_size: int = 84, batch_size: int = 64,
                 episodes: list[int] | None = None, verify_state: bool = True, progress: bool = False,
                 max_steps: int | None = None, **make_kwargs) -> Iterator[FrameBatch]:
    env = rrl_bench.make(demos.task_id, condition, image_size=image_size, pixels=True, **make_kwargs)
    try:
        env.reset(seed=0)  # the simulator's state layout is complete only after a reset
        restorer = StateRestorer(env, demos)
        order = range(len(demos.episodes)) if episodes is None else episodes
        last = lambda ep: _last(ep, max_steps)  # noqa: E731

        total = sum(last(demos.episodes[i]) + 1 for i in order)
        with tqdm(total=total, desc=f"replay {demos.task_id}", unit="frame", disable=bar_disabled(progress)) as bar:
            for i in order:
                ep = demos.episodes[i]
                env.reset(seed=ep.seed if ep.seed is not None else seeding.episode_seed(0, i, "replay"))
                for start in range(0, last(ep) + 1, batch_size):
                    stop = min(start + batch_size, last(ep) + 1)
                    frames = np.empty((stop - start, *env.observation_space["pixels"].shape), np.uint8)
                    for t in range(start, stop):
                        restorer.restore(ep.sim_state(t))
                        if verify_state:
                            restorer.check(ep.states[t], i, t)
                        frames[t - start] = env.render_pixels()
                    bar.update(stop - start)
                    yield FrameBatch(i, start, frames)
    finally:
        env.close()


class StateRestorer:
    """Sets recorded sim states in `env`, whose model may carry a condition's extra elements."""

    def __init__(self, env, demos: DemoSet):
        self.env = env
        recorded = demos.episodes[0].sim_states
        wanted = env.sim.get_sim_state()
        missing = set(wanted) - set(recorded) - _OPTIONAL_KEYS
        if missing:
            raise DemoReplayError(f"{demos.path or demos.task_id}: sim_state lacks {sorted(missing)}, "
                                  f"which {demos.task_id}'s simulator needs to restore a step")
        self._maps = {}  # key -> (recorded rows, env rows) to copy
        for key, objtype in _LAYOUT_KEYS.items():
            if key in recorded:
                same = recorded[key].shape[1] == wanted[key].shape[0]
                src = env.sim.model if same else _clean_model(demos.task_id)
                self._maps[key] = _row_map(src, env.sim.model, objtype, identity=same)
        for key, arr in recorded.items():
            if key in wanted and key not in self._maps and arr.shape[1:] != wanted[key].shape:
                raise DemoReplayError(f"sim_state/{key} has per-step shape {arr.shape[1:]} but this "
                                      f"environment's is {wanted[key].shape} (condition adds joints or mocap bodies?)")

    def restore(self, sim_state: dict[str, np.ndarray]) -> None:
        sim_state = dict(sim_state)
        for key, (src, dst) in self._maps.items():
            full = getattr(self.env.sim.model, key).copy()  # rows the condition owns keep its values
            full[dst] = sim_state[key][src]
            sim_state[key] = full
        self.env.sim.set_sim_state(sim_state)

    def check(self, state: np.ndarray, episode: int, t: int) -> None:
        got = self.env.sim.state()
        if got.shape != state.shape or not np.array_equal(got, state):
            err = np.abs(got - state).max() if got.shape == state.shape else f"shape {got.shape} vs {state.shape}"
            raise DemoReplayError(f"episode {episode} step {t}: restored state differs from the recorded one "
                                  f"(max abs error {err}); the sim state does not capture this step")


_layout_cache: dict = {}


def _clean_model(task_id: str) -> mujoco.MjModel:
    """The model demos are recorded in: the task under the clean condition."""
    if task_id not in _layout_cache:
        env = rrl_bench.make(task_id, pixels=False)
        _layout_cache[task_id] = env.sim.model
    return _layout_cache[task_id]


def _row_map(src: mujoco.MjModel, dst: mujoco.MjModel, objtype, identity: bool) -> tuple[np.ndarray, np.ndarray]:
    """Rows of a recorded model array to copy and where they go in `dst`.

    Elements of the distractor rig are left out: the condition places them at reset, and
    a clean recording only holds their hidden defaults. Other elements are matched by
    identity, which survives the append-only edits conditions make.
    """
    rig = _rig_bodies(src)
    owner = {mujoco.mjtObj.mjOBJ_BODY: np.arange(src.nbody), mujoco.mjtObj.mjOBJ_GEOM: src.geom_bodyid,
             mujoco.mjtObj.mjOBJ_SITE: src.site_bodyid}[objtype]
    rows = np.array([i for i, b in enumerate(owner) if int(b) not in rig], dtype=np.int64)
    if identity:
        return rows, rows
    src_keys, dst_keys = _element_keys(src, objtype), _element_keys(dst, objtype)
    where = {k: j for j, k in enumerate(dst_keys)}
    missing = [src_keys[i] for i in rows if src_keys[i] not in where]
    if missing:
        raise DemoReplayError(f"the condition's model lacks {len(missing)} recorded elements (first: {missing[0]})")
    return rows, np.array([where[src_keys[i]] for i in rows], dtype=np.int64)


def _rig_bodies(model: mujoco.MjModel) -> set[int]:
    """The distractor rig's body subtree (empty when the model has no rig)."""
    try:
        from rrl_bench.perturb.scene import RIG_BODY
    except ImportError:
        return set()
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)
    if root < 0:
        return set()
    inside = {root}
    for b in range(root + 1, model.nbody):  # children have larger ids than their parent
        if int(model.body_parentid[b]) in inside:
            inside.add(b)
    return inside


def _element_keys(model: mujoco.MjModel, objtype) -> list:
    """A key per element that survives appending: its name, else (owner, ordinal among siblings)."""
    def named(kind, i):
        return mujoco.mj_id2name(model, kind, i) or None

    body_keys, n_children = [], {}
    for b in range(model.nbody):
        parent = int(model.body_parentid[b])
        ordinal = n_children.get(parent, 0)
        if b:
            n_children[parent] = ordinal + 1
        name = named(mujoco.mjtObj.mjOBJ_BODY, b)
        body_keys.append(("body", name) if name or b == 0 else ("body", body_keys[parent], ordinal))
    if objtype == mujoco.mjtObj.mjOBJ_BODY:
        return body_keys
    count, owner = (model.ngeom, model.geom_bodyid) if objtype == mujoco.mjtObj.mjOBJ_GEOM else (model.nsite, model.site_bodyid)
    keys, ordinal = [], {}
    for i in range(count):
        name = named(objtype, i)
        b = int(owner[i])
        keys.append((int(objtype), name) if name else (int(objtype), body_keys[b], ordinal.get(b, 0)))
        ordinal[b] = ordinal.get(b, 0) + 1
    return keys


__all__ = ["render_demos", "FrameBatch", "StateRestorer", "DemoReplayError"]
