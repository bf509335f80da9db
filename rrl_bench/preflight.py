"""Checks that must pass before a suite does any work (one clear line each)."""
from __future__ import annotations

from rrl_bench._gl import check_render
from rrl_bench.methods import get_method
from rrl_bench.suites import Suite


def check(suite: Suite, encoder_weights: str, executor: str) -> None:
    methods = [get_method(m) for m in suite.methods]
    if any(m.needs_pixels for m in methods) or any(c != "clean" for c in suite.conditions):
        check_render()
    encoders = sorted({m.encoder for m in methods if m.encoder and m.encoder != "vae"})
    if encoders:
        from rrl_bench.encoders import check_weights_available

        for name in encoders:
            check_weights_available(name, encoder_weights)
    if executor == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--executor ray needs Ray: pip install 'rrl-bench[ray]'") from None
