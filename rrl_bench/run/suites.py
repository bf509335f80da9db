"""Suite files (suites/*.toml): a grid of tasks x methods x seeds, evaluated under conditions.

    name = "smoke"
    description = "..."
    profile = "smoke"                      # smoke | quick | cpu | paper
    tasks = ["adroit/door"]
    methods = ["random"]
    seeds = [0]
    conditions = ["clean"]
    eval_episodes = 2                      # optional: overrides the profile's count
    sweep = {factor = "object-color", levels = [0, 0.25, 0.5, 1]}   # optional; or [[sweep]] tables
    saliency = true                        # optional; or [saliency] episodes = 2, steps = [0, 20]

    [[method]]                             # optional: a method of your own, listed in `methods`
    id = "RRL(TinyNet)"
    base = "RRL(EfficientNet-Lite0)"       # a built-in method (`rrl-bench list methods`)
    encoder = "my_encoders:tiny_net"       # registered id, entry-point name or module:function
    options = {input_scale_floor = 0.01}   # only the options the base's algorithm takes

A sweep adds one condition per level, `factor@level` (a strength in [0, 1], see
rrl_bench.perturb.get_condition), after `conditions`; every level is evaluated on the same
episode seeds and its draws share one random stream, so level k differs from level j only
in strength. `saliency` asks the report for attention maps of the suite's RRL runs
(rrl_bench.report.saliency, docs/saliency.md).

A `[[method]]` definition is part of its runs' identity (the base's record, the encoder, the
options and, for a plug-in, the content hash of its weights), so its runs never mix with the
base's. Validation happens before any work and names the file, the field and what is allowed;
a plug-in encoder is built once then, to check that it gives features (N, D).
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from rrl_bench.core.methods import METHODS, MethodDefinitionError, MethodSpec, define, derive, find_method
from rrl_bench.demos.generate import DATASETS
from rrl_bench.perturb import get_condition
from rrl_bench.core.profiles import PROFILES
from rrl_bench.run.trainers import unavailable_reason
from rrl_bench.util.resources import shipped_dir, user_dirs
from rrl_bench.tasks.registry import TASKS

SUITES_DIR = shipped_dir("suites")
ENV_VAR = "RRL_BENCH_SUITES"  # more folders of suite files, searched before the shipped ones
_REQUIRED = ("name", "profile", "tasks", "methods", "seeds", "conditions")
_OPTIONAL = ("description", "eval_episodes", "sweep", "saliency", "method")
_SWEEP_KEYS = ("factor", "levels")


class SuiteError(ValueError):
    """A suite file that cannot be run; the message is one line naming file and field."""


@dataclass(frozen=True)
class Sweep:
    factor: str  # a preset id with a continuous strength, e.g. "light-position"
    levels: tuple[float, ...]  # ascending strengths in [0, 1]

    @property
    def conditions(self) -> tuple[str, ...]:
        from rrl_bench.perturb.condition import strength_text

        return tuple(f"{self.factor}@{strength_text(s)}" for s in self.levels)


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    profile: str
    tasks: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    conditions: tuple[str, ...]
    eval_episodes: int
    path: str
    sweeps: tuple[Sweep, ...] = ()  # their levels are already in `conditions`
    saliency: dict | None = None  # attention maps in the report: {"episodes": n, "steps": [...]} (docs/saliency.md)
    defined: tuple[MethodSpec, ...] = ()  # its [[method]] tables; define_methods makes them known

    @property
    def suite_id(self) -> str:
        return f"{self.name}-{self.profile}"

    def describe(self) -> dict:
        return {"id": self.name, "description": self.description, "profile": self.profile,
                "tasks": list(self.tasks), "methods": list(self.methods), "seeds": list(self.seeds),
                "conditions": list(self.conditions), "path": self.path,
                **({"sweeps": [{"factor": w.factor, "levels": list(w.levels)} for w in self.sweeps]}
                   if self.sweeps else {}),
                **({"saliency": self.saliency} if self.saliency else {}),
                **({"defined_methods": {m.id: m.definition() for m in self.defined}} if self.defined else {})}


@dataclass(frozen=True)
class RunSelection:
    """The part of a suite's grid to train and evaluate now (`run --task/--method/--seed`; empty:
    all of it). results.json still covers the whole suite, so a suite made one run at a time
    reads as a suite, with the runs not yet in the store listed as missing."""

    tasks: tuple[str, ...] = ()
    methods: tuple[str, ...] = ()
    seeds: tuple[int, ...] = ()

    def check(self, suite: Suite) -> "RunSelection":
        for what, asked, grid in (("task", self.tasks, suite.tasks), ("method", self.methods, suite.methods),
                                  ("seed", self.seeds, suite.seeds)):
            unknown = [a for a in asked if a not in grid]
            if unknown:
                raise SuiteError(f"{suite.path}: {what} {', '.join(map(str, unknown))} is not in suite "
                                 f"{suite.name} (its {what}s: {', '.join(map(str, grid))})")
        return self

    def narrow(self, suite: Suite) -> Suite:
        """The suite with only the selected tasks, methods and seeds (what would be trained)."""
        return replace(suite, tasks=tuple(t for t in suite.tasks if not self.tasks or t in self.tasks),
                       methods=tuple(m for m in suite.methods if not self.methods or m in self.methods),
                       seeds=tuple(n for n in suite.seeds if not self.seeds or n in self.seeds))

    def selects(self, task: str, method: str, seed: int) -> bool:
        return ((not self.tasks or task in self.tasks) and (not self.methods or method in self.methods)
                and (not self.seeds or seed in self.seeds))


def define_methods(suite: Suite) -> Suite:
    """Make the suite's [[method]] definitions known to this process (expand does it; workers get
    them from the executor)."""
    for method in suite.defined:
        define(method)
    return suite


def suite_path(name_or_path: str) -> Path:
    """A path to a .toml file, or the name of a shipped suite."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    for folder in (*user_dirs(ENV_VAR), SUITES_DIR):
        if (folder / f"{name_or_path}.toml").is_file():
            return folder / f"{name_or_path}.toml"
    return SUITES_DIR / f"{name_or_path}.toml"


