"""The symbols of the computer diagrams: each kind names its shape and the
settings it writes; a shape the diagram does not know is drawn as a labelled box."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import pytest

import analogsim.elements as elements
from analogsim import loads
from analogsim.diagram import draw_board, element_settings
from analogsim.diagram.symbols import SHAPES, Box, drawer_of, shape_of
from analogsim.elements import ELEMENTS, ElementRule, ParamSpec, Symbol, element_rule

from tests.support import board_text

SVG = "{http://www.w3.org/2000/svg}"


@pytest.mark.parametrize("kind", sorted(ELEMENTS))
def test_every_kind_names_a_shape_the_diagram_knows(kind):
    rule = ELEMENTS[kind]
    assert rule.symbol.shape in SHAPES
    # a shape is named for the drawing, never for a kind
    assert rule.symbol.shape not in ELEMENTS
    for name in rule.symbol.shown:
        assert rule.param_spec(name) is not None, f"{kind}: the symbol writes {name!r}, not a setting of the kind"


def test_the_boards_symbols_come_from_their_kinds_shapes():
    board = loads(board_text(
        "R1 ref -r value=-1",
        "P1 pot k -r k=0.25",
        "A1 int x k*10 ic=-0.5",
        "A2 int y x ic=x",
        "A3 lim l x y lo=-0.5 hi=0.25",
    ))
    settings = element_settings(board)
    assert settings == {"R1": "−1", "P1": "0.25", "A1": "IC −0.5", "A2": None, "A3": "−0.5 … 0.25"}
    assert shape_of(board.elements[2]).ic is not None


_ODD = ElementRule(
    kind="odd",
    aliases=("oddity",),
    prefix="Q",
    family="test",
    min_inputs=1,
    max_inputs=2,
    gains=False,
    ports=("u", "v"),
    params=(ParamSpec("w", "expr", default="0.5"),),
    equation="out = u",
    doc="a kind for this test only",
    watched=False,
    emit=lambda el, ctx: ctx.net(el.inputs[0].net),
    symbol=Symbol(shape="no-such-shape", label="odd one", settings="w={w}"),
)


@pytest.fixture
def odd_kind(monkeypatch):
    """A kind whose symbol has a shape no drawer knows, registered for one test."""
    monkeypatch.setitem(ELEMENTS, _ODD.kind, _ODD)
    for alias in (_ODD.kind, *_ODD.aliases):
        monkeypatch.setitem(elements.ALIASES, alias, _ODD)
    assert element_rule("oddity") is _ODD
    return _ODD


def _group(path, gid):
    for g in ET.parse(path).iter(f"{SVG}g"):
        if g.get("id") == gid:
            return g
    raise AssertionError(f"no group {gid} in {path}")


def test_a_kind_of_an_unknown_shape_is_drawn_as_a_labelled_box(odd_kind, tmp_path):
    board = loads(board_text(
        "R1 ref r value=+1",
        "Q1 odd q r r",
        "A1 inv -q q",
    ))
    q1 = board.elements[1]
    assert type(drawer_of(q1)) is Box
    shape = shape_of(q1)
    assert len(shape.inputs) == 2 and shape.output[1] == 0.0
    out = tmp_path / "odd.svg"
    layout = draw_board(board, out)
    assert {"R1", "Q1", "A1"} == set(layout.placed)
    # the outline is a box: one closed sub-path through four corners, two x and two y
    (path,) = _group(out, "symbol-Q1").iter(f"{SVG}path")
    d = path.get("d").split()
    assert d[0] == "M" and d[-1] == "z" and d.count("M") == 1
    numbers = [float(w) for w in d if w not in ("M", "L", "z")]
    corners = set(zip(numbers[0::2], numbers[1::2]))
    assert len(corners) == 4
    assert len({x for x, _ in corners}) == 2 and len({y for _, y in corners}) == 2
    texts = ["".join(t.itertext()).strip() for t in ET.parse(out).iter(f"{SVG}text")]
    for expected in ("Q1", "odd one", "u", "v", "w=0.5"):
        assert expected in texts


def test_the_generic_box_labels_a_kind_without_a_label_by_its_name(odd_kind, monkeypatch, tmp_path):
    plain = dataclasses.replace(_ODD, symbol=Symbol(shape="no-such-shape"))
    monkeypatch.setitem(ELEMENTS, plain.kind, plain)
    monkeypatch.setitem(elements.ALIASES, plain.kind, plain)
    out = tmp_path / "plain.svg"
    draw_board(loads(board_text("R1 ref r", "Q1 odd q r")), out)
    texts = ["".join(t.itertext()).strip() for t in ET.parse(out).iter(f"{SVG}text")]
    assert "Q1" in texts and "odd" in texts
