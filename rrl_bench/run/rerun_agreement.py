"""Does a rerun reproduce the run it superseded? Its learning curve and its evaluation records,
compared where both have them.

A rerun of a run trained before policies were kept has the same id: the same inputs, so the
same curve wherever the code and the machine's arithmetic did not change. Timing columns
(named `*_s`) always differ and are left out; every other column (samples, success, return,
step sizes, value-function errors) is compared exactly, as written. Evaluation records are
compared episode by episode (seed, success, return) where both runs have the same condition
under the same key.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Agreement:
    curve_rows: int  # rows compared (both curves' common length)
    first_difference: str | None  # "row 3: success_pct 75.0 against 70.0", None when equal
    length_note: str | None  # set when the curves have different lengths or columns
    records: dict[str, int] = field(default_factory=dict)  # condition -> episodes that differ

    @property
    def reproduces(self) -> bool:
        return self.first_difference is None and self.length_note is None and not any(self.records.values())

    def summary(self) -> str:
        if self.first_difference:
            curve = f"curve differs from {self.first_difference}"
        else:
            curve = f"curve equal in all {self.curve_rows} rows outside timing"
        if self.length_note:
            curve += f" ({self.length_note})"
        if not self.records:
            return curve + "; no evaluation record in common"
        differ = {c: n for c, n in self.records.items() if n}
        records = (f"{len(self.records)} evaluation record(s) equal episode by episode" if not differ else
                   "episodes differ in " + ", ".join(f"{c} ({n})" for c, n in sorted(differ.items())))
        return f"{curve}; {records}"


def _rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames or []), list(reader)


def compare_curves(new: Path, old: Path) -> tuple[int, str | None, str | None]:
    """(rows compared, first difference or None, note on length or columns or None)."""
    new_cols, new_rows = _rows(new)
    old_cols, old_rows = _rows(old)
    cols = [c for c in new_cols if c in old_cols and not c.endswith("_s")]
    notes = []
    if len(new_rows) != len(old_rows):
        notes.append(f"{len(new_rows)} rows against {len(old_rows)}")
    only = sorted(set(new_cols) ^ set(old_cols))
    if only:
        notes.append("columns in one only: " + ", ".join(only))
    n = min(len(new_rows), len(old_rows))
    for i in range(n):
        for c in cols:
            if new_rows[i][c] != old_rows[i][c]:
                return n, f"row {i + 1}: {c} {new_rows[i][c]} against {old_rows[i][c]}", "; ".join(notes) or None
    return n, None, "; ".join(notes) or None


def _episodes(path: Path) -> tuple[str | None, list[tuple]]:
    record = json.loads(path.read_text())
    return record.get("condition_key"), [(e.get("seed"), e.get("success"), e.get("return"))
                                         for e in record.get("episodes", [])]


def compare_records(new_eval: Path, old_eval: Path) -> dict[str, int]:
    """condition -> number of episodes that differ, for the records both folders hold under one key."""
    out = {}
    if not (new_eval.is_dir() and old_eval.is_dir()):
        return out
    for path in sorted(new_eval.glob("*.json")):
        other = old_eval / path.name
        if not other.is_file():
            continue
        try:
            (key_a, a), (key_b, b) = _episodes(path), _episodes(other)
        except (OSError, json.JSONDecodeError):
            continue
        if key_a != key_b or len(a) != len(b):
            continue  # another definition of the condition, or another episode count: not comparable
        out[path.stem] = sum(x != y for x, y in zip(a, b))
    return out


def compare_runs(new_dir: Path, old_dir: Path) -> Agreement | None:
    """How the rerun in new_dir agrees with the earlier run in old_dir; None without both curves."""
    new_curve, old_curve = new_dir / "train" / "curve.csv", old_dir / "train" / "curve.csv"
    if not (new_curve.is_file() and old_curve.is_file()):
        return None
    rows, first, note = compare_curves(new_curve, old_curve)
    return Agreement(rows, first, note, compare_records(new_dir / "eval", old_dir / "eval"))
