"""Reports: aggregate a suite's runs (bootstrap intervals, robustness, IQM), compute cost,
figures, and the HTML/Markdown/JSON report; the CI gate (compare) and the leaderboard.

    write_report(suite_dir) -> <suite_dir>/report/index.html (+ report.md, results.json, figures/)
"""
from __future__ import annotations

from pathlib import Path

REPORT_DIR = "report"


def write_report(suite_dir, out_dir=None, gallery: bool = True, reps: int = 2000) -> Path:
    """Write the report of one suite directory (or its results.json); returns index.html's path."""
    from rrl_bench.report import figures as figs
    from rrl_bench.report import html, markdown
    from rrl_bench.report.gallery import render_gallery
    from rrl_bench.report.load import load_results
    from rrl_bench.report.summary import build
    from rrl_bench.store import atomic_write_json, atomic_write_text

    results, store_root = load_results(suite_dir)
    src = Path(suite_dir)
    out = Path(out_dir) if out_dir else (src if src.is_dir() else src.parent) / REPORT_DIR
    summary, agg, costs = build(results, store_root, reps=reps)
    made = figs.all_figures(results, store_root, agg, costs)
    notes = _missing_notes(made, summary)
    shots, gallery_notes = render_gallery(summary["tasks"], summary["conditions"], out / "gallery") if gallery else ([], [])
    notes += gallery_notes
    files = []
    for f in made:
        rel = f"figures/{f.id}.png"
        (out / "figures").mkdir(parents=True, exist_ok=True)
        (out / rel).write_bytes(f.png)
        files.append((f.title, rel))
    files += [(g.title, f"gallery/{g.id.removeprefix('gallery-')}.png") for g in shots]
    atomic_write_json(out / "results.json", summary)
    atomic_write_text(out / "report.md", markdown.render(summary, files, notes))
    index = out / "index.html"
    atomic_write_text(index, html.render(summary, made, shots, notes))
    for name in ("results.json", "report.md", "index.html"):
        (out / name).chmod(0o644)  # atomic writes create 0600 temp files; a report is meant to be shared
    return index


def _missing_notes(made, summary: dict) -> list[str]:
    have = {f.id for f in made}
    notes = []
    if "learning-curves" not in have:
        notes.append("learning curves: no run wrote a training curve (e.g. the random policy does not train)")
    if "robustness" not in have and len(summary["conditions"]) > 1:
        notes.append("robustness: needs 'clean' among the conditions")
    if "iqm" not in have:
        notes.append("suite IQM: no task with a known score scale")
    if "compute-cost" not in have:
        notes.append("compute cost figure: no run recorded training env steps and phase seconds")
    return notes
