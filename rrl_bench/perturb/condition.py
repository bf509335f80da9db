"""Condition ids, the registry, and the per-env ActiveCondition."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from rrl_bench.perturb.kinds import KINDS
from rrl_bench.perturb.params import Params
from rrl_bench.perturb.presets import DEFAULT_SEVERITY, SEVERITIES, Preset, load_presets, resolve
from rrl_bench.perturb.scene import Scene, add_rig
from rrl_bench.perturb.textures import add_texture_bank
from rrl_bench.perturb.video import add_video_bank
from rrl_bench.tasks.simulator import Simulator
from rrl_bench.tasks.spec import TaskSpec


class UnknownConditionError(ValueError):
    """A condition id that names no condition (or combines them in a way that is not allowed)."""


@dataclass(frozen=True)
class Condition:
    """An evaluation condition: zero or more perturbation kinds with their parameters.

    Every condition, `clean` included, makes the same spec edits (the distractor rig and
    the texture bank), so the compiled model has one structure under all of them.
    """

    id: str
    description: str = "no perturbation"
    components: tuple[tuple[str, Params], ...] = ()  # (kind, parameters), applied in order
    parts: tuple[tuple[str, str], ...] = ()  # (preset id, severity or strength) this id was built from
    stream: str = ""  # the name of its random streams; default: the id (strength levels share one)

    @property
    def seed_key(self) -> str:
        """What episode draws are keyed on: the id, except that every strength of a sweep
        (`light-position@0.25`, `@0.5`, ...) shares one key, so its levels see the same draws."""
        return self.stream or self.id

    @property
    def visual(self) -> bool:
        return any(KINDS[k].family == "visual" for k, _ in self.components)

    @property
    def sensor(self) -> bool:
        return any(KINDS[k].family == "sensor" for k, _ in self.components)

    @property
    def dynamics(self) -> bool:
        """It changes the physics by design (object mass, friction, joint damping): not a distractor."""
        return any(KINDS[k].family == "dynamics" for k, _ in self.components)

    @property
    def moving(self) -> bool:
        return any(KINDS[k].moving for k, _ in self.components)

    @property
    def family(self) -> str:
        """"visual", "sensor", "dynamics", "mixed" (kinds of several families) or "clean"."""
        families = {KINDS[k].family for k, _ in self.components}
        return families.pop() if len(families) == 1 else ("mixed" if families else "clean")

    # Condition and ActiveCondition satisfy rrl_bench.tasks.condition's TaskCondition and
    # BoundCondition protocols (what TaskEnv calls), structurally: tasks never imports this.
    def edit_spec(self, spec: mujoco.MjSpec, task: TaskSpec) -> None:
        add_rig(spec)
        add_texture_bank(spec)
        add_video_bank(spec)  # after the texture bank: neither shifts an id the other holds

    def attach(self, sim: Simulator, task: TaskSpec) -> ActiveCondition:
        return ActiveCondition(self, sim, task)

    def describe(self) -> dict:
        out = {
            "id": self.id,
            "description": self.description,
            "kinds": [k for k, _ in self.components],
            "severities": list(SEVERITIES),
            "visual": self.visual,
            "sensor": self.sensor,
            "dynamics": self.dynamics,
            "moving": self.moving,
            "family": self.family,
            "params": {k: p.as_dict() for k, p in self.components},
        }
        if len(self.parts) == 1 and self.parts[0][1] == DEFAULT_SEVERITY:  # a preset: its ranges per severity
            pid = self.parts[0][0]
            levels = {sev: get_condition(f"{pid}@{sev}").components for sev in SEVERITIES}
            out["ranges"] = {sev: {k: p.as_dict() for k, p in comps} for sev, comps in levels.items()}
            out["strength"] = all(p.NEUTRAL for _, p in levels["hard"])
            out["details"] = [f"{sev}: " + "; ".join(_show(k, p) for k, p in comps) for sev, comps in levels.items()]
            if self.dynamics or self.moving:
                out["details"].insert(0, "family: dynamics (changes the physics by design)" if self.dynamics
                                      else "family: visual, moving (changes every control step)")
            out["details"].append("strength @0..1: every bound moved from the neutral value (0) to the hard one (1)" if out["strength"]
                                  else "no continuous strength (severities only)")
        return out


def _show(kind: str, params: Params) -> str:
    def num(v):
        return f"{v:g}" if isinstance(v, float) else str(v)

    def val(v):
        return "[" + ", ".join(num(x) for x in v) + "]" if isinstance(v, (list, tuple)) else num(v)

    return f"{kind} " + " ".join(f"{k}={val(v)}" for k, v in params.as_dict().items())


class ActiveCondition:
    """A condition bound to one simulator.

    on_reset(rng): restores the clean scene, then each kind draws from its own child of
    `rng` (so adding draws to one kind never shifts another's) and sets runtime model
    fields; returns the sampled parameters, {kind: {...}} (JSON-ready).
    on_step(t): the moving kinds, every control step.
    on_proprio(x, rng): the sensor kinds, in order; visual kinds leave proprio alone.
    """

    def __init__(self, condition: Condition, sim: Simulator, task: TaskSpec):
        self.condition = condition
        self.scene = Scene(sim, task) if condition.components else None
        self.components = [(kind, KINDS[kind].impl(params, self.scene)) for kind, params in condition.components]
        self._sensors = [c for kind, c in self.components if KINDS[kind].family == "sensor"]
        self._moving = [c for kind, c in self.components if KINDS[kind].moving]

    def on_reset(self, rng: np.random.Generator) -> dict:
        if self.scene is None:
            return {}
        self.scene.restore()
        streams = rng.spawn(len(self.components))
        return {kind: comp.apply(r) for (kind, comp), r in zip(self.components, streams)}

    def on_step(self, t: int) -> None:
        """The moving kinds at control step t (after the physics stepped, before the frame is
        rendered); the light and camera frames are recomputed from the moved fields."""
        if not self._moving:
            return
        for comp in self._moving:
            comp.on_step(t)
        mujoco.mj_camlight(self.scene.model, self.scene.data)

    def on_proprio(self, proprio: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for comp in self._sensors:
            proprio = comp.on_proprio(proprio, rng)
        return proprio


CLEAN = Condition("clean", "no perturbation (the distractor rig is present, all hidden)")


class _Registry(Mapping):
    """Preset id -> Condition at the default severity. Loaded on first use."""

    def __init__(self):
        self._presets: dict[str, Preset] | None = None
        self._items: dict[str, Condition] | None = None

    def presets(self) -> dict[str, Preset]:
        if self._presets is None:
            self._presets = load_presets()
        return self._presets

    def _all(self) -> dict[str, Condition]:
        if self._items is None:
            items = {"clean": CLEAN}
            for pid in self.presets():
                items[pid] = build(((pid, DEFAULT_SEVERITY),), self.presets())
            self._items = items
        return self._items

    def reload(self) -> None:
        self._presets = self._items = None
        _cache.clear()

    def __getitem__(self, key):
        return self._all()[key]

    def __iter__(self):
        return iter(self._all())

    def __len__(self):
        return len(self._all())


CONDITIONS = _Registry()
_cache: dict[str, Condition] = {}


def canonical_id(parts) -> str:
    return "+".join(pid if sev == DEFAULT_SEVERITY else f"{pid}@{sev}" for pid, sev in parts) or "clean"


STRENGTH_KEY = "strength"  # stands for every strength in a sweep level's stream name


def is_strength(level: str) -> bool:
    return level not in SEVERITIES


def strength_text(value: float) -> str:
    """The canonical spelling of a strength in a condition id: 0.25, 1, 0."""
    return f"{float(value):g}"


def parse_strength(text: str, where: str) -> str:
    """A strength in [0, 1], canonically spelled; UnknownConditionError otherwise."""
    try:
        value = float(text)
    except ValueError:
        raise UnknownConditionError(f"unknown severity {text!r} in {where!r}; use {'|'.join(SEVERITIES)} "
                                    "or a strength in [0, 1] (e.g. @0.25)") from None
    if not 0.0 <= value <= 1.0:  # also nan
        raise UnknownConditionError(f"strength {text!r} in {where!r} is outside [0, 1]")
    return strength_text(value)


def sweepable(presets: dict[str, Preset]) -> list[str]:
    """Preset ids whose every kind has a continuous strength (Params.NEUTRAL)."""
    return [pid for pid in presets if all(p.NEUTRAL for _, p, _ in resolve(pid, "hard", presets))]


def build(parts, presets: dict[str, Preset]) -> Condition:
    components, descs, origin = [], [], {}
    for pid, sev in parts:
        # strength s: the hard ranges pulled towards the kind's neutral values, n + s * (hard - n)
        level = "hard" if is_strength(sev) else sev
        for kind, params, src in resolve(pid, level, presets):
            if kind in origin:
                raise UnknownConditionError(
                    f"condition {canonical_id(parts)!r} applies {kind} twice (from {origin[kind]} and {pid})")
            if is_strength(sev):
                if not params.NEUTRAL:
                    raise UnknownConditionError(
                        f"condition {pid!r} has no continuous strength ({kind} is not scalable); "
                        f"use {'|'.join(SEVERITIES)}, or a strength with one of: {', '.join(sweepable(presets))}")
                params = params.at_strength(float(sev))
            origin[kind] = pid
            components.append((kind, params))
        tag = f" [strength {sev} of hard]" if is_strength(sev) else f" [{sev}]"
        descs.append(presets[pid].description + ("" if sev == DEFAULT_SEVERITY else tag))
    stream = canonical_id([(pid, STRENGTH_KEY if is_strength(sev) else sev) for pid, sev in parts])
    cid = canonical_id(parts)
    return Condition(cid, " + ".join(descs) or CLEAN.description, tuple(components), tuple(parts),
                     stream if stream != cid else "")


def parse_id(condition_id: str, known) -> tuple[tuple[str, str], ...]:
    if not isinstance(condition_id, str) or not condition_id.strip():
        raise UnknownConditionError(f"empty condition id; available: {', '.join(known)}")
    parts = []
    for raw in condition_id.strip().split("+"):
        name, _, sev = raw.strip().partition("@")
        sev = sev or DEFAULT_SEVERITY
        where = "" if raw.strip() == condition_id.strip() else f" in {condition_id!r}"
        if name not in known:
            raise UnknownConditionError(f"unknown condition {name!r}{where}; available: {', '.join(known)}")
        if sev not in SEVERITIES:
            sev = parse_strength(sev, raw.strip())
        if name == "clean":
            continue
        if any(name == p for p, _ in parts):
            raise UnknownConditionError(f"condition {name!r} appears twice in {condition_id!r}")
        parts.append((name, sev))
    return tuple(parts)


def get_condition(condition_id: str) -> Condition:
    """Condition for an id like `light-position`, `object-color@hard`, `all-visual+sensor-noise@easy`.

    Severity: `@easy|@medium|@hard` after a name (default medium), or a strength `@0.25` in
    [0, 1]: 0 does nothing, 1 is the hard preset, between them every range bound moves
    linearly from the kind's neutral value (Params.NEUTRAL); `+` combines conditions.
    Raises UnknownConditionError (one line) for an unknown name, severity or a bad combination,
    and PresetError if a preset file is malformed.
    """
    if condition_id in _cache:
        return _cache[condition_id]
    presets = CONDITIONS.presets()
    parts = parse_id(condition_id, ["clean", *presets])
    cond = build(parts, presets) if parts else CLEAN
    _cache[condition_id] = cond
    return cond
