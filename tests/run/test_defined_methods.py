"""Methods from suite files ([[method]] tables) and installed packages (entry points)."""
import json
import sys
from pathlib import Path

import pytest

from rrl_bench.core import methods as M
from rrl_bench.run.executor import expand, run_suite
from rrl_bench.run.identity import spec_identity
from rrl_bench.run.suites import SuiteError, load_suite

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "tiny_encoders"

SUITE = """
name = "byo"
profile = "smoke"
tasks = ["mjrl/reacher"]
methods = {methods}
seeds = [0]
conditions = ["clean"]
"""


def _suite(tmp_path, tables: str, methods='["RRL(mine)"]'):
    path = tmp_path / "suite.toml"
    path.write_text(SUITE.format(methods=methods) + tables)
    return path


def _table(**fields) -> str:
    body = "\n".join(f"{k} = {json.dumps(v) if not isinstance(v, dict) else _inline(v)}" for k, v in fields.items())
    return "\n[[method]]\n" + body + "\n"


def _inline(d: dict) -> str:
    return "{" + ", ".join(f"{k} = {json.dumps(v)}" for k, v in d.items()) + "}"


@pytest.fixture
def tiny_package(tmp_path, monkeypatch):
    """The example plug-in package as if pip-installed: its source and a dist-info with its entry points."""
    site = tmp_path / "site"
    dist = site / "rrl_bench_tiny_encoders-0.1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: rrl-bench-tiny-encoders\nVersion: 0.1.0\n")
    (dist / "entry_points.txt").write_text(
        '[rrl_bench.encoders]\ntiny_cnn = tiny_encoders:tiny_cnn\n\n'
        '[rrl_bench.methods]\nRRL(TinyCNN) = tiny_encoders:RRL_TINY_CNN\n')
    src = str(EXAMPLE / "src")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.syspath_prepend(src)
    monkeypatch.setenv("PYTHONPATH", ":".join([str(site), src]))  # spawned workers and subprocesses
    yield
    M._FROM_PACKAGES.pop("RRL(TinyCNN)", None)
    sys.modules.pop("tiny_encoders", None)


@pytest.fixture(autouse=True)
def _forget_definitions():
    yield
    M._DEFINED.clear()


def test_the_example_package_entry_points_match_its_pyproject():
    # tiny_package mirrors them; a renamed entry point in the example must fail here
    text = (EXAMPLE / "pyproject.toml").read_text()
    assert 'tiny_cnn = "tiny_encoders:tiny_cnn"' in text and '"RRL(TinyCNN)" = "tiny_encoders:RRL_TINY_CNN"' in text


@pytest.mark.parametrize("table, expected", [
    ({"base": "RRL(Nope)"}, "unknown base 'RRL(Nope)'"),
    ({"base": "DAPG(State)", "encoder": "resnet18"}, "base 'DAPG(State)' reads no encoder features"),
    ({"base": "FERM", "options": {"input_scale_floor": 0.1}}, "base 'FERM' takes no option 'input_scale_floor'"),
    ({"base": "RRL", "options": {"input_scale_floor": -1}}, "option 'input_scale_floor' must be a positive number"),
    ({"base": "RRL", "options": {"variant": "rad"}}, "takes no option 'variant' (it takes: input_scale_floor)"),
    ({"base": "RRL", "weights": "x"}, "unknown key 'weights'"),
])
def test_bad_definitions_are_one_line_errors(table, expected):
    with pytest.raises(M.MethodDefinitionError) as err:
        M.derive("RRL(mine)", table)
    assert expected in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("tables, methods, expected", [
    (_table(id="RRL", base="RRL"), '["RRL"]', "'RRL' is a built-in method"),
    (_table(id="RRL(mine)", base="RRL") * 2, None, "'RRL(mine)' is defined twice"),
    (_table(id="RRL(mine)", base="RRL"), '["random"]', "'RRL(mine)' is defined but not in methods"),
    (_table(id="RRL(mine)", base="RRL", encoder="no_such_module:net"), None, "cannot load encoder plug-in"),
    (_table(id="RRL(mine)", base="RRL", encoder="torch.nn:Identity"), None, "it must give features (N, D)"),
])
def test_bad_suite_definitions_name_the_file_and_field(tmp_path, tables, methods, expected):
    path = _suite(tmp_path, tables, methods or '["RRL(mine)"]')
    with pytest.raises(SuiteError) as err:
        load_suite(str(path))
    msg = str(err.value)
    assert msg.startswith(str(path)) and "field 'method'" in msg and expected in msg and "\n" not in msg


