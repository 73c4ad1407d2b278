"""Small HTML for notebooks: tables of text, escaped (what ``_repr_html_`` methods return)."""

from __future__ import annotations

from html import escape

__all__ = ["html_table", "html_text", "escape"]


def html_table(header, rows, caption: str | None = None) -> str:
    """A table of ``rows`` (each a sequence of cells, as text) under ``header``."""
    out = ['<table style="border-collapse:collapse;font-size:90%">']
    if caption:
        out.append(f'<caption style="text-align:left;font-weight:bold">{escape(caption)}</caption>')
    out.append("<tr>" + "".join(f'<th style="text-align:left;padding:0 .6em">{escape(str(h))}</th>' for h in header) + "</tr>")
    for row in rows:
        out.append("<tr>" + "".join(f'<td style="padding:0 .6em">{escape(str(c))}</td>' for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def html_text(text: str) -> str:
    """``text`` as preformatted HTML (what is shown of a thing that cannot be drawn)."""
    return f"<pre>{escape(text)}</pre>"
