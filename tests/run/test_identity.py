"""Run identity: what changes a result is in the run id, what only describes a run is not;
evaluation records know the condition they were evaluated under."""
import copy
import json

import pytest

from rrl_bench.core.conditions import condition_key, eval_seeds, is_current, stamp
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.run import runner
from rrl_bench.run.identity import identity_hash, resolve, with_identity


def _leaves(value, path=()):
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(value, list) and value:
        for i, v in enumerate(value):
            yield from _leaves(v, (*path, i))
    else:
        yield path, value


def _changed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value + 1
    if value is None:
        return "x"
    if isinstance(value, list):
        return ["x"]
    return f"{value}-other"


@pytest.mark.parametrize("task, method, weights", [("adroit/hammer", "DAPG(State)", "none"),
                                                   ("adroit/door", "RRL(VAE)", "task-trained"),
                                                   ("adroit/door", "FERM", "none")])
def test_every_hashed_field_changes_the_run_id(task, method, weights):
    identity = resolve(task, method, 0, "cpu", weights)
    spec = RunSpec(task, method, 0, "cpu", weights, "0.1.0", identity_hash(identity))
    ids = {spec.run_id}
    leaves = list(_leaves(identity))
    assert len(leaves) > 40  # config, demos, encoder, render settings all resolved
    for path, value in leaves:
        other = copy.deepcopy(identity)
        node = other
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = _changed(value)
        run_id = RunSpec(task, method, 0, "cpu", weights, "0.1.0", identity_hash(other)).run_id
        assert run_id not in ids, f"changing {'.'.join(map(str, path))} left the run id alone"
        ids.add(run_id)


def test_resolved_inputs_not_names():
    door = resolve("adroit/door", "DAPG(State, human demos)", 0, "cpu", "none")
    assert door["demos"]["kind"] == "dataset" and len(door["demos"]["sha256"]) == 64
    assert door["config"]["trajectories"] == 100 and door["horizon"] > 0 and door["cameras"]
    hammer = resolve("adroit/hammer", "DAPG(State)", 0, "cpu", "none")
    assert hammer["demos"]["file"].startswith("adroit_hammer-n25-s0-")
    assert resolve("adroit/hammer", "NPG(State)", 0, "cpu", "none")["demos"] is None
    vae = resolve("adroit/door", "RRL(VAE)", 0, "cpu", "task-trained")["encoder"]
    assert vae["weights"] == "task-trained" and len(vae["vae"]["key"]) == 20
    fixed = resolve("dmc/cartpole-swingup", "Fixed RAD Encoder", 0, "cpu", "none")
    assert fixed["rad_source"]["method"] == "RAD"  # the source run's inputs change this run's result


def test_provenance_only_settings_do_not_change_the_identity(monkeypatch):
    base = resolve("adroit/hammer", "RRL(EfficientNet-Lite0)", 1, "cpu", "imagenet")
    for var, value in [("RRL_BENCH_THREADS", "7"), ("RRL_BENCH_SAMPLER", "overlapped"), ("OMP_NUM_THREADS", "3")]:
        monkeypatch.setenv(var, value)
        assert resolve("adroit/hammer", "RRL(EfficientNet-Lite0)", 1, "cpu", "imagenet") == base


def test_a_spec_without_identity_hashes_as_before():
    spec = RunSpec("adroit/door", "RRL(VAE)", 2, "cpu", "imagenet", "0.1.0")
    assert spec.run_id == "003553ca92b4a889"  # reports/reference/_store/003553ca92b4a889
    assert "identity" not in json.loads(spec.canonical())
    keyed, identity = with_identity(RunSpec("adroit/door", "DAPG(State)", 0, "cpu", "none", "0.1.0"))
    assert keyed.identity == identity_hash(identity) and json.loads(keyed.canonical())["identity"] == keyed.identity


def test_suite_specs_carry_identity_and_label_the_vae_weights():
    from types import SimpleNamespace

    from rrl_bench.run.executor import expand

    suite = SimpleNamespace(tasks=["adroit/door"], methods=["RRL(VAE)", "RRL", "DAPG(State)"], seeds=[0],
                            profile="cpu", defined=())
    specs = expand(suite, "imagenet")
    assert [s.encoder_weights for s in specs] == ["task-trained", "imagenet", "none"]
    assert all(len(s.identity) == 16 for s in specs)


