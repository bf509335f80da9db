"""Method registry: a method is a small declarative record (run/trainers.py maps its algorithm to code).

To add a method, append a MethodSpec: which observations the policy sees, which frozen
encoder (if any) turns pixels into features, which algorithm learns it, which reward.
Outside the package, a suite's [[method]] table or an installed package's entry point derives
one from a built-in base (derive, define; docs/evaluate-your-own.md).
"""
from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass, field


@dataclass(frozen=True)
class MethodSpec:
    id: str
    description: str
    algorithm: str  # "random" | "dapg" | "npg" | "bc" | "sac" (run/trainers.py)
    observations: tuple[str, ...]  # from "features", "proprio", "state", "pixels"
    encoder: str | None = None  # frozen encoder id for "features"
    reward: str = "sparse"
    train_condition: str = "clean"  # e.g. sensor noise during training for RRL(Noise)
    demos: bool = False
    demo_set: str = "default"  # which demos: the task's expert ("default") or a recorded set (demos DATASETS)
    options: tuple[tuple[str, object], ...] = field(default=())  # algorithm-specific switches
    base: str | None = None  # a derived method's built-in base (suite [[method]] tables, packages)

    @property
    def needs_pixels(self) -> bool:
        return "features" in self.observations or "pixels" in self.observations

    def option(self, key: str, default=None):
        return dict(self.options).get(key, default)

    def describe(self) -> dict:
        return {"id": self.id, "description": self.description, "algorithm": self.algorithm,
                "observations": list(self.observations), "encoder": self.encoder, "reward": self.reward,
                "train_condition": self.train_condition, "demos": self.demos, "demo_set": self.demo_set,
                **({"base": self.base} if self.base else {})}

    def definition(self) -> dict:
        """A derived method's definition table (what derive takes back), for results.json."""
        base = METHODS[self.base]
        return {"base": self.base, "encoder": self.encoder, "description": self.description,
                "options": {k: v for k, v in self.options if (k, v) not in base.options}}


EXTERNAL_PREFIX = "external:"  # the method id of a policy evaluated from module:factory (run/external.py)


class UnknownMethodError(ValueError):
    pass


def _rrl(mid, desc, encoder="resnet34", **kw):
    return MethodSpec(mid, desc, kw.pop("algorithm", "dapg"), kw.pop("observations", ("features", "proprio")),
                      encoder=encoder, demos=kw.pop("demos", True), **kw)


