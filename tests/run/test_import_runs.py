"""`store import` on stores built by hand: kept files travel and scratch does not; a rerun
supersedes a run without a policy and keeps the earlier files; another training is left alone."""
import json

from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import atomic_write_json

SPEC = RunSpec("adroit/door", "NPG(State)", 0, "cpu", "none", "0.1.0", identity="0123456789abcdef")


def _run(root, spec=SPEC, policy: bytes | None = b"weights-a", curve="iteration,success\n1,0\n",
         records=("clean", "light-position"), state="done", finished=1.7e9):
    store = RunStore(root)
    run_dir = store.begin(spec)
    atomic_write_json(run_dir / "identity.json", {"config": {}})
    store.set_status(spec, state, finished=finished)
    atomic_write_json(run_dir / "provenance.json", {"algorithm": "npg"})
    (run_dir / "train").mkdir(exist_ok=True)
    (run_dir / "train" / "curve.csv").write_text(curve)
    (run_dir / "train" / "checkpoint.pt").write_bytes(b"scratch")
    if policy is not None:
        (run_dir / "policy.safetensors").write_bytes(policy)
    for c in records:
        atomic_write_json(store.eval_path(spec, c), {"condition": c, "success_rate": 0.5, "from": str(root)})
    return run_dir


def _import(src, dest, *extra):
    return CliRunner().invoke(main, ["store", "import", str(src), "--into", str(dest), *extra])


def _files(run_dir):
    return sorted(p.relative_to(run_dir).as_posix() for p in run_dir.rglob("*") if p.is_file())


def test_a_new_run_arrives_with_its_kept_files_only_and_a_second_import_changes_nothing(tmp_path):
    _run(tmp_path / "src")
    out = _import(tmp_path / "src", tmp_path / "dest")
    assert out.exit_code == 0, out.output
    dest = tmp_path / "dest" / "_store" / SPEC.run_id
    assert _files(dest) == ["eval/clean.json", "eval/light-position.json", "identity.json", "policy.safetensors",
                            "provenance.json", "spec.json", "status.json", "train/curve.csv"]
    assert out.output.strip().splitlines()[-1].startswith("copied 1,")
    before = {f: (dest / f).read_bytes() for f in _files(dest)}
    again = _import(tmp_path / "src", tmp_path / "dest")
    assert again.exit_code == 0 and f"{SPEC.run_id}: already there" in again.output
    assert {f: (dest / f).read_bytes() for f in _files(dest)} == before
    assert not list((tmp_path / "dest" / "_store").glob(".*")), "no temp folder left behind"


def test_records_the_destination_lacks_are_added_and_its_own_are_kept(tmp_path):
    _run(tmp_path / "src", records=("clean", "object-color@0.5"))
    dest = _run(tmp_path / "dest", records=("clean",))
    out = _import(tmp_path / "src", tmp_path / "dest")
    assert out.exit_code == 0 and "added 1 evaluation record(s)" in out.output, out.output
    assert json.loads((dest / "eval" / "object-color@0.5.json").read_text())["from"] == str(tmp_path / "src")
    assert json.loads((dest / "eval" / "clean.json").read_text())["from"] == str(tmp_path / "dest")
    assert (dest / "train" / "checkpoint.pt").exists(), "the destination's own scratch is not touched"


def test_a_rerun_supersedes_a_run_without_a_policy_and_the_earlier_files_stay(tmp_path):
    _run(tmp_path / "src", curve="iteration,success\n1,1\n", finished=1.8e9)
    dest = _run(tmp_path / "dest", policy=None, records=("clean", "sensor-noise"), finished=1.7e9)
    earlier = {f: (dest / f).read_bytes() for f in _files(dest)}
    out = _import(tmp_path / "src", tmp_path / "dest")
    assert out.exit_code == 0 and "replaced a run without a policy" in out.output, out.output
    assert "against it: curve differs from row 1: success 1 against 0" in out.output, "a rerun says if it reproduces"
    assert (dest / "policy.safetensors").read_bytes() == b"weights-a"
    assert (dest / "train" / "curve.csv").read_text() == "iteration,success\n1,1\n"
    assert not (dest / "eval" / "sensor-noise.json").exists(), "the earlier training's records do not stay current"
    (kept,) = (dest / "superseded").iterdir()
    assert kept.name == "20231114-221320"  # the earlier run's finish time, UTC
    assert {f: (kept / f).read_bytes() for f in _files(kept)} == earlier


def test_another_training_with_its_own_policy_is_left_alone_and_the_command_fails(tmp_path):
    _run(tmp_path / "src", policy=b"weights-b")
    dest = _run(tmp_path / "dest")
    before = {f: (dest / f).read_bytes() for f in _files(dest)}
    out = _import(tmp_path / "src", tmp_path / "dest")
    assert out.exit_code == 1 and "left alone: another training of this id" in out.output, out.output
    assert {f: (dest / f).read_bytes() for f in _files(dest)} == before


def test_an_unfinished_a_missing_or_a_mislabelled_run_is_one_line_and_nothing_is_written(tmp_path):
    _run(tmp_path / "src", state="running")
    out = _import(tmp_path / "src", tmp_path / "dest", "--run", SPEC.run_id)
    assert out.exit_code == 1 and "not finished (state 'running')" in out.output and len(out.output.splitlines()) == 1
    out = _import(tmp_path / "src", tmp_path / "dest", "--run", "ffffffffffffffff")
    assert out.exit_code == 1 and "no run ffffffffffffffff" in out.output
    every = _import(tmp_path / "src", tmp_path / "dest")  # without --run: skipped with its reason
    assert every.exit_code == 0 and f"skipped {SPEC.run_id}" in every.output
    assert not (tmp_path / "dest" / "_store" / SPEC.run_id).exists()

    other = tmp_path / "src2" / "_store" / "0000000000000000"  # a spec that does not hash to its folder
    run_dir = _run(tmp_path / "src2")
    run_dir.rename(other)
    out = _import(tmp_path / "src2", tmp_path / "dest", "--run", other.name)
    assert out.exit_code == 1 and f"hashes to {SPEC.run_id}" in out.output
