"""Board -> text, in the grammar :mod:`.parser` reads (load -> write -> load is equal)."""

from __future__ import annotations

from .ir import Board, Channel, Element, Include, Table

__all__ = ["write_board", "format_element", "format_number"]


def format_number(x: float) -> str:
    """Shortest text that reads back as the same float (``1`` for 1.0)."""
    if float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(float(x))


def format_element(el: Element) -> str:
    words = [el.designator.ljust(4), el.kind.ljust(4), el.output]
    for inp in el.inputs:
        words.append(inp.net if inp.gain == 1.0 else f"{inp.net}*{format_number(inp.gain)}")
    words.extend(f"{k}={v}" for k, v in el.params)
    line = " ".join(words)
    return _with_comment(line, el.comment)


def _format_channel(ch: Channel) -> str:
    words = ["channel", ch.name, ch.net]
    if ch.scale != 1.0:
        words.append(f"scale={format_number(ch.scale)}")
    if ch.unit:
        words.append(f"unit={ch.unit}")
    if ch.var:
        words.append(f"var={ch.var}")
    return _with_comment(" ".join(words), ch.comment)


def _format_table(tb: Table) -> list[str]:
    if tb.source:
        return [_with_comment(" ".join(["table", tb.name, *(f"{k}={v}" for k, v in tb.source)]), tb.comment)]
    rows = [f"  {format_number(x)} {format_number(y)}" for x, y in zip(tb.x, tb.y)]
    return [_with_comment(f"table {tb.name}", tb.comment), *rows, "end"]


def _format_include(inc: Include) -> str:
    words = ["include", inc.prefix, inc.path, *(f"{k}={v}" for k, v in inc.bindings)]
    return _with_comment(" ".join(words), inc.comment)


def _with_comment(line: str, comment: str) -> str:
    return f"{line:<40} # {comment}" if comment else line


def _header(board: Board, key: str) -> list[str]:
    if key == "title" and board.title:
        return [f"title {board.title}"]
    if key == "profile":
        return [f"profile {board.profile}"]
    if key == "operate" and board.operate is not None:
        return [f"operate {board.operate.text}"]
    if key == "time":
        tb = board.time
        return [f"time {tb.unit} per_second={format_number(tb.per_second)} start={format_number(tb.start)}"]
    if key == "problem" and board.problem:
        return [f"problem {board.problem}"]
    return []


_HEADERS = ("title", "profile", "operate", "time", "problem")


def write_board(board: Board) -> str:
    """The text of a board; statements keep the order (and comments) they were read in."""
    order = list(board.order) or _canonical_order(board)
    written_headers = {k for k, _ in order if k in _HEADERS}
    lines: list[str] = []
    for key, index in order:
        if key == "blank":
            lines.append("")
        elif key == "comment":
            lines.append("#" + board.comments[index].text)
        elif key in _HEADERS:
            note = dict(board.header_comments).get(key, "")
            lines.extend(_with_comment(line, note) for line in _header(board, key))
        elif key == "param":
            p = board.params[index]
            lines.append(_with_comment(f"param {p.name} = {p.expr.text}", p.comment))
        elif key == "table":
            lines.extend(_format_table(board.tables[index]))
        elif key == "element":
            lines.append(format_element(board.elements[index]))
        elif key == "channel":
            lines.append(_format_channel(board.channels[index]))
        elif key == "include":  # written back as written; its flattened elements are not in `order`
            lines.append(_format_include(board.includes[index]))
    # headers set on a board after it was read (e.g. by a generator) still get written
    missing = [h for k in _HEADERS if k not in written_headers for h in _header(board, k)
               if k != "profile" or board.profile != "ideal"]
    return "\n".join(missing + lines) + "\n"


def _canonical_order(board: Board) -> list[tuple[str, int]]:
    order: list[tuple[str, int]] = [(k, 0) for k in _HEADERS]
    order += [("param", i) for i in range(len(board.params))]
    order += [("table", i) for i in range(len(board.tables))]
    order += [("element", i) for i in range(len(board.elements))]
    order += [("channel", i) for i in range(len(board.channels))]
    return order