METHODS: dict[str, MethodSpec] = {m.id: m for m in [
    MethodSpec("random", "uniform random actions (plumbing baseline)", "random", ("state",)),
    _rrl("RRL", "frozen ImageNet ResNet34 features + proprio, DAPG, sparse reward (the paper)"),
    _rrl("RRL(ResNet18)", "RRL with ResNet18 features", "resnet18"),
    _rrl("RRL(ResNet50)", "RRL with ResNet50 features", "resnet50"),
    _rrl("RRL(MobileNet)", "RRL with MobileNetV2 features", "mobilenet_v2"),
    _rrl("RRL(ShuffleNet)", "RRL with ShuffleNetV2 x1.0 features", "shufflenet_v2_x1_0"),
    _rrl("RRL(EfficientNet-Lite0)", "RRL with EfficientNet-Lite0 features (ImageNet weights installed with the "
         "project: runs offline)", "efficientnet_lite0"),
    # [reference-v2]'s input-scale ablation: 0.01 is the 1.8th percentile of door's per-feature demo
    # std (23 of 1,280 features below it; min 3e-5, median 0.33), so the worst feature's gain falls
    # from ~3e4 to 100 and 98% of features keep mjrl's scale (docs/dapg.md)
    _rrl("RRL(EfficientNet-Lite0, floored scale)", "RRL(EfficientNet-Lite0) with the policy's input scale floored "
         "at 0.01", "efficientnet_lite0", options=(("input_scale_floor", 0.01),)),
    _rrl("RRL(VAE)", "RRL with a task-trained VAE encoder (64x64, 512-d latent), frozen", "vae"),
    _rrl("RRL(Vision)", "RRL features only, no proprioception", observations=("features",)),
    _rrl("RRL(Noise)", "RRL trained with 2% proprioceptive noise", train_condition="sensor-noise"),
    _rrl("RRL(Dense)", "RRL with the (sign-corrected) dense reward", reward="dense"),
    _rrl("NPG(Vision)", "NPG on ResNet34 features + proprio, no demonstrations", algorithm="npg", demos=False),
    MethodSpec("DAPG(State)", "DAPG on the privileged state (upper reference)", "dapg", ("state",), demos=True),
    # claim (a) at equal samples: the pixel methods' trajectories x iterations (paper Fig. 4 compares so)
    MethodSpec("DAPG(State, equal samples)", "DAPG(State) at the pixel methods' budget (their trajectories x "
               "iterations)", "dapg", ("state",), demos=True, options=(("budget", "pixels"),)),
    # the paper's literal door setting: its 25 human demos (the default everywhere is the expert's)
    MethodSpec("DAPG(State, human demos)", "DAPG(State) on the task's 25 human demos (door)", "dapg", ("state",),
               demos=True, demo_set="human"),
    _rrl("RRL(EfficientNet-Lite0, human demos)", "RRL(EfficientNet-Lite0) on the task's 25 human demos (door)",
         "efficientnet_lite0", demo_set="human"),
    _rrl("RRL(VAE, human demos)", "RRL(VAE) on the task's 25 human demos (door)", "vae", demo_set="human"),
    MethodSpec("NPG(State)", "NPG on the privileged state, no demonstrations", "npg", ("state",)),
    MethodSpec("BC(State)", "behaviour cloning on the privileged state", "bc", ("state",), demos=True),
    MethodSpec("FERM", "SAC + random-crop augmentation + demos + contrastive warm-up, pixels + proprio", "sac",
               ("pixels", "proprio"), demos=True, options=(("variant", "ferm"),)),
    MethodSpec("FERM(human demos)", "FERM with the task's 25 human demos in its buffer (door)", "sac",
               ("pixels", "proprio"), demos=True, demo_set="human", options=(("variant", "ferm"),)),
    MethodSpec("RAD", "SAC + random-crop augmentation on pixels", "sac", ("pixels",), options=(("variant", "rad"),)),
    MethodSpec("SAC+RRL", "SAC on frozen ResNet34 features, frame stack 3", "sac", ("features",), encoder="resnet34",
               options=(("variant", "features"),)),
    MethodSpec("State SAC", "SAC on the privileged state", "sac", ("state",), options=(("variant", "state"),)),
    MethodSpec("Fixed RAD Encoder", "RAD encoder trained on one task, frozen, reused on others", "sac", ("pixels",),
               options=(("variant", "fixed-rad"),)),
]}


# -- methods defined outside this table ---------------------------------------------------------
# A suite's [[method]] table or an installed package (entry-point group below) defines a method as
# a built-in base with another encoder and the options the base's algorithm takes. The definition
# is part of the run's identity (run.identity's method_record), so it never mixes with another.
ENTRY_POINT_GROUP = "rrl_bench.methods"
DEFINITION_KEYS = ("base", "encoder", "description", "options")


