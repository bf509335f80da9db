import json

import pytest
from click.testing import CliRunner

from rrl_bench.bench.encoders import command, parse_batches


def test_bench_json_reports_throughput_and_batching_ratio():
    args = ["--encoder", "shufflenet_v2_x1_0", "--encoder", "vae", "--encoder-weights", "random",
            "--batch", "4,2", "--repeats", "2", "--input-size", "32", "--json"]
    result = CliRunner().invoke(command, args)
    assert result.exit_code == 0, result.output
    doc = json.loads(result.output)
    rows = {(r["encoder"], r["batch"]): r for r in doc["results"]}
    assert set(rows) == {(e, b) for e in ("shufflenet_v2_x1_0", "vae") for b in (1, 2, 4)}
    assert rows[("shufflenet_v2_x1_0", 4)]["frame_size"] == 37 and rows[("vae", 4)]["input_size"] == 64
    for r in rows.values():
        assert r["weights"] == "random" and r["images_per_s"] > 0
        assert r["x_vs_1"] == pytest.approx(r["images_per_s"] / rows[(r["encoder"], 1)]["images_per_s"])
    assert doc["machine"]["device"] == "cpu" and doc["machine"]["repeats"] == 2


def test_bench_table():
    result = CliRunner().invoke(command, ["--encoder", "resnet18", "--encoder-weights", "random", "--batch", "2",
                                          "--repeats", "1", "--input-size", "32"])
    assert result.exit_code == 0, result.output
    assert "images/s" in result.output and "resnet18" in result.output


def test_bench_fails_before_work_when_imagenet_weights_are_missing(torch_home, no_download):
    result = CliRunner().invoke(command, ["--encoder", "resnet34", "--offline"])
    assert result.exit_code == 1
    assert result.output.count("\n") == 1 and "resnet34-b627a593.pth" in result.output


def test_bench_several_input_sizes_and_installed_imagenet_weights(no_download):
    args = ["--encoder", "efficientnet_lite0", "--encoder", "shufflenet_v2_x1_0", "--encoder", "vae",
            "--encoder-weights", "shufflenet_v2_x1_0=random,vae=random", "--batch", "2", "--repeats", "1",
            "--input-size", "32,48", "--json", "--offline"]
    result = CliRunner().invoke(command, args)
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)["results"]
    got = {(r["encoder"], r["input_size"], r["batch"]): r["weights"] for r in rows}
    assert got == {**{(e, s, b): w for e, w in (("efficientnet_lite0", "imagenet"), ("shufflenet_v2_x1_0", "random"))
                      for s in (32, 48) for b in (1, 2)}, ("vae", 64, 1): "random", ("vae", 64, 2): "random"}


def test_default_encoders_are_every_imagenet_encoder():
    from rrl_bench.encoders.registry import IMAGENET_ENCODERS

    assert "efficientnet_lite0" in IMAGENET_ENCODERS and "vae" not in IMAGENET_ENCODERS


@pytest.mark.parametrize("text", ["", "8,a", "15"])
def test_bad_input_sizes(text):
    import click

    from rrl_bench.bench.encoders import parse_sizes

    with pytest.raises(click.BadParameter):
        parse_sizes(text)


@pytest.mark.parametrize("text", ["", "0,2", "a"])
def test_bad_batch_lists(text):
    import click

    with pytest.raises(click.BadParameter):
        parse_batches(text)
