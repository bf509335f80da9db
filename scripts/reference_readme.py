"""Rewrite the READMEs' reference tables from the checked-in reference results.

    python scripts/reference_readme.py [--results reports/reference/report/results.json] [--readme README.md]
                                       [--store reports/reference] [--store-readme reports/reference/README.md]

In README.md, replaces what lies between the `<!-- reference-results:begin -->` and
`<!-- reference-results:end -->` markers with the scores (success % [95% interval], per task,
method and condition), how many of the suites' runs are in, and the claims table. In the
store's README, replaces what lies between `<!-- reference-runs:begin -->` and
`<!-- reference-runs:end -->` with one row per run the suites ask for: when and where it
trained, its sampler layout, its training seconds and its policy file. So neither README
drifts from the results.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from rrl_bench.report.cost import train_phases
from rrl_bench.report.load import read_curve

BEGIN, END = "<!-- reference-results:begin -->", "<!-- reference-results:end -->"
RUNS_BEGIN, RUNS_END = "<!-- reference-runs:begin -->", "<!-- reference-runs:end -->"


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


def _machine(prov: dict) -> str:
    m = prov.get("machine")
    return f"{m['cpu']}, {m['cores']} cores, {m['torch_threads']} thread(s)" if m else "not recorded"


def _layout(prov: dict) -> str:
    sp = prov.get("sampler")
    if not sp:  # SAC steps one env in its own loop: it has no sampler layout
        return "one env (SAC)" if str(prov.get("algorithm", "")).startswith("sac") else "not recorded"
    return sp["kind"] + (f", {sp['workers']} workers" if sp.get("workers") else "")


def _policy(run_dir: Path) -> str:
    f = run_dir / "policy.safetensors"
    return f"{f.stat().st_size / 2**20:.2f} MB" if f.exists() else "none (trained before run identities)"


def runs_section(store: Path) -> str:
    """One row per run the reference suites ask for, from each suite's results.json and the run's files."""
    asked: dict[str, dict] = {}
    for results in sorted(store.glob("*/results.json")):
        res = json.loads(results.read_text())
        for run in res.get("runs", []):  # the joined report's results.json lists no runs
            asked.setdefault(run["run_id"], {**run, "suites": []})["suites"].append(res["suite"])
    lines = ["| run | suite | task | method | seed | finished | machine | layout | training s | policy |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    missing = []
    for rid, run in sorted(asked.items(), key=lambda kv: (kv[1]["task"], kv[1]["method"], kv[1]["seed"])):
        run_dir = store / "_store" / rid
        if run.get("status") != "done" or not (run_dir / "status.json").exists():
            missing.append(f"{run['task']} {run['method']} seed {run['seed']}")
            continue
        status = json.loads((run_dir / "status.json").read_text())
        prov = json.loads((run_dir / "provenance.json").read_text())
        finished = time.strftime("%Y-%m-%d", time.gmtime(status["finished"])) if status.get("finished") else "-"
        # the curve's own seconds, as the report's cost table: a resumed run's status holds its last segment only
        seconds = train_phases(read_curve(store, run.get("curve")))[1]
        segments = run_dir / "train" / "segments.json"
        resumed = segments.exists() and len(json.loads(segments.read_text())) > 1
        lines.append(f"| `{rid}` | {', '.join(run['suites'])} | {run['task']} | {run['method']} | {run['seed']} | "
                     f"{finished} | {_machine(prov)} | {_layout(prov)} | "
                     f"{seconds:.0f}{' (resumed)' if resumed else ''} | {_policy(run_dir)} |")
    lines.insert(0, f"{len(asked) - len(missing)} runs in, {len(missing)} asked for and not yet made. Training "
                    "seconds are the learning curve's (the report's cost table's), whatever else the machine "
                    "ran (the notes above say what).\n")
    if missing:
        lines += ["", "Not yet made: " + "; ".join(missing) + "."]
    return "\n".join(lines)


def _replace(path: Path, begin: str, end: str, body: str) -> None:
    text = path.read_text()
    if begin not in text or end not in text:
        raise SystemExit(f"{path}: no {begin} ... {end} markers to replace")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{body}\n{end}{tail}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="reports/reference/report/results.json")
    ap.add_argument("--readme", default="README.md")
    ap.add_argument("--store", default="reports/reference")
    ap.add_argument("--store-readme", default="reports/reference/README.md")
    args = ap.parse_args()
    _replace(Path(args.readme), BEGIN, END, section(json.loads(Path(args.results).read_text())))
    print(f"{args.readme}: reference results rewritten from {args.results}")
    _replace(Path(args.store_readme), RUNS_BEGIN, RUNS_END, runs_section(Path(args.store)))
    print(f"{args.store_readme}: run table rewritten from {args.store}")


if __name__ == "__main__":
    main()
