"""`store migrate` on a store built by hand: a run that matches today's code is re-keyed (its
records stamped, results.json rewritten); one trained under another config is marked stale."""
import json

from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.core.conditions import eval_seeds
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.run.identity import resolve
from rrl_bench.util.files import atomic_write_json


def _run(store: RunStore, spec: RunSpec, config: dict, records: dict) -> None:
    run_dir = store.begin(spec)
    store.set_status(spec, "done")
    atomic_write_json(run_dir / "provenance.json", {"algorithm": "npg", "config": config, "encoder": None,
                                                    "weights": None, "demos": None})
    (run_dir / "train").mkdir()
    (run_dir / "train" / "curve.csv").write_text("iteration,success\n0,0\n")
    for condition, params in records.items():
        seeds = eval_seeds(len(params))
        atomic_write_json(store.eval_path(spec, condition), {
            "condition": condition, "n_episodes": len(seeds), "metric": "success", "success_rate": 0.0,
            "mean_return": 0.0, "episodes": [{"seed": s, "return": 0.0, "success": False, "condition_params": p}
                                             for s, p in zip(seeds, params)]})


def test_migrate_rekeys_a_matching_run_and_marks_a_changed_one_stale(tmp_path):
    from rrl_bench.envs.factory import make

    store = RunStore(tmp_path)
    task, seeds = "adroit/door", eval_seeds(2)
    env = make(task, condition="light-position", pixels=False)
    try:
        draws = [json.loads(json.dumps(env.reset(seed=s)[1]["condition_params"])) for s in seeds]
    finally:
        env.close()
    config = resolve(task, "NPG(State)", 0, "smoke", "none")["config"]
    good = RunSpec(task, "NPG(State)", 0, "smoke", "none", "0.1.0")
    _run(store, good, config, {"clean": [{}, {}], "light-position": draws,
                               "object-color": [{"object_color": {"slots": []}}] * 2})  # drawn by another preset
    changed = RunSpec(task, "NPG(State)", 1, "smoke", "none", "0.1.0")
    _run(store, changed, {**config, "trajectories": config["trajectories"] + 196}, {"clean": [{}, {}]})
    suite = tmp_path / "suite-smoke"
    atomic_write_json(suite / "results.json", {"suite": "suite", "runs": [
        {"run_id": s.run_id, **json.loads(s.canonical()), "status": "done",
         "curve": f"_store/{s.run_id}/train/curve.csv", "conditions": {"clean": {"score": 0.0}}}
        for s in (good, changed)]})

    out = CliRunner().invoke(main, ["store", "migrate", str(tmp_path)])
    assert out.exit_code == 0, out.output
    stale_line = f"stale {changed.run_id} {changed.label}: config.trajectories {config['trajectories'] + 196} -> " \
                 f"{config['trajectories']}"
    assert stale_line in out.output
    assert out.output.strip().splitlines()[-1].startswith("re-keyed 1, stale 1")

    # the matching run: under its new id, with identity.json and stamped records
    assert not store.run_dir(good).exists()
    (new_dir,) = [d for d in (tmp_path / "_store").iterdir() if d.name != changed.run_id]
    spec = json.loads((new_dir / "spec.json").read_text())
    assert RunSpec(**spec).run_id == new_dir.name and spec["identity"]
    assert json.loads((new_dir / "identity.json").read_text()) == resolve(task, "NPG(State)", 0, "smoke", "none")
    for c in ("clean", "light-position"):
        rec = json.loads((new_dir / "eval" / f"{c}.json").read_text())
        assert rec["episode_seeds"] == seeds and len(rec["condition_key"]) == 16
    assert not (new_dir / "eval" / "object-color.json").exists()  # its draws are not today's: set aside
    assert [p.name.split(".")[0] for p in (new_dir / "eval" / "stale").iterdir()] == ["object-color"]

    # the changed run: where it was, stale with its reason, nothing removed
    status = json.loads((store.run_dir(changed) / "status.json").read_text())
    assert status["state"] == "stale" and status["stale_reason"].startswith("config.trajectories")
    assert (store.run_dir(changed) / "eval" / "clean.json").exists()

    runs = json.loads((suite / "results.json").read_text())["runs"]
    assert runs[0]["run_id"] == new_dir.name and runs[0]["curve"] == f"_store/{new_dir.name}/train/curve.csv"
    assert runs[0]["conditions"]["clean"]["condition_key"] and runs[1]["status"] == "stale"

    again = CliRunner().invoke(main, ["store", "migrate", str(tmp_path)])  # a second pass changes nothing
    assert again.exit_code == 0 and stale_line in again.output and "re-keyed 0, stale 1 (already keyed 1" in again.output


def test_rename_moves_a_run_whose_setting_became_a_method_of_its_own(tmp_path):
    """A door DAPG(State) run on the human demos (door's default before its expert set) no
    longer matches DAPG(State); with --rename it becomes DAPG(State, human demos)'s run.
    The run is a checked-in reference run, put back as it was before migration."""
    import json
    import shutil
    from pathlib import Path

    from rrl_bench.core.store import RunSpec
    from rrl_bench.run.migrate import migrate_store

    reference = Path(__file__).resolve().parents[2] / "reports" / "reference" / "_store"
    run_dir = next(p for p in sorted(reference.iterdir()) if (p / "spec.json").is_file()
                   and json.loads((p / "spec.json").read_text())["method"] == "DAPG(State, human demos)")
    # The migrated files: the run itself, or, once it was retrained with its policy kept, the
    # copy `store import` set aside under superseded/.
    src = next(d for d in [run_dir, *sorted((run_dir / "superseded").glob("*"))]
               if "migrated_from" in json.loads((d / "status.json").read_text()))
    fields = json.loads((src / "spec.json").read_text())
    old = RunSpec(fields["task"], "DAPG(State)", fields["seed"], fields["profile"], fields["encoder_weights"],
                  fields["code_version"])
    assert old.run_id == json.loads((src / "status.json").read_text())["migrated_from"]
    run = tmp_path / "_store" / old.run_id
    shutil.copytree(src, run)
    (run / "identity.json").unlink()
    (run / "spec.json").write_text(old.canonical())
    (run / "status.json").write_text(json.dumps({"state": "done"}))
    plain = migrate_store(tmp_path, echo=lambda line: None)
    assert list(plain.stale) == [old.run_id] and "demos" in plain.stale[old.run_id]  # not DAPG(State)'s inputs now
    (run / "status.json").write_text(json.dumps({"state": "done"}))
    renamed = migrate_store(tmp_path, echo=lambda line: None, renames={"DAPG(State)": "DAPG(State, human demos)"})
    assert renamed.rekeyed == {old.run_id: run_dir.name}  # the very id the reference store gave it
