"""leaderboard.csv: one row per suite x task x method x weights x condition.

Columns (LEADERBOARD_COLUMNS):
  suite         suite id (name-profile) for measured rows; the paper's grid (adroit, dmc) for source=paper
  task, method  rrl-bench ids (`rrl-bench list tasks|methods`); paper baselines keep the paper's names
  encoder       frozen encoder id, "conv" for encoders trained with the policy, "none" for state
  weights       imagenet | random | a weights path | trained | rad-cartpole | none |
                plugin:<sha256 prefix> (a plug-in encoder's own weights, by content)
  condition     evaluation condition id (`rrl-bench list distractors`)
  metric        success (percent of evaluation episodes) | return
  mean, ci_low, ci_high
                measured rows: mean over seeds and its 95% bootstrap interval (rrl_bench.report.stats);
                paper Table I rows: mean and mean -/+ one standard deviation as printed;
                released RRL Adroit logs: the range of final success over the released seeds,
                mean = the midpoint of that range
  n_seeds       training seeds behind the row (blank where the source does not say)
  env_steps     training env steps per seed
  compute       measured: "<train seconds per seed> s train/seed[ + <s> s encoder build/task],
                <learning hours at 4M> h@4M, <device>" (the build: RRL(VAE)'s VAE, shared by the task's runs)
  code_version  rrl-bench version and git commit, or "paper"
  date          date of the suite run (UTC), or the paper's year
  source        rrl-bench | rrl-bench-unofficial (smoke profile, random weights or an external policy) | paper

Writes are atomic (temp file + rename) under an exclusive lock on `<file>.lock`, so
concurrent `add`s never lose a row. Text cells that a spreadsheet would evaluate (leading
= + - @ tab CR) are written with a leading apostrophe; numbers are written as plain numbers.
"""
from __future__ import annotations

import csv
from pathlib import Path

from rrl_bench.core.methods import EXTERNAL_PREFIX
from rrl_bench.util.files import atomic_write_text
from rrl_bench.util.locks import locked

LEADERBOARD_COLUMNS = ("suite", "task", "method", "encoder", "weights", "condition", "metric", "mean", "ci_low",
                       "ci_high", "n_seeds", "env_steps", "compute", "code_version", "date", "source")
NUMERIC = ("mean", "ci_low", "ci_high", "n_seeds", "env_steps")
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
DEFAULT_PATH = Path("leaderboard.csv")


class LeaderboardError(ValueError):
    """A refused or malformed leaderboard operation; one line."""


# -- cells ------------------------------------------------------------------------------------
def escape_cell(text: str) -> str:
    """Neutralise spreadsheet formulas: a leading apostrophe makes the cell literal text."""
    text = str(text)
    return "'" + text if text.startswith(FORMULA_START) else text


def unescape_cell(text: str) -> str:
    return text[1:] if len(text) > 1 and text[0] == "'" and text[1] in "".join(FORMULA_START) else text


def number_cell(value) -> str:
    """A plain decimal number (never a formula), or blank for unknown."""
    if value is None or value == "":
        return ""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise LeaderboardError(f"expected a number, got {value!r}")
    return str(int(value)) if isinstance(value, int) else f"{float(value):.6g}"


def encode_row(row: dict) -> list[str]:
    missing = [c for c in LEADERBOARD_COLUMNS if c not in row]
    if missing:
        raise LeaderboardError(f"row lacks {', '.join(missing)}")
    return [number_cell(row[c]) if c in NUMERIC else escape_cell(row[c]) for c in LEADERBOARD_COLUMNS]


def decode_row(cells: dict) -> dict:
    out = {}
    for c in LEADERBOARD_COLUMNS:
        v = cells.get(c) or ""
        out[c] = (float(v) if v else None) if c in NUMERIC else unescape_cell(v)
    return out


# -- file -------------------------------------------------------------------------------------
def _read_raw(path: Path) -> list[list[str]]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if rows and tuple(rows[0]) != LEADERBOARD_COLUMNS:
        raise LeaderboardError(f"{path}: header is not the leaderboard schema ({','.join(LEADERBOARD_COLUMNS)})")
    return rows[1:]


def read(path: Path | str = DEFAULT_PATH) -> list[dict]:
    return [decode_row(dict(zip(LEADERBOARD_COLUMNS, r))) for r in _read_raw(Path(path))]


def _identity(cells: list[str]) -> tuple:
    """A row's identity for de-duplication: everything but the date."""
    return tuple(c for name, c in zip(LEADERBOARD_COLUMNS, cells) if name != "date")


SLOT = ("suite", "task", "method", "encoder", "weights", "condition", "metric", "source")


def _slot(cells: list[str]) -> tuple:
    """What a row is a score of: a newer result for the same slot supersedes it (--replace)."""
    return tuple(c for name, c in zip(LEADERBOARD_COLUMNS, cells) if name in SLOT)


