"""index.html: one self-contained file (figures inlined as base64 PNG, no external requests)."""
from __future__ import annotations

import base64
from html import escape

from rrl_bench.report.figures import Figure
from rrl_bench.report.tables import Table, all_tables, provenance_rows

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1250px;color:#222;padding:0 1em}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:13px}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#f2f2f2} .note{color:#555;font-size:13px}
.banner{background:#fff3cd;border:2px solid #d39e00;padding:.7em 1em;font-weight:600;margin:1em 0}
.official{background:#e6f4ea;border-color:#34a853}
figure{margin:1em 0 2em} figure img{max-width:100%;border:1px solid #ddd}
figcaption{color:#555;font-size:13px;margin-top:.3em} dl{display:grid;grid-template-columns:max-content auto;gap:2px 1em}
dt{font-weight:600}
"""


def _table(t: Table) -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in t.header)
    body = "".join("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>" for row in t.rows)
    return (f'<h2 id="{t.id}">{escape(t.title)}</h2><p class="note">{escape(t.note)}</p>'
            f'<table data-table="{t.id}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>')


def _img(fig_id: str, title: str, caption: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure data-figure="{escape(fig_id)}"><h3>{escape(title)}</h3>'
            f'<img alt="{escape(title)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


def render(summary: dict, figures: list[Figure], gallery: list[Figure], notes: list[str], extra_tables=()) -> str:
    title = f"rrl-bench report: {summary['suite']} ({summary['profile']})"
    if summary["official"]:
        banner = '<div class="banner official">Official profile and weights.</div>'
    else:
        reasons = "; ".join(summary["unofficial_reasons"])
        banner = (f'<div class="banner" id="unofficial">UNOFFICIAL: these numbers are not results ({escape(reasons)}). '
                  "The leaderboard refuses them unless --allow-unofficial.</div>")
    prov = "".join(f"<dt>{escape(k)}</dt><dd>{escape(v)}</dd>" for k, v in provenance_rows(summary))
    parts = [f"<!doctype html><html lang=en><head><meta charset=utf-8><title>{escape(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{escape(title)}</h1>", banner,
             f'<h2 id="provenance">Provenance</h2><dl>{prov}</dl>']
    parts += [_table(t) for t in (*all_tables(summary), *extra_tables)]
    parts.append('<h2 id="figures">Figures</h2>')
    parts += [_img(f.id, f.title, f.caption, f.png) for f in figures]
    if gallery:
        parts.append('<h2 id="gallery">Distractor gallery</h2><p class="note">Rows: conditions; columns: the same '
                     "episode seeds under each condition (rrl-bench distractors preview).</p>")
        parts += [_img(g.id, g.title, g.caption, g.png) for g in gallery]
    if notes:
        parts.append('<h2 id="notes">Not shown</h2><ul>' + "".join(f"<li>{escape(n)}</li>" for n in notes) + "</ul>")
    parts.append("</body></html>\n")
    return "\n".join(parts)
