"""Documents that are generated from code stay in step with it."""

from __future__ import annotations

from analogsim.netlist.reference import BEGIN, END, grammar_markdown

from .conftest import ROOT


def test_patchboard_format_doc_shows_the_parsers_table():
    text = (ROOT / "docs" / "patchboard-format.md").read_text()
    shown = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert shown == grammar_markdown().strip()