def load_suite(name_or_path: str, profile: str | None = None, check_available: bool = True) -> Suite:
    path = suite_path(name_or_path)
    if not path.exists():
        shipped = ", ".join(sorted(p.stem for p in SUITES_DIR.glob("*.toml")))
        raise SuiteError(f"{path}: no such suite file (shipped suites: {shipped})")
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: not valid TOML ({exc})") from None
    return validate_suite(raw, str(path), profile, check_available)


def validate_suite(raw: dict, where: str, profile: str | None = None, check_available: bool = True) -> Suite:
    def fail(field: str, msg: str):
        raise SuiteError(f"{where}: field '{field}': {msg}")

    for key in raw:
        if key not in _REQUIRED + _OPTIONAL:
            fail(key, f"unknown field (allowed: {', '.join(_REQUIRED + _OPTIONAL)})")
    for key in _REQUIRED:
        if key not in raw:
            fail(key, "missing (required)")

    def string_list(key: str, allowed) -> tuple[str, ...]:
        value = raw[key]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            fail(key, "must be a list of strings")
        if not value:
            fail(key, "must not be empty")
        if len(set(value)) != len(value):
            fail(key, f"duplicate entries in {value}")
        for v in value:
            if allowed is not None and v not in allowed:
                fail(key, f"unknown value {v!r} (allowed: {', '.join(allowed)})")
        return tuple(value)

    if not isinstance(raw["name"], str) or not raw["name"].replace("-", "").replace("_", "").isalnum():
        fail("name", "must be a string of letters, digits, '-' and '_'")
    prof = profile or raw["profile"]
    if prof not in PROFILES:
        fail("profile", f"unknown profile {prof!r} (allowed: {', '.join(PROFILES)})")
    tasks = string_list("tasks", list(TASKS))
    defined = parse_methods(raw["method"], fail, check_available) if "method" in raw else {}
    methods = string_list("methods", None)
    spec_of = {}
    for m in methods:  # built-in, this file's [[method]] or an installed package's (entry point)
        try:
            spec_of[m] = defined.get(m) or find_method(m)
        except MethodDefinitionError as exc:
            fail("methods", str(exc))
        if spec_of[m] is None:
            fail("methods", f"unknown value {m!r} (allowed: {', '.join([*METHODS, *defined])}, an installed "
                            "package's method, or a [[method]] table)")
    unused = [d for d in defined if d not in methods]
    if unused:
        fail("method", f"{unused[0]!r} is defined but not in methods")
    if check_available:
        for m in methods:
            reason = unavailable_reason(spec_of[m])
            if reason:
                fail("methods", reason)
    for m in methods:  # a method that names a recorded demo set needs it on every task
        wanted = spec_of[m].demo_set
        lacking = [t for t in tasks if wanted not in ("default", "expert") and wanted not in DATASETS.get(t, {})]
        if spec_of[m].demos and lacking:
            fail("methods", f"{m!r} learns from demo set {wanted!r}, which {', '.join(lacking)} does not have")
    conditions = string_list("conditions", None)
    for c in conditions:
        try:
            get_condition(c)
        except ValueError as exc:
            fail("conditions", str(exc))
    seeds = raw["seeds"]
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
        fail("seeds", "must be a non-empty list of non-negative integers")
    if len(set(seeds)) != len(seeds):
        fail("seeds", f"duplicate entries in {seeds}")
    episodes = raw.get("eval_episodes", PROFILES[prof].eval_episodes)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        fail("eval_episodes", "must be a positive integer")
    description = raw.get("description", "")
    if not isinstance(description, str):
        fail("description", "must be a string")
    sweeps = parse_sweeps(raw.get("sweep"), fail) if "sweep" in raw else ()
    conditions = tuple(dict.fromkeys((*conditions, *(c for w in sweeps for c in w.conditions))))
    saliency = parse_saliency(raw["saliency"], fail) if "saliency" in raw else None
    return Suite(raw["name"], description, prof, tasks, methods, tuple(seeds), conditions, episodes, where,
                 sweeps, saliency, tuple(defined.values()))


