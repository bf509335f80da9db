import os

import pytest

from rrl_bench.run.executor import parse_workers


def test_workers_auto_is_one_per_core_at_most():
    n = parse_workers("auto")
    assert 1 <= n <= (os.cpu_count() or 1)
    assert parse_workers("3") == 3 and parse_workers(2) == 2


@pytest.mark.parametrize("bad", ["0", "-1", "two", ""])
def test_workers_rejects_what_is_not_a_positive_count(bad):
    with pytest.raises(ValueError, match="--workers"):
        parse_workers(bad)


def test_collect_only_writes_results_from_the_store_and_trains_nothing(tmp_path, monkeypatch):
    import json

    from rrl_bench.run import executor
    from rrl_bench.run.suites import load_suite

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\nmethods = ["random"]\n'
                          'seeds = [0, 1]\nconditions = ["clean"]\n')
    suite = load_suite(str(suite_file))
    executor.run_suite(suite, tmp_path / "runs", progress=False)  # both runs done
    monkeypatch.setattr(executor, "run_one", lambda *a, **k: pytest.fail("collect-only trained a run"))
    wider = tmp_path / "w.toml"
    wider.write_text(suite_file.read_text().replace("seeds = [0, 1]", "seeds = [0, 1, 2]"))
    out = executor.run_suite(load_suite(str(wider)), tmp_path / "runs", progress=False, collect_only=True)
    runs = json.loads(out.read_text())["runs"]
    assert [r["status"] for r in runs] == ["done", "done", "new"] and json.loads(out.read_text())["runs_executed"] == 0


def test_run_with_a_seed_and_method_trains_only_that_run_and_results_list_the_whole_suite(tmp_path):
    import json

    from click.testing import CliRunner

    from rrl_bench.cli import main

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\nmethods = ["random", "NPG(State)"]\n'
                          'seeds = [0, 1]\nconditions = ["clean"]\neval_episodes = 1\n')
    store = tmp_path / "runs"
    out = CliRunner().invoke(main, ["run", "--suite", str(suite_file), "--store", str(store), "--method", "random",
                                    "--seed", "1", "--no-report", "--quiet", "--workers", "1"])
    assert out.exit_code == 0, out.output
    runs = json.loads((store / "s-smoke" / "results.json").read_text())["runs"]
    assert [(r["method"], r["seed"], r["status"]) for r in runs] == [
        ("random", 0, "new"), ("random", 1, "done"), ("NPG(State)", 0, "new"), ("NPG(State)", 1, "new")]
    bad = CliRunner().invoke(main, ["run", "--suite", str(suite_file), "--store", str(store), "--seed", "7"])
    assert bad.exit_code == 2 and "seed 7 is not in suite s (its seeds: 0, 1)" in bad.output


def test_a_run_records_the_machine_it_trained_on_and_the_cost_row_names_it(tmp_path):
    import json
    import os

    from rrl_bench.run import executor, runner
    from rrl_bench.report.cost import suite_costs
    from rrl_bench.run.suites import load_suite

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\nmethods = ["random"]\n'
                          'seeds = [0]\nconditions = ["clean"]\neval_episodes = 1\n')
    results = json.loads(executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False).read_text())
    (run,) = results["runs"]
    m = run["provenance"]["machine"]
    assert m["cpu"] == runner.cpu_model() and m["cpu"] and m["cores"] == os.cpu_count() and m["torch_threads"] >= 1
    assert run["provenance"]["device"] == "cpu"  # a method whose own provenance does not name its device
    results["provenance"]["device"] = "the collecting machine"  # a run made elsewhere keeps its own cpu
    assert [c.device for c in suite_costs(results, tmp_path / "runs")] == [f"cpu on {m['cpu']}"]


