import json

import pytest

from rrl_bench.run import shared_inputs as si
from rrl_bench.algos.dapg.config import config_for as dapg_config
from rrl_bench.demos.generate import DEMO_SEED
from rrl_bench.core.store import RunSpec, RunStore

QUICK_N = dapg_config("quick", "adroit/door", pixels=True).n_demos


def spec(task, method, profile="quick", weights="random"):
    return RunSpec(task, method, 0, profile, weights, "0")


def test_each_method_names_what_it_shares():
    assert si.shared_inputs(spec("adroit/door", "random")) == []
    assert si.shared_inputs(spec("adroit/door", "NPG(State)")) == []
    assert si.shared_inputs(spec("adroit/door", "DAPG(State)")) == [
        si.DemoSetInput("adroit/door", dapg_config("quick", "adroit/door", pixels=False).n_demos)]
    assert si.shared_inputs(spec("adroit/door", "RRL(VAE)")) == [si.DemoSetInput("adroit/door", QUICK_N),
                                                                  si.VAEInput("adroit/door", "quick")]
    assert si.shared_inputs(spec("adroit/door", "FERM"))[0].task == "adroit/door"
    assert si.shared_inputs(spec("dmc/cartpole-swingup", "FERM")) == []  # no DMC demos
    assert si.shared_inputs(spec("dmc/cartpole-swingup", "RRL(VAE)")) == [si.VAEInput("dmc/cartpole-swingup",
                                                                                       "quick")]


def test_prepare_builds_each_input_once_demos_first(tmp_path, monkeypatch):
    built = []
    monkeypatch.setattr(si.DemoSetInput, "build", lambda self, root, workers, progress=True: built.append(self))
    monkeypatch.setattr(si.VAEInput, "build", lambda self, root, workers, progress=True: built.append(self))
    specs = [spec("adroit/door", m) for m in ("RRL(VAE)", "RRL", "DAPG(State)", "FERM")] + \
        [spec("adroit/door", "RRL", weights="imagenet"), spec("adroit/hammer", "RRL")]
    needs = si.prepare(specs, tmp_path, progress=False)
    assert built == needs and len(built) == len(set(built))  # each once
    assert {n.task for n in built} == {"adroit/door", "adroit/hammer"}
    first_vae = next(i for i, n in enumerate(built) if isinstance(n, si.VAEInput))
    assert all(isinstance(n, si.DemoSetInput) for n in built[:first_vae])


def test_prepare_writes_the_demo_set_the_run_reads(tmp_path, monkeypatch):
    """The driver-built set lands in <store>/_demos under the name the run's get_demos looks for."""
    from rrl_bench.demos.generate import GenerateConfig, cache_filename

    monkeypatch.setattr("rrl_bench.demos.generate.CHECKED_IN_DIR", tmp_path / "none")  # build, do not reuse

    [need] = si.prepare([spec("mjrl/reacher", "FERM", profile="smoke")], tmp_path, progress=False)
    path = tmp_path / "_demos" / cache_filename(GenerateConfig("mjrl/reacher", need.n, seed=DEMO_SEED))
    assert path.is_file()
    mtime = path.stat().st_mtime_ns
    si.prepare([spec("mjrl/reacher", "FERM", profile="smoke")], tmp_path, progress=False)
    assert path.stat().st_mtime_ns == mtime  # found, not rebuilt


@pytest.mark.ci  # ~20-50 s (worker start-ups, training); .ci/run runs it on every landing
def test_prepare_trains_vaes_in_parallel_workers_into_the_store(tmp_path):
    specs = [spec(t, "RRL(VAE)", profile="smoke") for t in ("mjrl/reacher", "dmc/cartpole-swingup")]
    needs = si.prepare(specs, tmp_path, workers=2, progress=False)
    assert [type(n).__name__ for n in needs] == ["DemoSetInput", "VAEInput", "VAEInput"]
    entries = sorted(p.parent for p in (tmp_path / "_vae").glob("*/meta.json"))
    assert len(entries) == 2 and all((e / "weights.pt").is_file() for e in entries)
    # what a run then asks for is exactly what was built: found, not trained again
    from rrl_bench.algos.dapg.vae_encoder import vae_entry
    from rrl_bench.core.profiles import PROFILES
    from rrl_bench.tasks import get_task

    assert vae_entry(get_task("mjrl/reacher"), PROFILES["smoke"], RunStore(tmp_path)) in entries
    # and the run's provenance names that entry relative to the store, with what building it cost
    from rrl_bench.core.context import RunContext
    from rrl_bench.algos.dapg.vae_encoder import vae_for_run
    from rrl_bench.core.methods import get_method

    run = RunSpec("mjrl/reacher", "RRL(VAE)", 0, "smoke", "imagenet", "test")
    ctx = RunContext(run, get_method(run.method), get_task(run.task), PROFILES["smoke"], tmp_path / "_store" / "r")
    described = vae_for_run(ctx).describe()
    entry = vae_entry(get_task("mjrl/reacher"), PROFILES["smoke"], RunStore(tmp_path))
    meta = json.loads((entry / "meta.json").read_text())
    assert described["source"] == f"_vae/{entry.name}/weights.pt"
    assert described["vae"]["entry"] == f"_vae/{entry.name}" and described["vae"]["n_images"] == 200
    assert described["vae"]["collect_s"] == meta["collect_s"] > 0 and described["vae"]["train_s"] == meta["train_s"] > 0
    assert described["vae"]["weights_sha256"] == described["sha256"]
