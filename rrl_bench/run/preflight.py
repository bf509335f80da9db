"""Checks that must pass before a suite does any work (one clear line each).

This is also where torchvision ImageNet weights are downloaded when absent (unless offline),
so a failed download stops the command before any run starts.
"""
from __future__ import annotations

from rrl_bench.util.gl import check_render
from rrl_bench.envs.factory import make
from rrl_bench.perturb import KINDS, get_condition
from rrl_bench.core.methods import get_method
from rrl_bench.run.suites import Suite, define_methods


def check(suite: Suite, encoder_weights: str, executor: str, offline: bool = False) -> None:
    methods = [get_method(m) for m in define_methods(suite).methods]
    if any(m.needs_pixels for m in methods) or any(c != "clean" for c in suite.conditions):
        check_render()
    used = {m.encoder for m in methods if m.encoder}
    encoders = sorted(used - {"vae"})
    from rrl_bench.encoders.weights import parse_option

    _, overrides = parse_option(encoder_weights)  # a malformed value is one line too
    unused = sorted(set(overrides) - used)
    if unused:
        raise ValueError(f"--encoder-weights names {', '.join(unused)}, which no method of suite {suite.name!r} "
                         f"uses (its encoders: {', '.join(sorted(used)) or 'none'})")
    if encoders:
        from rrl_bench.encoders import check_weights_available

        for name in encoders:
            check_weights_available(name, encoder_weights, download=not offline)
    check_conditions_apply(suite)
    if executor == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--executor ray needs Ray: pip install 'rrl-bench[ray]'") from None


def check_conditions_apply(suite: Suite) -> None:
    """Conditions some tasks cannot take (object-size on meshes): found before any training, not
    after it. Each such condition is bound once to each task's simulator (no pixels)."""
    picky = [c for c in suite.conditions if any(KINDS[k].task_dependent for k, _ in get_condition(c).components)]
    for task in suite.tasks if picky else ():
        env = make(task, pixels=False)
        try:
            for c in picky:
                try:
                    get_condition(c).attach(env.sim, env.task)
                except RuntimeError as exc:
                    raise ValueError(f"suite {suite.name!r}, condition {c!r}: {exc}") from None
        finally:
            env.close()