def _positive_float(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ValueError(f"must be a positive number, got {value!r}")
    return float(value)


# option -> (the algorithms that take it, its parser); the options built-ins fix (variant, budget) are not open
USER_OPTIONS = {
    # floor on the policy's input scale (the demos' per-input std, which GaussianMLP divides by):
    # a feature that never moves on the demos no longer gets a ~1e8 gain (docs/dapg.md)
    "input_scale_floor": (("dapg", "bc"), _positive_float),
}


class MethodDefinitionError(ValueError):
    """A method definition that cannot be used; the message is one line."""


_DEFINED: dict[str, MethodSpec] = {}  # this process's suite-defined methods (workers get them passed)
_FROM_PACKAGES: dict[str, MethodSpec] = {}  # entry-point methods, loaded on first use


def derive(method_id: str, table: dict) -> MethodSpec:
    """A method from a definition table {base, encoder?, description?, options?}."""
    def fail(msg: str):
        raise MethodDefinitionError(f"method {method_id!r}: {msg}")

    if not isinstance(method_id, str) or not method_id.strip() or method_id.startswith(EXTERNAL_PREFIX):
        fail("its id must be a non-empty string not starting with " + EXTERNAL_PREFIX)
    unknown = [k for k in table if k not in DEFINITION_KEYS]
    if unknown:
        fail(f"unknown key {unknown[0]!r} (allowed: {', '.join(DEFINITION_KEYS)})")
    if table.get("base") not in METHODS:
        fail(f"unknown base {table.get('base')!r} (a built-in method: {', '.join(METHODS)})")
    base = METHODS[table["base"]]
    encoder = table.get("encoder", base.encoder)
    if encoder != base.encoder and "features" not in base.observations:
        fail(f"base {base.id!r} reads no encoder features ({', '.join(base.observations)}); it takes no encoder")
    if encoder is not None and (not isinstance(encoder, str) or not encoder):
        fail(f"encoder must be an encoder id, an entry-point name or module:function, got {encoder!r}")
    options = table.get("options", {})
    if not isinstance(options, dict):
        fail(f"options must be a table, got {options!r}")
    parsed = dict(base.options)
    for key, value in options.items():
        algorithms, parse = USER_OPTIONS.get(key, ((), None))
        if base.algorithm not in algorithms:
            allowed = [k for k, (algos, _) in USER_OPTIONS.items() if base.algorithm in algos]
            fail(f"base {base.id!r} takes no option {key!r} (it takes: {', '.join(allowed) or 'none'})")
        try:
            parsed[key] = parse(value)
        except ValueError as exc:
            fail(f"option {key!r} {exc}")
    description = table.get("description", base.id + (f" with encoder {encoder}" if encoder != base.encoder else "")
                            + "".join(f", {k}={v}" for k, v in options.items()))
    if not isinstance(description, str):
        fail("description must be a string")
    return MethodSpec(method_id, description, base.algorithm, base.observations, encoder, base.reward,
                      base.train_condition, base.demos, base.demo_set, tuple(sorted(parsed.items())), base.id)


def define(method: MethodSpec) -> MethodSpec:
    """Make a derived method known to this process (a suite's, a worker's copy of it); the same
    definition twice is a no-op, another one under the same id an error."""
    clash = METHODS.get(method.id) or _DEFINED.get(method.id) or _FROM_PACKAGES.get(method.id)
    if clash is not None and clash != method:
        what = "a built-in method" if method.id in METHODS else "already defined differently"
        raise MethodDefinitionError(f"method {method.id!r} is {what}; give the definition another id")
    _DEFINED[method.id] = method
    return method


def package_methods() -> dict:
    """Entry points of the rrl_bench.methods group (name -> EntryPoint), not loaded."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _from_package(method_id: str) -> MethodSpec | None:
    if method_id in _FROM_PACKAGES:
        return _FROM_PACKAGES[method_id]
    ep = package_methods().get(method_id)
    if ep is None:
        return None
    try:
        table = ep.load()
    except Exception as exc:
        raise MethodDefinitionError(f"method {method_id!r} (entry point {ep.value}) does not load: {exc}") from None
    if not isinstance(table, dict):
        raise MethodDefinitionError(f"method {method_id!r} (entry point {ep.value}) is a {type(table).__name__}, "
                                    "not a definition table {base, encoder, options}")
    method = derive(method_id, table)
    _FROM_PACKAGES[method_id] = method
    return method


def find_method(method_id: str) -> MethodSpec | None:
    """A built-in, suite-defined or installed method, or None."""
    return METHODS.get(method_id) or _DEFINED.get(method_id) or _from_package(method_id)


def get_method(method_id: str) -> MethodSpec:
    method = find_method(method_id)
    if method is None:
        known = [*METHODS, *_DEFINED, *(m for m in package_methods() if m not in METHODS)]
        raise UnknownMethodError(f"unknown method {method_id!r}; available: {', '.join(known)} (or define one: "
                                 "a suite's [[method]] table, docs/evaluate-your-own.md)")
    return method


def defined_methods() -> dict[str, MethodSpec]:
    """This process's suite-defined methods (what a worker must be given)."""
    return dict(_DEFINED)