# -- evaluation records ----------------------------------------------------------------------
def _write_preset(folder, high):
    (folder / "dim-light.toml").write_text(
        'description = "a test preset"\n' + "".join(
            f"[{sev}.light_position]\nlow = [-1.0, -1.0, 2.0]\nhigh = [{high}, 0.5, 5.0]\n"
            for sev in ("easy", "medium", "hard")))


@pytest.fixture
def user_preset(tmp_path, monkeypatch):
    from rrl_bench.perturb import CONDITIONS
    from rrl_bench.perturb.presets import ENV_VAR

    folder = tmp_path / "presets"
    folder.mkdir()
    _write_preset(folder, 0.5)
    monkeypatch.setenv(ENV_VAR, str(folder))
    CONDITIONS.reload()
    yield folder
    monkeypatch.delenv(ENV_VAR)
    CONDITIONS.reload()


def test_a_changed_preset_invalidates_only_the_records_that_used_it(tmp_path, user_preset, monkeypatch):
    from rrl_bench.perturb import CONDITIONS

    store = RunStore(tmp_path / "store")
    spec = RunSpec("adroit/door", "DAPG(State)", 0, "smoke", "none")
    calls = []

    def fake_evaluate(agent, task, condition, n, profile, **kwargs):
        calls.append(condition)
        return {"condition": condition, "n_episodes": n, "metric": "success", "success_rate": 50.0,
                "mean_return": 1.0, "episodes": [{"seed": s, "condition_params": {}} for s in eval_seeds(n)]}

    monkeypatch.setattr(runner, "evaluate", fake_evaluate)
    store.begin(spec)
    store.set_status(spec, "done")
    conditions = ["clean", "dim-light", "dim-light@0.5"]
    for c in conditions:
        rec = runner.evaluate_into_store(store, spec, None, c, 3)
        assert rec["condition_key"] == condition_key(c, eval_seeds(3)) and rec["episode_seeds"] == eval_seeds(3)
    assert store.is_done(spec, conditions, 3) and not store.is_done(spec, conditions, 4)
    calls.clear()

    _write_preset(user_preset, 0.9)  # the preset is edited: its id now means other ranges
    CONDITIONS.reload()
    assert not store.is_done(spec, conditions, 3)
    assert is_current(json.loads(store.eval_path(spec, "clean").read_text()), "clean", 3)
    for c in conditions:
        runner.evaluate_into_store(store, spec, None, c, 3)
    assert calls == ["dim-light", "dim-light@0.5"]  # clean's record stands
    stale = sorted(p.name for p in (store.run_dir(spec) / "eval" / "stale").iterdir())
    assert len(stale) == 2 and all(n.startswith("dim-light") for n in stale)  # set aside, never deleted
    assert store.is_done(spec, conditions, 3)


def test_a_record_without_a_key_is_taken_as_it_is(tmp_path):
    store = RunStore(tmp_path)
    spec = RunSpec("adroit/door", "DAPG(State)", 0, "smoke", "none")
    store.begin(spec)
    store.set_status(spec, "done")
    store.eval_path(spec, "clean").parent.mkdir(parents=True)
    store.eval_path(spec, "clean").write_text(json.dumps({"condition": "clean", "n_episodes": 9}))
    assert store.is_done(spec, ["clean"], 3)
    assert runner.evaluate_into_store(store, spec, None, "clean", 3) == {"condition": "clean", "n_episodes": 9}
    assert stamp({"a": 1}, "clean", [1, 2])["episode_seeds"] == [1, 2]


def test_a_fixed_rad_runs_source_is_the_suites_own_rad_run():
    from rrl_bench import __version__
    from rrl_bench.core.store import RunSpec
    from rrl_bench.run.identity import with_identity
    from rrl_bench.run.shared_inputs import RadSourceInput, rad_source_spec, shared_inputs

    fixed = with_identity(RunSpec("dmc/walker-walk", "Fixed RAD Encoder", 1, "smoke", "none", __version__))[0]
    rad = with_identity(RunSpec("dmc/cartpole-swingup", "RAD", 1, "smoke", "none", __version__))[0]
    assert rad_source_spec(fixed) == rad and shared_inputs(fixed) == [RadSourceInput(rad)]


