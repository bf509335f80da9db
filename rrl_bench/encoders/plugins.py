"""User encoders: any torch.nn.Module factory, by entry point or as `module:function`.

A factory takes no arguments and returns a module mapping a float batch (N, 3, S, S),
normalised like ImageNet, to features (N, D) (or (N, D, 1, 1)). The module may set
`input_size` (default 224), `crop_fraction` (default 224/256), `mean` and `std` to
change the preprocessing. Its weights are whatever the factory loads; `random`
re-initialises it (seeded) and PATH loads a state dict into it. A run names the factory's own
weights by their content, `plugin:<sha256 prefix>` (frozen.plugin_weights_label), so a factory
that starts loading other weights makes another run, and an old run's policy refuses them.
"""
from __future__ import annotations

import importlib
import importlib.metadata

import torch

from rrl_bench.encoders.errors import PluginError
from rrl_bench.encoders.spec import EncoderSpec

ENTRY_POINT_GROUP = "rrl_bench.encoders"


def entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def load_factory(name: str):
    """The factory for an entry-point name or a `module:function` reference."""
    if ":" in name and name not in entry_points():
        module_name, _, attr = name.partition(":")
        try:
            factory = getattr(importlib.import_module(module_name), attr)
        except (ImportError, AttributeError) as exc:
            raise PluginError(f"cannot load encoder plug-in {name!r}: {exc}") from None
    else:
        ep = entry_points().get(name)
        if ep is None:
            return None
        try:
            factory = ep.load()
        except Exception as exc:
            raise PluginError(f"cannot load encoder plug-in {name!r} (entry point {ep.value}): {exc}") from None
    if not callable(factory):
        raise PluginError(f"encoder plug-in {name!r} is not callable")
    return factory


def plugin_spec(name: str, factory, module: torch.nn.Module) -> EncoderSpec:
    """The registry record of a built plug-in: its preprocessing, feature size and FLOPs."""
    from rrl_bench.encoders.flops import count_flops

    input_size = int(getattr(module, "input_size", 224))
    try:
        flops, out = count_flops(module, torch.zeros(1, 3, input_size, input_size))
    except Exception as exc:
        raise PluginError(f"encoder plug-in {name!r} failed on a (1, 3, {input_size}, {input_size}) batch: {exc}") from None
    shape = tuple(out.shape) if isinstance(out, torch.Tensor) else None
    if shape is None or not (len(shape) == 2 or (len(shape) == 4 and shape[2:] == (1, 1))) or shape[0] != 1:
        raise PluginError(f"encoder plug-in {name!r} maps a (1, 3, {input_size}, {input_size}) batch to "
                          f"{shape if shape is not None else type(out).__name__}; it must give features (N, D) "
                          "(or (N, D, 1, 1))")
    spec_kwargs = {k: getattr(module, k) for k in ("crop_fraction", "mean", "std") if hasattr(module, k)}
    return EncoderSpec(
        id=name, description=f"plug-in {name}", feature_dim=int(out[0].numel()), flops_per_image=flops,
        params=sum(p.numel() for p in module.parameters()), source="plugin",
        factory=lambda: call_factory(name, factory), input_size=input_size,
        frame_size=round(input_size / spec_kwargs.get("crop_fraction", 224 / 256)), **spec_kwargs,
    )


def call_factory(name: str, factory) -> torch.nn.Module:
    try:
        module = factory()
    except Exception as exc:
        raise PluginError(f"encoder plug-in {name!r} failed to build: {exc}") from None
    if not isinstance(module, torch.nn.Module):
        raise PluginError(f"encoder plug-in {name!r} returned {type(module).__name__}, not a torch.nn.Module")
    return module.eval()
