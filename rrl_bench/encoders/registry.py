"""The encoder registry: built-in specs plus plug-ins found by entry point or `module:function`."""
from __future__ import annotations

from rrl_bench.encoders import plugins
from rrl_bench.encoders.backbones import BACKBONES
from rrl_bench.encoders.efficientnet import SPEC as EFFICIENTNET_LITE0
from rrl_bench.encoders.errors import UnknownEncoderError
from rrl_bench.encoders.spec import EncoderSpec
from rrl_bench.encoders.vae import IMAGE_SIZE, LATENT_DIM, ConvVAE

VAE = EncoderSpec(
    id="vae", description="RRL(VAE): conv VAE trained on task images (paper recipe), posterior mean as features",
    feature_dim=LATENT_DIM, flops_per_image=74_448_896, params=8_726_851, source="vae", factory=ConvVAE,
    input_size=IMAGE_SIZE, frame_size=IMAGE_SIZE, crop_fraction=1.0, mean=(0.0, 0.0, 0.0), std=(1.0, 1.0, 1.0),
    weight_choices=("random", "PATH"),
)

# The ImageNet encoders, then the VAE. `bench encoders` times the ImageNet ones by default.
IMAGENET_ENCODERS: dict[str, EncoderSpec] = {**BACKBONES, EFFICIENTNET_LITE0.id: EFFICIENTNET_LITE0}
ENCODERS: dict[str, EncoderSpec] = {**IMAGENET_ENCODERS, VAE.id: VAE}
DEFAULT_ENCODER = "resnet34"


def describe_all() -> list[dict]:
    """Built-ins, then installed entry-point plug-ins (not imported: listing must stay cheap)."""
    rows = [spec.describe() for spec in ENCODERS.values()]
    for name, ep in sorted(plugins.entry_points().items()):
        if name not in ENCODERS:
            rows.append({"id": name, "description": f"plug-in (entry point {ep.value})", "source": "plugin"})
    return rows


def resolve(name: str):
    """(spec, factory): factory is None for built-ins, the user's callable for plug-ins."""
    if name in ENCODERS:
        return ENCODERS[name], None
    factory = plugins.load_factory(name)
    if factory is None:
        installed = sorted(plugins.entry_points())
        raise UnknownEncoderError(
            f"unknown encoder {name!r}; built-in: {', '.join(ENCODERS)}"
            + (f"; plug-ins: {', '.join(installed)}" if installed else "")
            + "; or give a plug-in as module:function")
    return None, factory