def test_door_runs_on_the_expert_set_and_the_human_variant_on_the_human_set():
    from rrl_bench import __version__
    from rrl_bench.core.store import RunSpec
    from rrl_bench.demos.generate import CHECKED_IN_DIR, DATASETS, GenerateConfig, cache_filename
    from rrl_bench.run.identity import resolve, with_identity

    expert = resolve("adroit/door", "DAPG(State)", 0, "cpu", "none")["demos"]
    human = resolve("adroit/door", "DAPG(State, human demos)", 0, "cpu", "none")["demos"]
    assert expert == {"kind": "expert", "file": cache_filename(GenerateConfig("adroit/door", 25, 0)), "n": 25}
    assert (CHECKED_IN_DIR / expert["file"]).is_file()  # checked in: no run generates it
    assert human["kind"] == "dataset" and human["file"] == DATASETS["adroit/door"]["human"] and len(human["sha256"]) == 64
    # a door run on the old (human) default had the old-style id; neither new run can reuse it
    old = RunSpec("adroit/door", "DAPG(State)", 0, "cpu", "none", __version__)
    ids = {old.run_id, with_identity(old)[0].run_id,
           with_identity(RunSpec("adroit/door", "DAPG(State, human demos)", 0, "cpu", "none", __version__))[0].run_id}
    assert len(ids) == 3


def test_a_suite_that_names_a_demo_set_a_task_lacks_is_one_line(tmp_path):
    import pytest

    from rrl_bench.run.suites import SuiteError, load_suite

    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\nprofile = "smoke"\ntasks = ["adroit/door", "adroit/hammer"]\n'
                    'methods = ["DAPG(State, human demos)"]\nseeds = [0]\nconditions = ["clean"]\n')
    with pytest.raises(SuiteError) as err:
        load_suite(str(path))
    assert "\n" not in str(err.value) and "demo set 'human', which adroit/hammer does not have" in str(err.value)


def test_sensor_records_of_state_policies_are_keyed_apart():
    """Since sensor conditions reach the state's joint entries, a state policy's sensor record made
    before (keyed without it) is stale, while a proprio policy's record and any visual record are not."""
    seeds = eval_seeds(3)
    old = {"condition_key": condition_key("sensor-noise", seeds), "n_episodes": 3}
    assert not is_current(old, "sensor-noise", 3, state_input=True)
    assert is_current(old, "sensor-noise", 3, state_input=False)
    assert condition_key("object-color", seeds, True) == condition_key("object-color", seeds)
    assert condition_key("sensor-dropout", seeds, True) != condition_key("sensor-dropout", seeds)
    from rrl_bench.core.conditions import reads_state

    assert reads_state("DAPG(State)") and reads_state("DAPG(State, equal samples)")
    assert not reads_state("RRL(EfficientNet-Lite0)") and not reads_state("FERM")


def test_collect_leaves_out_a_stale_record_and_says_so(tmp_path):
    store = RunStore(tmp_path)
    spec = RunSpec("adroit/hammer", "DAPG(State)", 0, "smoke", "none", "0.1.0")
    store.begin(spec)
    store.set_status(spec, "done")
    seeds = eval_seeds(2)
    record = {"score": 50.0, "metric": "success", "success_rate": 50.0, "n_episodes": 2, "episodes": []}
    for c in ("clean", "sensor-noise"):  # both keyed as before sensors reached state
        path = store.eval_path(spec, c)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(stamp(record, c, seeds)))
    got = runner.collect(store, spec, ["clean", "sensor-noise"])
    assert list(got["conditions"]) == ["clean"] and got["stale"] == ["sensor-noise"]
    from rrl_bench.report.aggregate import usable_runs

    _, excluded = usable_runs({"runs": [got]})
    assert any("sensor-noise: its record is stale" in e for e in excluded)
