"""Reading what `rrl-bench run` wrote: a suite's results.json and its runs' learning curves."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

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
    """The suite directories under a path: itself if it holds results.json, else its children that do."""
    p = Path(path)
    if (p / "results.json").is_file() or p.is_file():
        return [p if p.is_dir() else p.parent]
    found = sorted(d for d in p.glob("*") if (d / "results.json").is_file()) if p.is_dir() else []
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
    return data, p.parent.parent


def check_results(data: dict, where) -> None:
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
