"""Checks that must pass before a suite does any work (one clear line each).

This is also where torchvision ImageNet weights are downloaded when absent (unless offline),
so a failed download stops the command before any run starts.
"""
from __future__ import annotations

from rrl_bench.util.gl import check_render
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
    if executor == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--executor ray needs Ray: pip install 'rrl-bench[ray]'") from None
