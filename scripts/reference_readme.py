"""Rewrite the README's "Reference results" tables from the checked-in joined report.

    python scripts/reference_readme.py [--results reports/reference/report/results.json] [--readme README.md]

Replaces what lies between the `<!-- reference-results:begin -->` and `<!-- reference-results:end -->`
markers with the scores (success % [95% interval], per task, method and condition), how many of
the suites' runs are in, and the claims table, so the README never drifts from the results.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

BEGIN, END = "<!-- reference-results:begin -->", "<!-- reference-results:end -->"


def _cell(row: dict | None) -> str:
    return "-" if row is None else f"{row['mean']:.0f} [{row['ci_low']:.0f}, {row['ci_high']:.0f}]"


def section(res: dict) -> str:
    scores = {(r["task"], r["method"], r["condition"]): r for r in res["scores"]}
    conditions = [c for c in res["conditions"] if "@" not in c]  # sweep levels: the report's sweep table
    pairs = sorted({(t, m) for t, m, _ in scores}, key=lambda tm: (res["tasks"].index(tm[0]),
                                                                   res["methods"].index(tm[1])))
    done = len({(r["task"], r["method"], seed) for r in res["scores"] for seed in r.get("per_seed", {})})
    suites = ", ".join(f"`{s['suite']}`" for s in res.get("sources", []) if s.get("suite"))
    lines = [f"**{'Unfinished' if done < res['n_runs'] else 'Complete'}**: {done} of the {res['n_runs']} runs the "
             f"reference suites ({suites}) ask for are in.",
             "", "| task | method | seeds | " + " | ".join(conditions) + " |",
             "|---|---|---|" + "---|" * len(conditions)]
    for task, method in pairs:
        seeds = max(r["n_seeds"] for (t, m, _), r in scores.items() if (t, m) == (task, method))
        cells = [_cell(scores.get((task, method, c))) for c in conditions]
        lines.append(f"| {task} | {method} | {seeds} | " + " | ".join(cells) + " |")
    lines += ["", "The paper's claims, as far as these runs can tell (rules: `docs/reports.md`):", "",
              "| claim | paper | verdict | measured |", "|---|---|---|---|"]
    for c in res["claims"]:
        if c["scope"] == "overall":
            lines.append(f"| ({c['claim']}) {c['statement']} | {c['paper']} | {c['verdict']} | {c['text']} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="reports/reference/report/results.json")
    ap.add_argument("--readme", default="README.md")
    args = ap.parse_args()
    readme = Path(args.readme)
    text = readme.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{readme}: no {BEGIN} ... {END} markers to replace")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    body = section(json.loads(Path(args.results).read_text()))
    readme.write_text(f"{head}{BEGIN}\n{body}\n{END}{tail}")
    print(f"{readme}: reference results rewritten from {args.results}")


if __name__ == "__main__":
    main()
