import sys
import textwrap

import numpy as np
import pytest

from rrl_bench.encoders import PluginError, UnknownEncoderError, build_encoder, describe_all
from rrl_bench.bench.encoders import command as bench
from rrl_bench.encoders.plugins import ENTRY_POINT_GROUP

PLUGIN = textwrap.dedent('''
    import torch

    def tiny_encoder():
        """A user's encoder: 48 px input, 16-d features."""
        net = torch.nn.Sequential(torch.nn.Conv2d(3, 16, 3, 2), torch.nn.ReLU(),
                                  torch.nn.AdaptiveAvgPool2d(1), torch.nn.Flatten())
        net.input_size = 48
        return net

    def not_a_module():
        return 42
''')


@pytest.fixture
def plugin_module(tmp_path, monkeypatch):
    (tmp_path / "my_encoders.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "my_encoders"
    sys.modules.pop("my_encoders", None)


@pytest.fixture
def entry_point(plugin_module, tmp_path, monkeypatch):
    """An installed distribution advertising the plug-in (a real dist-info importlib.metadata finds)."""
    dist = tmp_path / "my_encoders-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-encoders\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\ntiny = my_encoders:tiny_encoder\n")
    return "tiny"


def check_end_to_end(name):
    enc = build_encoder(name, weights="imagenet")  # "imagenet" = the factory's own weights for plug-ins
    assert enc.weights_id["weights"] == "plugin" and len(enc.weights_id["sha256"]) == 64
    assert enc.feature_dim == 16 and enc.input_size == 48
    assert not any(p.requires_grad for p in enc.module.parameters())
    feats = enc.encode(np.random.default_rng(0).integers(0, 256, (4, 2, 60, 60, 3), dtype=np.uint8))
    assert feats.shape == (4, 2, 16) and feats.dtype == np.float32
    return enc


def test_module_function_plugin(plugin_module):
    check_end_to_end(f"{plugin_module}:tiny_encoder")


def test_entry_point_plugin_listed_and_used(entry_point):
    assert any(r["id"] == "tiny" and r["source"] == "plugin" for r in describe_all())
    enc = check_end_to_end(entry_point)
    random_a = build_encoder(entry_point, weights="random", seed=5)
    random_b = build_encoder(entry_point, weights="random", seed=5)
    assert random_a.weights_id["weights"] == "random"
    assert random_a.weights_id["sha256"] == random_b.weights_id["sha256"] != enc.weights_id["sha256"]


def test_plugin_runs_in_the_bench(entry_point):
    from click.testing import CliRunner

    result = CliRunner().invoke(bench, ["--encoder", entry_point, "--batch", "2", "--repeats", "1", "--json"])
    assert result.exit_code == 0, result.output
    assert "tiny" in result.output and '"x_vs_1"' in result.output


@pytest.mark.parametrize("name, error, match", [
    ("nowhere_module:f", PluginError, "cannot load encoder plug-in"),
    ("my_encoders:missing", PluginError, "cannot load encoder plug-in"),
    ("my_encoders:not_a_module", PluginError, "not a torch.nn.Module"),
    ("no-such-encoder", UnknownEncoderError, "unknown encoder"),
])
def test_bad_plugins(plugin_module, name, error, match):
    with pytest.raises(error, match=match) as info:
        build_encoder(name)
    assert "\n" not in str(info.value)