def test_a_sweep_added_to_a_finished_run_evaluates_without_retraining(tmp_path):
    import json

    from rrl_bench.run import executor
    from rrl_bench.run.suites import load_suite

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\nmethods = ["DAPG(State)"]\n'
                          'seeds = [0]\nconditions = ["clean"]\neval_episodes = 2\n')
    executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False)
    (run_dir,) = (tmp_path / "runs" / "_store").iterdir()
    kept = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in (run_dir / "train" / "final.pt", run_dir / "eval" / "clean.json",
                                                                  run_dir / "provenance.json")}
    trained = json.loads((run_dir / "status.json").read_text())
    suite_file.write_text(suite_file.read_text() + 'sweep = {factor = "sensor-noise", levels = [0, 0.5, 1]}\n')
    out = executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False)
    for p, (mtime, data) in kept.items():  # training, its provenance and the clean evaluation reused, untouched
        assert p.stat().st_mtime_ns == mtime and p.read_bytes() == data, p.name
    status = json.loads((run_dir / "status.json").read_text())  # the training's times stand
    assert {k: status[k] for k in ("started", "finished", "last_train_seconds")} == {
        k: trained[k] for k in ("started", "finished", "last_train_seconds")} and status["evaluated"] > trained["finished"]
    (run,) = json.loads(out.read_text())["runs"]
    assert list(run["conditions"]) == ["clean", "sensor-noise@0", "sensor-noise@0.5", "sensor-noise@1"]
    seeds = {c: [e["seed"] for e in r["episodes"]] for c, r in run["conditions"].items()}
    assert len({tuple(s) for s in seeds.values()}) == 1  # every level on the same episode seeds
    level0 = run["conditions"]["sensor-noise@0"]  # strength 0 does nothing
    assert [e["return"] for e in level0["episodes"]] == [e["return"] for e in run["conditions"]["clean"]["episodes"]]


def test_a_finished_run_without_training_files_is_evaluated_from_its_policy_or_refused(tmp_path, monkeypatch):
    import json
    import shutil

    from rrl_bench.run import executor, runner
    from rrl_bench.run.suites import load_suite

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\nmethods = ["DAPG(State)"]\n'
                          'seeds = [0]\nconditions = ["clean"]\neval_episodes = 2\n')
    executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False)
    (run_dir,) = (tmp_path / "runs" / "_store").iterdir()
    curve = (run_dir / "train" / "curve.csv").read_text()
    for p in (run_dir / "train").iterdir():  # a committed store keeps the curve and the policy only
        if p.name != "curve.csv":
            shutil.rmtree(p) if p.is_dir() else p.unlink()
    monkeypatch.setattr(runner, "trainer_for", lambda m: pytest.fail("a finished run was trained again"))
    suite_file.write_text(suite_file.read_text().replace('["clean"]', '["clean", "sensor-noise"]'))
    (run,) = json.loads(executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False)
                        .read_text())["runs"]
    assert list(run["conditions"]) == ["clean", "sensor-noise"] and (run_dir / "train" / "curve.csv").read_text() == curve

    (run_dir / "policy.safetensors").unlink()  # a run trained before policies were kept
    suite_file.write_text(suite_file.read_text().replace('"sensor-noise"]', '"sensor-noise", "object-color"]'))
    results = json.loads(executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False).read_text())
    (err,) = results["failures"].values()
    assert "finished before policies were kept" in err and "store import" in err
    assert json.loads((run_dir / "status.json").read_text())["state"] == "done"


def test_a_run_that_failed_once_keeps_both_training_segments_and_their_total(tmp_path, monkeypatch):
    import json

    from rrl_bench.run import executor, runner
    from rrl_bench.run.suites import load_suite

    suite_file = tmp_path / "s.toml"
    suite_file.write_text('name = "s"\nprofile = "smoke"\ntasks = ["mjrl/reacher"]\nmethods = ["DAPG(State)"]\n'
                          'seeds = [0]\nconditions = ["clean"]\neval_episodes = 1\n')
    real = runner.trainer_for

    def dies(method):
        def train(ctx):
            import time

            time.sleep(0.05)
            raise RuntimeError("killed")
        return train

    monkeypatch.setattr(runner, "trainer_for", dies)
    first = json.loads(executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False).read_text())
    assert "killed" in next(iter(first["failures"].values()))
    monkeypatch.setattr(runner, "trainer_for", real)
    executor.run_suite(load_suite(str(suite_file)), tmp_path / "runs", progress=False)
    (run_dir,) = (tmp_path / "runs" / "_store").iterdir()
    segments = json.loads((run_dir / "train" / "segments.json").read_text())
    assert [s["outcome"] for s in segments] == ["failed", "trained"] and segments[0]["seconds"] >= 0.05
    assert json.loads((run_dir / "provenance.json").read_text())["segments"] == segments
    status = json.loads((run_dir / "status.json").read_text())
    assert status["last_train_seconds"] < status["train_seconds"]
    assert abs(status["train_seconds"] - sum(s["seconds"] for s in segments)) < 1e-3