def parse_methods(value, fail, check_encoders: bool = True) -> dict[str, MethodSpec]:
    """`[[method]]` tables: {id, base, encoder?, description?, options?} each; `fail(field, msg)` raises.
    check_encoders: build each plug-in encoder once (features (N, D), weights hashed)."""
    tables = value if isinstance(value, list) else [value]
    if not tables or not all(isinstance(t, dict) for t in tables):
        fail("method", "expected [[method]] tables with id, base and optionally encoder, description, options")
    out: dict[str, MethodSpec] = {}
    for t in tables:
        mid = t.get("id")
        if mid in out or mid in METHODS:
            fail("method", f"{mid!r} is {'defined twice' if mid in out else 'a built-in method'}; give it another id")
        try:
            method = derive(mid, {k: v for k, v in t.items() if k != "id"})
        except MethodDefinitionError as exc:
            fail("method", str(exc))
        if check_encoders and method.encoder is not None:
            reason = encoder_problem(method.encoder)
            if reason:
                fail("method", f"{mid!r}: {reason}")
        out[mid] = method
    return out


def encoder_problem(name: str) -> str | None:
    """Why an encoder cannot serve a method (unknown, does not import, output not (N, D)), or None."""
    from rrl_bench.encoders import ENCODERS, EncoderError  # torch only when a suite defines a method

    if name in ENCODERS:
        return None
    from rrl_bench.encoders.frozen import plugin_weights_label

    try:
        plugin_weights_label(name)
    except EncoderError as exc:
        return str(exc).splitlines()[0]
    return None


SALIENCY_DEFAULTS = {"episodes": 2, "steps": [0, 20]}


def parse_saliency(value, fail) -> dict | None:
    """`saliency = true` (defaults) or `[saliency]` with `episodes` (1-20) and `steps` (zero-action frames)."""
    if value is False:
        return None
    if value is True:
        return dict(SALIENCY_DEFAULTS)
    if not isinstance(value, dict):
        fail("saliency", "expected true, false or a table {episodes = 2, steps = [0, 20]}")
    for key in value:
        if key not in SALIENCY_DEFAULTS:
            fail(f"saliency.{key}", f"unknown key (allowed: {', '.join(SALIENCY_DEFAULTS)})")
    out = {**SALIENCY_DEFAULTS, **value}
    if not isinstance(out["episodes"], int) or isinstance(out["episodes"], bool) or not 1 <= out["episodes"] <= 20:
        fail("saliency.episodes", f"must be an integer in 1..20, got {out['episodes']!r}")
    steps = out["steps"]
    if (not isinstance(steps, list) or not steps or not all(isinstance(t, int) and not isinstance(t, bool) and t >= 0
                                                             for t in steps) or steps != sorted(set(steps))):
        fail("saliency.steps", f"must be a non-empty increasing list of non-negative integers, got {steps!r}")
    return out


def parse_sweeps(value, fail) -> tuple[Sweep, ...]:
    """`sweep = {factor = ..., levels = [...]}` or a list of such tables; `fail(field, msg)` raises."""
    from rrl_bench.perturb.condition import parse_strength, strength_text

    tables = value if isinstance(value, list) else [value]
    if not tables or not all(isinstance(t, dict) for t in tables):
        fail("sweep", "expected a table {factor = \"object-color\", levels = [0, 0.5, 1]} or a list of them")
    out, factors = [], set()
    for t in tables:
        unknown = [k for k in t if k not in _SWEEP_KEYS]
        missing = [k for k in _SWEEP_KEYS if k not in t]
        if unknown or missing:
            what = f"unknown key {unknown[0]!r}" if unknown else f"missing key {missing[0]!r}"
            fail("sweep", f"{what} (keys: {', '.join(_SWEEP_KEYS)})")
        factor, levels = t["factor"], t["levels"]
        if not isinstance(factor, str) or "@" in factor or "+" in factor or factor == "clean":
            fail("sweep.factor", f"expected one condition id without a level, e.g. \"light-position\"; got {factor!r}")
        if factor in factors:
            fail("sweep.factor", f"{factor!r} is swept twice")
        factors.add(factor)
        if not (isinstance(levels, list) and len(levels) >= 2
                and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in levels)):
            fail("sweep.levels", f"expected a list of at least two numbers in [0, 1], got {levels!r}")
        try:
            get_condition(f"{factor}@{strength_text(max(levels))}")
            texts = [parse_strength(str(x), f"{factor}@{x}") for x in levels]
        except ValueError as exc:
            fail("sweep", str(exc))
        if len(set(texts)) != len(texts):
            fail("sweep.levels", f"repeated level in {levels!r}")
        if [float(x) for x in texts] != sorted(float(x) for x in texts):
            fail("sweep.levels", f"levels must ascend, got {levels!r}")
        out.append(Sweep(factor, tuple(float(x) for x in texts)))
    return tuple(out)


def shipped_suites() -> list[Suite]:
    """The shipped suites and those in RRL_BENCH_SUITES folders."""
    folders = (*user_dirs(ENV_VAR), SUITES_DIR)
    return [load_suite(str(p), check_available=False) for f in folders for p in sorted(f.glob("*.toml"))]
