"""torchvision ImageNet weights: fetched in preflight when absent, never with --offline; per-encoder choices."""
import urllib.error

import pytest
import torch
from click.testing import CliRunner

from rrl_bench.run import preflight
from rrl_bench.cli import main
from rrl_bench.encoders import ENCODERS, EncoderError, WeightsMissingError
from rrl_bench.encoders import weights as W
from rrl_bench.run.executor import expand
from rrl_bench.run.suites import load_suite, validate_suite

URL = "https://download.pytorch.org/models/resnet34-b627a593.pth"
SUITE = """name = "needs-resnet34"
profile = "smoke"
tasks = ["adroit/door"]
methods = ["RRL", "RRL(EfficientNet-Lite0)", "DAPG(State)"]
seeds = [0]
conditions = ["clean"]
"""


@pytest.fixture
def no_work(monkeypatch):
    """The suite must never start: run_suite fails the test if it is reached."""
    import rrl_bench.run.executor

    def refuse(*args, **kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(rrl_bench.run.executor, "run_suite", refuse)


def _run(tmp_path, *args, env=None):
    suite = tmp_path / "needs-resnet34.toml"
    suite.write_text(SUITE)
    store = tmp_path / "store"
    result = CliRunner().invoke(main, ["run", "--suite", str(suite), "--store", str(store), "--quiet", *args],
                                env=env)
    return result, store


def _one_line_error(result, torch_home):
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    line = lines[0]
    folder = torch_home / "hub" / "checkpoints"
    for part in ("resnet34-b627a593.pth", URL, str(folder), "efficientnet_lite0", "--encoder-weights resnet34=random"):
        assert part in line, part
    assert not (folder / "resnet34-b627a593.pth").exists()
    return line


@pytest.mark.parametrize("how", ["flag", "env"])
def test_offline_never_downloads_and_stops_in_one_line(tmp_path, torch_home, no_download, no_work, how):
    args, env = (["--offline"], None) if how == "flag" else ([], {"RRL_BENCH_OFFLINE": "1"})
    result, store = _run(tmp_path, *args, env=env)
    line = _one_line_error(result, torch_home)
    assert "downloads are off" in line
    assert not store.exists()


def test_failed_download_stops_before_work_in_one_line(tmp_path, torch_home, no_work, monkeypatch):
    """torchvision's weights API and torch.hub run for real; only the connection fails (as on this machine)."""
    calls = []

    def offline_urlopen(*args, **kwargs):
        calls.append(args)
        raise urllib.error.URLError("[Errno -2] Name or service not known")

    monkeypatch.setattr(torch.hub, "urlopen", offline_urlopen)
    monkeypatch.delenv("RRL_BENCH_OFFLINE", raising=False)
    result, store = _run(tmp_path)
    line = _one_line_error(result, torch_home)
    assert calls, "the download was not tried"
    assert "the download failed (URLError" in line and "Name or service not known" in line
    assert not store.exists()


def test_download_happens_in_preflight_and_fills_the_cache(torch_home, monkeypatch):
    fetched = []

    def fake_download(spec):  # what torchvision's get_state_dict leaves behind: the file in the hub cache
        fetched.append(spec.id)
        path = W.imagenet_file(spec)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({}, path)

    monkeypatch.setattr(W, "download_imagenet", fake_download)
    monkeypatch.delenv("RRL_BENCH_OFFLINE", raising=False)
    suite = validate_suite({"name": "s", "profile": "smoke", "tasks": ["adroit/door"], "methods": ["RRL"],
                            "seeds": [0], "conditions": ["clean"]}, "mem")
    preflight.check(suite, "imagenet", "local")
    assert fetched == ["resnet34"] and W.imagenet_file(ENCODERS["resnet34"]).is_file()
    preflight.check(suite, "imagenet", "local")  # now cached: no second download
    assert fetched == ["resnet34"]


def test_smoke_suite_as_typed_needs_no_download(torch_home, no_download):
    preflight.check(load_suite("smoke"), "imagenet", "local", offline=True)


def test_main_suite_offline_runs_with_resnet34_random_only(torch_home, no_download):
    suite = load_suite("adroit-distractors", "smoke")
    preflight.check(suite, "resnet34=random", "local", offline=True)
    with pytest.raises(WeightsMissingError, match="resnet34-b627a593.pth"):
        preflight.check(suite, "imagenet", "local", offline=True)
    weights = {s.method: s.encoder_weights for s in expand(suite, "resnet34=random")}
    assert weights["RRL"] == "random" and weights["RRL(EfficientNet-Lite0)"] == "imagenet"
    assert weights["DAPG(State)"] == weights["FERM"] == "none"


@pytest.mark.parametrize("option, default, overrides", [
    ("imagenet", "imagenet", {}),
    ("random", "random", {}),
    ("resnet34=random", "imagenet", {"resnet34": "random"}),
    ("random, efficientnet_lite0=imagenet", "random", {"efficientnet_lite0": "imagenet"}),
])
def test_per_encoder_choices(option, default, overrides):
    assert W.parse_option(option) == (default, overrides)
    for name in ("resnet34", "efficientnet_lite0"):
        assert W.weights_for(option, name) == overrides.get(name, default)


def test_an_existing_path_with_equals_is_a_path(tmp_path):
    path = tmp_path / "a=b.pt"
    path.write_bytes(b"")
    assert W.parse_option(str(path)) == (str(path), {})


@pytest.mark.parametrize("option", ["random,imagenet,resnet34=random", "=random", "resnet34=", "resnet34=a,resnet34=b"])
def test_malformed_per_encoder_choices_are_one_line(option):
    with pytest.raises(EncoderError, match="--encoder-weights") as info:
        W.parse_option(option)
    assert "\n" not in str(info.value)


def test_choices_for_encoders_the_suite_does_not_use_are_refused():
    with pytest.raises(ValueError, match="names resnet50, which no method of suite 'smoke' uses"):
        preflight.check(load_suite("smoke"), "resnet50=random", "local", offline=True)
