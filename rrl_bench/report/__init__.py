"""Reports: aggregate a suite's runs (bootstrap intervals, robustness, IQM), compute cost,
figures, and the HTML/Markdown/JSON report; the CI gate (compare) and the leaderboard.

    write_report(suite_dir) -> <suite_dir>/report/index.html (+ report.md, results.json, headline.png, figures/)
    write_report([dir_a, dir_b], out) -> one report joining both suites (load.join)
"""
from __future__ import annotations

from pathlib import Path

REPORT_DIR = "report"
HEADLINE = "headline.png"  # learning curves and robustness in one PNG, for a README


def write_report(suite_dir, out_dir=None, gallery: bool = True, reps: int = 2000, name: str | None = None) -> Path:
    """Write the report of one suite directory (or its results.json), or of several joined into
    one (a list of paths; `out_dir` is then required); returns index.html's path."""
    import os

    from rrl_bench.report import figures as figs
    from rrl_bench.report import html, markdown
    from rrl_bench.report.load import ReportInputError, join, load_sources
    from rrl_bench.report.summary import build
    from rrl_bench.util.files import atomic_write_json, atomic_write_text

    paths = [suite_dir] if isinstance(suite_dir, (str, os.PathLike)) else list(suite_dir)
    sources = load_sources(paths)
    if len(sources) > 1 and not out_dir:
        raise ReportInputError(f"joining {len(sources)} suites into one report needs an output folder (--out)")
    results, store_root = join(sources, name)
    src = Path(paths[0])
    out = Path(out_dir) if out_dir else (src if src.is_dir() else src.parent) / REPORT_DIR
    for s in results["sources"]:  # relative to the report, so a checked-in report names its inputs portably
        s["path"] = os.path.relpath(Path(s["path"]).resolve(), out.resolve())
    summary, agg, costs = build(results, store_root, reps=reps)
    made = figs.all_figures(results, store_root, agg, costs)
    top = figs.headline(results, store_root, agg)
    notes = _missing_notes(made, summary)
    shots, gallery_notes = _gallery(results, summary, out) if gallery else ([], [])
    notes += gallery_notes
    files = []
    out.mkdir(parents=True, exist_ok=True)
    if top is not None:
        (out / HEADLINE).write_bytes(top.png)
        (out / HEADLINE).chmod(0o644)
        files.append((top.title, HEADLINE))
    for f in made:
        rel = f"figures/{f.id}.png"
        (out / "figures").mkdir(parents=True, exist_ok=True)
        (out / rel).write_bytes(f.png)
        files.append((f.title, rel))
    files += [(g.title, f"gallery/{g.id.removeprefix('gallery-')}.png") for g in shots]
    from rrl_bench.report.saliency import saliency_section

    sal_tables, sal_figures, sal_notes = saliency_section(results, store_root, out)  # only if the suite asks
    notes += sal_notes
    made += [f for _, f in sal_figures]
    files += [(f.title, path) for path, f in sal_figures]
    atomic_write_json(out / "results.json", summary)
    atomic_write_text(out / "report.md", markdown.render(summary, files, notes, sal_tables))
    index = out / "index.html"
    atomic_write_text(index, html.render(summary, ([top] if top else []) + made, shots, notes, sal_tables))
    for name_ in ("results.json", "report.md", "index.html"):
        (out / name_).chmod(0o644)  # atomic writes create 0600 temp files; a report is meant to be shared
    return index


def _gallery(results: dict, summary: dict, out: Path):
    """The distractor gallery of each task under the conditions it was evaluated on."""
    from rrl_bench.report.gallery import render_gallery

    shots, notes = [], []
    for task in summary["tasks"]:
        conds = [c for c in summary["conditions"] if any(r["task"] == task and c in r["conditions"]
                                                          for r in results["runs"])]
        s, n = render_gallery([task], conds or ["clean"], out / "gallery")
        shots += s
        notes += [x for x in n if x not in notes]
    return shots, notes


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
