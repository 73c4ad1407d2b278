"""The grammar table rendered as Markdown, for docs/patchboard-format.md.

The document carries the rendered table between two marker lines; a test
checks that it matches the table the parser uses.
"""

from __future__ import annotations

from ..elements import ELEMENTS
from ..io.grammar import markdown_cell as _cell
from .grammar import ELEMENT_FORM, STATEMENTS

__all__ = ["grammar_markdown", "BEGIN", "END"]

BEGIN = "<!-- grammar table: generated from analogsim/netlist/grammar.py -->"
END = "<!-- end of grammar table -->"


def grammar_markdown() -> str:
    lines = ["| statement | form | meaning | example |", "| --- | --- | --- | --- |"]
    for rule in STATEMENTS.values():
        meaning = rule.doc + (f"; block rows: {rule.block}" if rule.block else "")
        lines.append(f"| `{rule.keyword}` | `{_cell(rule.form)}` | {_cell(meaning)} | `{_cell(rule.example)}` |")
    lines.append(f"| element | `{_cell(ELEMENT_FORM)}` | one computing element (kinds below) | `A1 int xdot x ic=0` |")
    lines += ["", "| kind | aliases | letter | inputs | gains | settings | equation | notes |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for rule in ELEMENTS.values():
        settings = "; ".join(
            f"`{p.name}=`{' (required)' if p.required else f' (default {p.default})'}: {p.doc}" for p in rule.params
        ) or "—"
        ports = f" ({', '.join(rule.ports)})" if rule.ports else ""
        lines.append(
            f"| `{rule.kind}` | {', '.join(rule.aliases)} | {rule.prefix} | {rule.inputs_text}{ports} | "
            f"{'yes' if rule.gains else 'no'} | {_cell(settings)} | {_cell(rule.equation)} | {_cell(rule.doc)} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(grammar_markdown())
