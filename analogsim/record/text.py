"""The human text of a reproduced result, within 100 columns.

The rows of a result can hold a dozen numbers and a sentence each; printed as
one table they run to hundreds of columns.  Here the short values (numbers,
flags, short words) make value tables, split into as many tables as the
width needs, each repeating the columns that name the row (the altitude and
the frequency of Table 1); the long values (sentences, lists such as a row's
overloads) make a list of row notes.  Numbers are shown to 4 significant
digits: the JSON (``reproduce NAME --json``) keeps every digit and every key.
"""

from __future__ import annotations

import textwrap

__all__ = ["WIDTH", "to_text", "cell", "overload_summary"]

#: The width of the text, in characters.
WIDTH = 100
#: The longest word a value table holds; longer values go to the row notes.
CELL = 24
#: The most columns that may name a row.
KEYS = 3


def cell(value) -> str:
    """A value as a table shows it."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if value is None:
        return "-"
    return str(value)


def overload_summary(over: dict) -> str | None:
    """An overload as ``A8 +1.011 at 110.7 s`` (None: not an overload's record)."""
    peak = over.get("peak", over.get("value"))
    time = over.get("time_s", over.get("time"))
    if "element" not in over or not isinstance(peak, (int, float)) or not isinstance(time, (int, float)):
        return None
    return f"{over['element']} {peak:+.4g} at {time:.4g} s"


def _long(value) -> str:
    """A long value as one line of a row note."""
    if isinstance(value, (list, tuple)):
        items = [overload_summary(v) if isinstance(v, dict) else None for v in value]
        if value and all(items):
            return ", ".join(items)
        return ", ".join(cell(v) for v in value)
    if isinstance(value, dict):
        return ", ".join(f"{k} {cell(v)}" for k, v in value.items())
    return cell(value)


def _is_long(value) -> bool:
    return isinstance(value, (list, tuple, dict)) or (isinstance(value, str) and len(value) > CELL)


def _empty(value) -> bool:
    return value is None or value == "" or (isinstance(value, (list, tuple, dict)) and not value)


#: The column that numbers the rows where no few columns tell them apart.
ROW = "row"


def _key_columns(rows: list[dict], keys: list[str]) -> list[str]:
    """The fewest leading columns that tell the rows apart (none: the rows are numbered, :data:`ROW`)."""
    for n in range(1, min(KEYS, len(keys)) + 1):
        names = [tuple(cell(r.get(k)) for k in keys[:n]) for r in rows]
        if len(set(names)) == len(names):
            return keys[:n]
    return []


def _tables(rows: list[dict], keys: list[str], ids: list[str], width: int) -> list[str]:
    """The value tables: the columns ``keys`` in groups that fit ``width``, each after ``ids``."""
    cells = {k: [cell(r.get(k)) for r in rows] for k in [*ids, *keys]}
    widths = {k: max(len(k), *(len(c) for c in cells[k])) for k in cells}
    base = sum(widths[k] + 2 for k in ids)
    groups: list[list[str]] = [] if keys else [[]]  # (every column names the rows: one table of them)
    used = width  # a new group first
    for k in keys:
        if used + widths[k] + 2 > width and (not groups or groups[-1]):
            groups.append([])
            used = base
        groups[-1].append(k)
        used += widths[k] + 2
    out = []
    for group in groups:
        columns = [*ids, *group]
        out += [""] if out else []
        out.append("  ".join(k.rjust(widths[k]) for k in columns).rstrip())
        out += ["  ".join(cells[k][i].rjust(widths[k]) for k in columns).rstrip() for i in range(len(rows))]
    return out


def _wrapped(text: str, width: int, indent: str = "  ", first: str = "") -> list[str]:
    return textwrap.wrap(text, width, initial_indent=first, subsequent_indent=indent, break_on_hyphens=False) or [""]


def to_text(title: str, rows: list[dict], notes: list[str], plots: list[str], width: int = WIDTH) -> str:
    """The text of a result: its title, value tables, row notes, notes and plots, each line within ``width``."""
    head = _wrapped(title, width, "")
    out = [*head, "=" * max(len(line) for line in head)]
    if rows:
        keys = list(rows[0])
        long_keys = [k for k in keys if any(_is_long(r.get(k)) for r in rows)]
        short = [k for k in keys if k not in long_keys]
        ids = _key_columns(rows, short)
        if not ids:
            rows = [{ROW: i, **r} for i, r in enumerate(rows, 1)]
            ids = [ROW]
        out += _tables(rows, [k for k in short if k not in ids], ids, width)
        row_notes = [
            f"{', '.join(f'{k} {cell(r.get(k))}' for k in ids)}: {k}: {_long(r[k])}"
            for r in rows for k in long_keys if not _empty(r.get(k))
        ]
        if row_notes:
            out += ["", "row notes:"]
            for note in row_notes:
                out += _wrapped(note, width, "    ", first="  ")
    if notes or plots:
        out.append("")
    for note in notes:
        out += _wrapped(f"note: {note}", width, "      ")
    out += [f"wrote {p}" for p in plots]  # a path is shown whole, however long
    return "\n".join(out)
