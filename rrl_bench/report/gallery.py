"""The report's distractor gallery: rrl_bench.perturb's preview grid for each task of the suite."""
from __future__ import annotations

from pathlib import Path

from rrl_bench.report.figures import Figure

SAMPLES = 3  # columns per grid
SIZE = 96  # pixels per camera view


def gallery_conditions(conditions: list[str]) -> list[str]:
    """clean first, then the suite's visual conditions (sensor noise looks like clean)."""
    from rrl_bench.perturb import get_condition

    visual = [c for c in conditions if c != "clean" and get_condition(c).visual]
    return ["clean", *visual]


def render_gallery(tasks: list[str], conditions: list[str], out_dir: Path) -> tuple[list[Figure], list[str]]:
    """One figure per task; a task whose preview fails becomes a note instead."""
    try:
        from rrl_bench.envs.gallery import preview
        conds = gallery_conditions(conditions)
    except Exception as exc:  # the gallery is an extra: the report stands without it
        return [], [f"distractor gallery: not available ({type(exc).__name__}: {exc})"]
    figures, notes = [], []
    for task in tasks:
        try:
            png, _meta = preview(task, out_dir, conds, n=SAMPLES, size=SIZE)
        except Exception as exc:
            notes.append(f"distractor gallery for {task}: {type(exc).__name__}: {str(exc).splitlines()[0]}")
            continue
        figures.append(Figure(f"gallery-{Path(png).stem}", f"{task}: {', '.join(conds)}",
                              f"{SAMPLES} evaluation-style episodes at {SIZE} px; parameters in {Path(_meta).name}.",
                              Path(png).read_bytes()))
    return figures, notes
