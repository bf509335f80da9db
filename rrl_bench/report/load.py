"""Reading what `rrl-bench run` wrote: a suite's results.json and its runs' learning curves.

Several results files join into one report (`join`): runs are unioned by run_id, a run met
twice must agree (its evaluation records may cover different conditions, which are merged),
conditions may differ per task, and each source keeps its own store root: a joined run's
curve path is made absolute, since results.json's curve paths are relative to its store
root (<store>/<suite-id>/results.json beside <store>/_store/<run-hash>/...).
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

from rrl_bench.core.methods import MethodDefinitionError, define, derive

RUN_KEYS = ("run_id", "task", "method", "seed", "profile", "encoder_weights", "conditions")
SUITE_KEYS = ("suite", "suite_id", "profile", "conditions", "runs")


class ReportInputError(ValueError):
    """Input that cannot be reported on; the message is one line naming the file."""


def results_path(path: Path | str) -> Path:
    """A results.json file, or a suite directory that holds one."""
    p = Path(path)
    if p.is_dir():
        p = p / "results.json"
    if not p.is_file():
        raise ReportInputError(f"{p}: no such results file (give a suite directory or its results.json)")
    return p


def suite_dirs(path: Path | str) -> list[Path]:
    """The suite directories under a path: itself if it holds results.json, else its children that do
    (a report folder's results.json, a summary, is not a suite)."""
    p = Path(path)
    if (p / "results.json").is_file() or p.is_file():
        return [p if p.is_dir() else p.parent]
    found = sorted(d for d in p.glob("*") if (d / "results.json").is_file() and not _is_summary_file(d / "results.json")
                   ) if p.is_dir() else []
    if not found:
        raise ReportInputError(f"{p}: neither a suite directory (with results.json) nor a run store holding any")
    return found


def read_json_file(path: Path) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ReportInputError(f"{path}: cannot read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ReportInputError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(data, dict):
        raise ReportInputError(f"{path}: expected a JSON object at the top level")
    return data


def load_results(path: Path | str) -> tuple[dict, Path]:
    """The suite's results and the run store root its curve paths are relative to."""
    p = results_path(path)
    data = read_json_file(p)
    check_results(data, p)
    define_suite_methods(data, p)
    return data, p.parent.parent


def define_suite_methods(data: dict, where) -> None:
    """The methods a suite defined ([[method]] tables, recorded in its results.json), made known here."""
    tables = data.get("defined_methods") or {}
    try:
        for mid, table in (tables.items() if isinstance(tables, dict) else ()):
            define(derive(mid, table))
    except MethodDefinitionError as exc:
        raise ReportInputError(f"{where}: {exc}") from None


def _is_summary_file(path: Path) -> bool:
    try:
        return json.loads(path.read_text()).get("kind") == "rrl-bench-summary"
    except (OSError, ValueError, AttributeError):
        return False


def check_results(data: dict, where) -> None:
    if data.get("kind") == "rrl-bench-summary":
        raise ReportInputError(f"{where}: a report's results.json, not a suite's (give the suite directory)")
    missing = [k for k in SUITE_KEYS if k not in data]
    if missing:
        raise ReportInputError(f"{where}: not a suite results file (missing {', '.join(missing)})")
    if not isinstance(data["runs"], list):
        raise ReportInputError(f"{where}: 'runs' must be a list")
    for i, run in enumerate(data["runs"]):
        if not isinstance(run, dict):
            raise ReportInputError(f"{where}: runs[{i}] is not an object")
        gone = [k for k in RUN_KEYS if k not in run]
        if gone:
            raise ReportInputError(f"{where}: runs[{i}] lacks {', '.join(gone)}")


def _number(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_curve(store_root: Path, rel: str | None) -> list[dict[str, float]]:
    """Rows of a run's train/curve.csv as numbers (blank or text cells become NaN); [] if absent."""
    if not rel:
        return []
    path = Path(store_root) / rel
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(f)]


# -- joining several results files ------------------------------------------------------------
@dataclass(frozen=True)
class Source:
    path: Path  # the results.json
    results: dict
    store_root: Path  # what its runs' curve paths are relative to

    def describe(self) -> dict:
        r, prov = self.results, self.results.get("provenance") or {}
        return {"path": str(self.path), "suite": r["suite"], "suite_id": r["suite_id"], "profile": r["profile"],
                "n_runs": len(r["runs"]), "runs_executed": r.get("runs_executed"), "created": r.get("created"),
                "wall_seconds": r.get("wall_seconds"), "code_version": prov.get("code_version"),
                "git_commit": prov.get("git_commit"), "host": prov.get("host"), "device": prov.get("device")}


def load_sources(paths) -> list[Source]:
    """Every suite under the paths (suite directories, results.json files or run stores), each once."""
    out, seen = [], set()
    for path in paths:
        for d in suite_dirs(path):
            rp = results_path(d)
            if rp.resolve() in seen:
                continue
            seen.add(rp.resolve())
            data, root = load_results(rp)
            out.append(Source(rp, data, root))
    return out


def _distinct(values) -> list:
    out = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


def _label(run: dict) -> str:
    return f"run {run['run_id']} ({run['task']} {run['method']} seed {run['seed']})"


def _curve_bytes(run: dict) -> bytes | None:
    p = Path(run["curve"]) if run.get("curve") else None
    return p.read_bytes() if p and p.is_file() else None


def _merge_run(a: dict, b: dict, where_a: Path, where_b: Path) -> dict:
    """One record of a run met in two sources; ReportInputError where they disagree."""
    skip = ("conditions", "stale", "curve", "source_device")  # per suite: what its conditions found
    fields = sorted({k for k in (*a, *b) if k not in skip and a.get(k) != b.get(k)})
    fields += [f"evaluation under {c}" for c in a["conditions"] if c in b["conditions"]
               and a["conditions"][c] != b["conditions"][c]]
    ca, cb = _curve_bytes(a), _curve_bytes(b)
    if ca is not None and cb is not None and ca != cb:
        fields.append("training curve")
    if fields:
        raise ReportInputError(f"{_label(a)} differs between {where_a} and {where_b}: {', '.join(fields)}; "
                               "keep one of the two records (the store is content-addressed: re-run `rrl-bench run`)")
    merged = dict(a)
    merged["conditions"] = {**a["conditions"], **{c: v for c, v in b["conditions"].items() if c not in a["conditions"]}}
    stale = _distinct([*(a.get("stale") or []), *(b.get("stale") or [])])
    if stale:
        merged["stale"] = stale
    if ca is None and cb is not None:
        merged["curve"] = b["curve"]
    return merged


def join(sources: list[Source], name: str | None = None) -> tuple[dict, Path]:
    """One results dict from several sources, and the store root to read its curves from.

    A single source comes back as it is (with `sources` added). Joined: runs unioned by run_id,
    curve paths absolute, conditions the union in first-seen order, profile/suite names joined
    with '+' (`name`, when given, names the suite: suite_id `<name>-<profile>`), provenance
    fields shared by all sources kept and differing ones listed, `sources` describes each.
    """
    if not sources:
        raise ReportInputError("no results to report on")
    if len(sources) == 1 and not name:
        s = sources[0]
        return {**s.results, "sources": [s.describe()]}, s.store_root
    runs: dict[str, dict] = {}
    where: dict[str, Path] = {}
    for s in sources:
        device = (s.results.get("provenance") or {}).get("device")
        for run in s.results["runs"]:
            rec = dict(run)
            if rec.get("curve"):
                rec["curve"] = str((s.store_root / rec["curve"]).resolve())
            if device and len(sources) > 1:
                rec["source_device"] = device
            rid = rec["run_id"]
            runs[rid] = _merge_run(runs[rid], rec, where[rid], s.path) if rid in runs else rec
            where.setdefault(rid, s.path)
    res = [s.results for s in sources]
    profiles = sorted({r["profile"] for r in res})
    profile = "+".join(profiles)
    provs = [r.get("provenance") or {} for r in res]
    prov = {}
    for k in _distinct(k for p in provs for k in p):
        vals = _distinct(p.get(k) for p in provs)
        prov[k] = vals[0] if len(vals) == 1 else " | ".join(map(str, vals))
    episodes = _distinct(r.get("eval_episodes") for r in res)
    created = [r["created"] for r in res if r.get("created")]
    joined = {
        "suite": name or "+".join(_distinct(r["suite"] for r in res)),
        "suite_id": f"{name}-{profile}" if name else "+".join(_distinct(r["suite_id"] for r in res)),
        "profile": profile, "profiles": profiles,
        "conditions": _distinct(c for r in res for c in r["conditions"]),
        "eval_episodes": episodes[0] if len(episodes) == 1 else sorted(e for e in episodes if e is not None),
        "encoder_weights": "+".join(_distinct(str(r.get("encoder_weights")) for r in res)),
        "provenance": prov, "created": max(created) if created else None,
        "wall_seconds": sum(r.get("wall_seconds") or 0.0 for r in res),
        "runs_executed": sum(r.get("runs_executed") or 0 for r in res),
        "failures": {k: v for r in res for k, v in (r.get("failures") or {}).items() if k not in runs
                     or runs[k].get("status") != "done"},
        "runs": list(runs.values()), "sources": [s.describe() for s in sources],
    }
    return joined, sources[0].store_root
