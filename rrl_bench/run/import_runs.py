"""Copy finished runs' kept files from one store into another: `rrl-bench store import SRC --into DEST`.

The one-run-suite workflow trains a run in a scratch store (beside other runs, on any machine)
and then brings it into the store that is committed, such as reports/reference. Only the
files such a store keeps travel (KEPT and the evaluation records); checkpoints, buffers and
caches stay behind.

What happens at the destination depends on what it holds under the same id:
- nothing: the run is copied in;
- the same training (equal policy, or no policy on either side and equal curves): evaluation
  records it lacks are added, the ones it has are left as they are;
- a training from before policies were kept (no policy.safetensors) and the source has one:
  the source is a rerun of the same inputs, so it takes the run's place and the earlier files
  move to `superseded/<when it finished>/` inside the run's folder (kept, never deleted), and
  the import says whether the rerun reproduces them (rerun_agreement);
- another training with its own policy: nothing is changed, and the run is reported as a conflict.
Each run is assembled in a temporary folder beside the destination and renamed into place, so
a killed import leaves either the old run or the new one.
"""
from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from rrl_bench.core.store import RunSpec
from rrl_bench.run.rerun_agreement import compare_runs

# Files kept per run (beside eval/*.json and eval/stale/*.json); the rest is the trainer's scratch.
KEPT = ("spec.json", "identity.json", "status.json", "provenance.json", "cost.json", "policy.safetensors",
        "train/curve.csv", "train/segments.json")
POLICY = "policy.safetensors"


class RunImportError(ValueError):
    """A run that cannot be imported as asked (unknown, unfinished, or not what its id says)."""


@dataclass
class ImportReport:
    copied: list[str] = field(default_factory=list)
    replaced: list[str] = field(default_factory=list)  # reruns that superseded a run without a policy
    merged: dict[str, list[str]] = field(default_factory=dict)  # run id -> evaluation records added
    unchanged: list[str] = field(default_factory=list)
    conflicts: dict[str, str] = field(default_factory=dict)  # run id -> why it was left alone

    def summary(self) -> str:
        return (f"copied {len(self.copied)}, replaced {len(self.replaced)} (earlier files under superseded/), "
                f"records added to {len(self.merged)}, unchanged {len(self.unchanged)}, "
                f"conflicts {len(self.conflicts)}")


def kept_files(run_dir: Path) -> list[str]:
    """The run's kept files, relative to its folder, in a stable order."""
    names = [n for n in KEPT if (run_dir / n).is_file()]
    for sub in ("eval", "eval/stale"):
        if (run_dir / sub).is_dir():
            names += sorted(f"{sub}/{p.name}" for p in (run_dir / sub).iterdir() if p.suffix == ".json" and p.is_file())
    return names


def check_source(run_dir: Path) -> dict:
    """The run's status, after checking it is finished and its spec hashes to its folder's name."""
    rid = run_dir.name
    try:
        spec = RunSpec(**json.loads((run_dir / "spec.json").read_text()))
        status = json.loads((run_dir / "status.json").read_text())
    except FileNotFoundError as exc:
        raise RunImportError(f"{rid}: no {Path(exc.filename).name}; not a finished run") from None
    except (json.JSONDecodeError, TypeError) as exc:
        raise RunImportError(f"{rid}: unreadable spec.json or status.json ({exc})") from None
    if spec.run_id != rid:
        raise RunImportError(f"{rid}: spec.json hashes to {spec.run_id}, not to its folder's name")
    if status.get("state") != "done":
        raise RunImportError(f"{rid} {spec.label}: not finished (state {status.get('state')!r})")
    if spec.identity and not (run_dir / "identity.json").is_file():
        raise RunImportError(f"{rid} {spec.label}: no identity.json")
    return status


def _same(a: Path, b: Path) -> bool:
    return a.is_file() and b.is_file() and a.stat().st_size == b.stat().st_size and a.read_bytes() == b.read_bytes()


