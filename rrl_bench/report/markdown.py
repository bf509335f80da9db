"""report.md: the same tables as the HTML, figures linked as PNG files beside it."""
from __future__ import annotations

from rrl_bench.report.tables import Table, all_tables, provenance_rows


def md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def md_table(header, rows) -> str:
    lines = ["| " + " | ".join(md_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(md_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _section(t: Table) -> str:
    return f"## {t.title}\n\n{t.note}\n\n{md_table(t.header, t.rows)}\n"


def render(summary: dict, figure_files: list[tuple[str, str]], notes: list[str], extra_tables=()) -> str:
    """`figure_files`: (title, relative path of its PNG); `extra_tables`: sections after the standard ones."""
    out = [f"# rrl-bench report: {summary['suite']} ({summary['profile']})\n"]
    if not summary["official"]:
        out.append("> **UNOFFICIAL**: these numbers are not results (" + "; ".join(summary["unofficial_reasons"]) + ").\n")
    out.append("## Provenance\n\n" + "\n".join(f"- **{k}**: {md_cell(v)}" for k, v in provenance_rows(summary)) + "\n")
    out += [_section(t) for t in (*all_tables(summary), *extra_tables)]
    if figure_files:
        out.append("## Figures\n\n" + "\n".join(f"![{title}]({path})" for title, path in figure_files) + "\n")
    if notes:
        out.append("## Not shown\n\n" + "\n".join(f"- {n}" for n in notes) + "\n")
    return "\n".join(out)