def append(path: Path | str, rows: list[dict], replace: bool = False) -> tuple[int, int, int]:
    """Append rows atomically under the lock; returns (added, skipped as duplicates, replaced).

    replace: first drop the existing rows whose slot (suite, task, method, weights, condition,
    metric, source) a new row fills, e.g. a reference suite re-added with more seeds in.
    """
    path = Path(path)
    encoded = [encode_row(r) for r in rows]  # validate everything before touching the file
    with locked(path):
        existing = _read_raw(path)
        kept = existing
        if replace:
            slots = {_slot(c) for c in encoded}
            kept = [r for r in existing if _slot(r) not in slots or _identity(r) in {_identity(c) for c in encoded}]
        replaced = len(existing) - len(kept)
        existing = kept
        seen = {_identity(r) for r in existing}
        new = []
        for cells in encoded:
            if _identity(cells) not in seen:
                seen.add(_identity(cells))
                new.append(cells)
        if new or replaced or not path.exists():
            atomic_write_text(path, "".join(csv_line(r) for r in [list(LEADERBOARD_COLUMNS), *existing, *new]))
    return len(new), len(encoded) - len(new), replaced


def csv_line(cells: list[str]) -> str:
    """One RFC 4180 line; unlike csv.writer with a '\\n' terminator it also quotes cells holding a CR."""
    def field(c: str) -> str:
        return '"' + c.replace('"', '""') + '"' if any(ch in c for ch in ',"\r\n') else c

    return ",".join(field(c) for c in cells) + "\n"


# -- rows from a report -----------------------------------------------------------------------
def _official_row(score: dict) -> str | None:
    """Why a score row is unofficial (every reason), or None."""
    from rrl_bench.core.profiles import PROFILES

    p = PROFILES.get(score["profile"])
    reasons = [f"profile {score['profile']!r}"] if p is None or not p.official else []
    if score["weights"] == "random":
        reasons.append("random encoder weights")
    if str(score["method"]).startswith(EXTERNAL_PREFIX):  # its weights are the user's, unseen by the suite
        reasons.append("external policy")
    return ", ".join(reasons) or None


def rows_from_summary(summary: dict, allow_unofficial: bool = False) -> list[dict]:
    """Leaderboard rows of every score in a report summary; refuses unofficial ones unless allowed."""
    reasons = sorted({r for r in (_official_row(s) for s in summary["scores"]) if r})
    if reasons and not allow_unofficial:
        raise LeaderboardError(f"refusing unofficial rows ({', '.join(reasons)}); "
                               "pass --allow-unofficial to add them with source=rrl-bench-unofficial")
    prov = summary.get("provenance") or {}
    version = f"{prov.get('code_version')}+g{prov['git_commit']}" if prov.get("git_commit") else str(prov.get("code_version"))
    date = (summary.get("created") or "")[:10]
    costs: dict[tuple, list[dict]] = {}
    for c in summary.get("cost", []):
        costs.setdefault((c["task"], c["method"], c["weights"], c["profile"]), []).append(c)
    out = []
    for s in summary["scores"]:
        runs = costs.get((s["task"], s["method"], s["weights"], s["profile"]), [])
        out.append({
            "suite": summary["suite_id"], "task": s["task"], "method": s["method"], "encoder": s["encoder"],
            "weights": s["weights"], "condition": s["condition"], "metric": s["metric"], "mean": s["mean"],
            "ci_low": s["ci_low"], "ci_high": s["ci_high"], "n_seeds": int(s["n_seeds"]),
            "env_steps": int(sum(c["env_steps"] for c in runs) / len(runs)) if runs else None,
            "compute": _compute_cell(runs), "code_version": version, "date": date,
            "source": "rrl-bench-unofficial" if _official_row(s) else "rrl-bench",
        })
    return out


def _compute_cell(runs: list[dict]) -> str:
    if not runs:
        return ""
    train = sum(c["train_total_s"] for c in runs) / len(runs)
    learn = [c["projected_4m_learning_s"] for c in runs if c["env_steps"]]
    at4m = f", {sum(learn) / len(learn) / 3600:.3g} h@4M" if learn else ""
    from rrl_bench.report.cost import shared_build_s

    built = shared_build_s(runs)
    build = f" + {built:.4g} s encoder build/task" if built else ""
    return f"{train:.4g} s train/seed{build}{at4m}, {runs[0]['device']}"


# -- ranking ----------------------------------------------------------------------------------
def ranked(rows: list[dict], task: str | None = None, condition: str | None = None) -> list[tuple[int, dict]]:
    """(rank, row) within each task x condition x metric, best mean first."""
    pick = [r for r in rows if (task is None or r["task"] == task) and (condition is None or r["condition"] == condition)]
    groups: dict[tuple, list[dict]] = {}
    for r in pick:
        groups.setdefault((r["task"], r["condition"], r["metric"]), []).append(r)
    out = []
    for key in sorted(groups):
        members = sorted(groups[key], key=lambda r: -(r["mean"] if r["mean"] is not None else float("-inf")))
        out += [(i + 1, r) for i, r in enumerate(members)]
    return out