def _same_training(src: Path, dest: Path) -> bool:
    if (src / POLICY).is_file() or (dest / POLICY).is_file():
        return _same(src / POLICY, dest / POLICY)
    return _same(src / "train/curve.csv", dest / "train/curve.csv")


def _finished_stamp(run_dir: Path) -> str:
    try:
        finished = json.loads((run_dir / "status.json").read_text()).get("finished")
    except (OSError, json.JSONDecodeError):
        finished = None
    return time.strftime("%Y%m%d-%H%M%S", time.gmtime(finished)) if finished else "unknown"


def _copy(src: Path, dest: Path, names: list[str]) -> None:
    for name in names:
        (dest / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / name, dest / name)


def _assemble(src: Path, dest_store: Path, names: list[str]) -> Path:
    """The run's kept files in a temp folder beside its destination, ready to be renamed in."""
    tmp = dest_store / "_store" / f".{src.name}.tmp-import"
    shutil.rmtree(tmp, ignore_errors=True)
    _copy(src, tmp, names)
    return tmp


def import_run(src: Path, dest_store: Path, report: ImportReport) -> str:
    """Import one run; records it in `report` and returns what happened, in words."""
    rid = src.name
    check_source(src)
    dest = dest_store / "_store" / rid
    names = kept_files(src)
    if not dest.exists():
        os.replace(_assemble(src, dest_store, names), dest)
        report.copied.append(rid)
        return "copied"
    if _same_training(src, dest):
        added = [n for n in names if n.startswith("eval/") and not (dest / n).exists()]
        _copy(src, dest, added)
        if not added:
            report.unchanged.append(rid)
            return "already there"
        report.merged[rid] = added
        return f"added {len(added)} evaluation record(s)"
    if (dest / POLICY).is_file() or not (src / POLICY).is_file():
        why = ("another training of this id is already there with its own policy" if (dest / POLICY).is_file()
               else "the source has no policy to supersede it with")
        report.conflicts[rid] = why
        return f"left alone: {why}"
    # a rerun of a run trained before policies were kept: it takes the run's place
    tmp = _assemble(src, dest_store, names)
    earlier = tmp / "superseded" / _finished_stamp(dest)
    earlier.parent.mkdir(parents=True)
    os.replace(dest, earlier)  # a kill here leaves the earlier run inside the temp folder, not lost
    os.replace(tmp, dest)
    report.replaced.append(rid)
    said = "replaced a run without a policy (its files: superseded/)"
    agreement = compare_runs(dest, dest / "superseded" / earlier.name)
    return said if agreement is None else f"{said}; against it: {agreement.summary()}"


def import_runs(src_store: Path | str, dest_store: Path | str, run_ids: list[str] | None = None,
                echo=lambda line: None) -> ImportReport:
    """Import the given runs (default: every finished run) of src_store into dest_store."""
    src_store, dest_store = Path(src_store), Path(dest_store)
    if not (src_store / "_store").is_dir():
        raise RunImportError(f"{src_store}: not a run store (no _store/ folder)")
    if src_store.resolve() == dest_store.resolve():
        raise RunImportError("the source and destination are the same store")
    if run_ids:
        missing = [r for r in run_ids if not (src_store / "_store" / r).is_dir()]
        if missing:
            raise RunImportError(f"{src_store}: no run {', '.join(missing)}")
        dirs = [src_store / "_store" / r for r in run_ids]
        for d in dirs:  # all asked-for runs must be importable before any is touched
            check_source(d)
    else:
        dirs = []
        for d in sorted(p for p in (src_store / "_store").iterdir() if p.is_dir() and not p.name.startswith(".")):
            try:
                check_source(d)
                dirs.append(d)
            except RunImportError as exc:
                echo(f"skipped {exc}")
    (dest_store / "_store").mkdir(parents=True, exist_ok=True)
    report = ImportReport()
    for d in dirs:
        echo(f"{d.name}: {import_run(d, dest_store, report)}")
    return report