def test_a_defined_method_is_its_own_run_and_its_options_change_the_id(tmp_path):
    base = expand(load_suite(str(_suite(tmp_path, "", '["RRL(EfficientNet-Lite0)"]'))), "imagenet")[0]
    same = expand(load_suite(str(_suite(tmp_path, _table(id="RRL(mine)", base="RRL(EfficientNet-Lite0)")))),
                  "imagenet")[0]
    M._DEFINED.clear()
    floored = expand(load_suite(str(_suite(tmp_path, _table(id="RRL(mine)", base="RRL(EfficientNet-Lite0)",
                                                           options={"input_scale_floor": 0.01})))), "imagenet")[0]
    assert len({base.run_id, same.run_id, floored.run_id}) == 3
    record = spec_identity(floored)["method_record"]
    assert record["options"] == {"input_scale_floor": 0.01} and record["encoder"] == "efficientnet_lite0"


def test_one_id_defined_differently_in_one_process_is_refused(tmp_path):
    load_suite_expand = lambda t: expand(load_suite(str(_suite(tmp_path, t))), "imagenet")  # noqa: E731
    load_suite_expand(_table(id="RRL(mine)", base="RRL"))
    with pytest.raises(M.MethodDefinitionError, match="already defined differently"):
        load_suite_expand(_table(id="RRL(mine)", base="RRL(ResNet18)"))


def test_plugin_weights_are_named_by_their_hash_and_a_changed_factory_is_refused(tiny_package, tmp_path, monkeypatch):
    from rrl_bench.encoders import EncoderError, build_encoder
    from rrl_bench.encoders.frozen import plugin_weights_label

    suite = load_suite(str(_suite(tmp_path, _table(id="RRL(mine)", base="RRL", encoder="tiny_cnn"))))
    spec = expand(suite, "imagenet")[0]
    assert spec.encoder_weights == plugin_weights_label("tiny_cnn") and spec.encoder_weights.startswith("plugin:")
    assert spec_identity(spec)["encoder"] == {"id": "tiny_cnn", "weights": spec.encoder_weights}
    build_encoder("tiny_cnn", weights=spec.encoder_weights)  # the weights the run was defined with
    import tiny_encoders
    import torch

    original = tiny_encoders.tiny_cnn

    def retrained():
        net = original()
        with torch.no_grad():
            net[0].bias.add_(1.0)
        return net

    monkeypatch.setattr(tiny_encoders, "tiny_cnn", retrained)
    with pytest.raises(EncoderError, match="its factory changed"):
        build_encoder("tiny_cnn", weights=spec.encoder_weights)


def test_an_installed_package_method_is_listed_and_runs_in_a_suite(tiny_package, tmp_path):
    from click.testing import CliRunner

    from rrl_bench.cli import main

    listed = CliRunner().invoke(main, ["list", "methods", "--json"])
    assert listed.exit_code == 0, listed.output
    rows = {r["id"]: r for r in json.loads(listed.output)}
    assert rows["RRL(TinyCNN)"]["encoder"] == "tiny_cnn" and rows["RRL(TinyCNN)"]["base"] == "RRL(EfficientNet-Lite0)"
    suite = load_suite(str(_suite(tmp_path, "", '["RRL(TinyCNN)"]')))
    assert expand(suite, "imagenet")[0].encoder_weights.startswith("plugin:")


@pytest.mark.slow
def test_suite_defined_plugin_method_trains_in_spawned_workers_and_reports(tiny_package, tmp_path):
    """End to end at the smoke profile on 2 spawned workers: the package's method and a suite-defined
    one with the input-scale floor; results.json carries the definition, so a report in a fresh
    process knows the method. (CI runs the same suite from the installed package in .ci/run.)"""
    suite = load_suite(str(EXAMPLE / "smoke.toml"))
    out = run_suite(suite, str(tmp_path / "store"), workers=2, progress=False)
    results = json.loads(out.read_text())
    assert results["failures"] == {}
    runs = {r["method"]: r for r in results["runs"]}
    assert set(runs) == {"RRL(TinyCNN)", "RRL(TinyCNN, floored)"}
    for run in runs.values():
        assert run["status"] == "done" and set(run["conditions"]) == {"clean", "light-position"}
        assert run["encoder_weights"].startswith("plugin:")
    assert results["defined_methods"]["RRL(TinyCNN, floored)"]["options"] == {"input_scale_floor": 0.01}
