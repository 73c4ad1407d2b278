"""Computer diagrams (`analogsim draw`): every board of patchboards/ drawn, its
SVG read back; the layout's wires checked as a circuit; placement hints."""

from __future__ import annotations

import functools
import itertools
import re
import xml.etree.ElementTree as ET
from collections import Counter, defaultdict

import numpy as np
import pytest
from matplotlib.font_manager import FontProperties
from matplotlib.textpath import text_to_path

from analogsim import loads
from analogsim.diagram import draw_board, element_settings, layout_board, placement_hints, render
from analogsim.elements import ELEMENTS
from analogsim.netlist.writer import format_number
from analogsim.diagram.hops import crossings
from analogsim.diagram.items import Item
from analogsim.diagram.layers import columns, feedback, shifts
from analogsim.diagram.layout import SYMBOL_X, _drops, _gutters, _lighter, _stack, connections
from analogsim.diagram.order import columns_of
from analogsim.errors import BoardError
from analogsim.netlist import load_board

from tests.support import BOARDS, board_text, laid_out

SVG = "{http://www.w3.org/2000/svg}"
BOARD_FILES = sorted(BOARDS.glob("*.board"))
_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _svg_symbols(path):
    """Designator -> bounding box (x0, y0, x1, y1) of its symbol's outline, read
    from the path data of the group ``symbol-DESIGNATOR``; and every text."""
    boxes, placed = _svg_read(path)
    return boxes, [t for t, _ in placed]


def _svg_read(path):
    """As :func:`_svg_symbols`, every text with where it stands: (text, x, y)."""
    tree = ET.parse(path)
    boxes = {}
    for g in tree.iter(f"{SVG}g"):
        gid = g.get("id", "")
        if not gid.startswith("symbol-"):
            continue
        nums = [float(v) for p in g.iter(f"{SVG}path") for v in _NUMBER.findall(p.get("d", ""))]
        xs, ys = nums[0::2], nums[1::2]
        boxes[gid[len("symbol-"):]] = (min(xs), min(ys), max(xs), max(ys))
    texts = [_text_extent(t) for t in tree.iter(f"{SVG}text")]
    return boxes, texts


@functools.lru_cache(maxsize=None)
def _width(text: str, size: float, style: str, weight: str) -> float:
    font = FontProperties(family="DejaVu Sans", style=style, weight=weight, size=size)
    return text_to_path.get_text_width_height_descent(text, font, ismath=False)[0] if text else 0.0


def _text_extent(t):
    """(text, (x0, y0, x1, y1)): where an SVG text lies, from its anchor, size and font."""
    text = "".join(t.itertext()).strip()
    style = dict(kv.strip().split(":", 1) for kv in t.get("style", "").split(";") if ":" in kv)
    size = float(style.get("font-size", "0px").strip().rstrip("px"))
    anchor = style.get("text-anchor", "start").strip()
    if t.get("x") is None:  # a line of a text of several lines
        x, y = (float(v) for v in re.fullmatch(r"translate\((\S+) (\S+)\)", t.get("transform")).groups())
    else:
        x, y = float(t.get("x")), float(t.get("y"))
    w = _width(text, size, style.get("font-style", "normal").strip(), style.get("font-weight", "400").strip())
    x0 = {"start": x, "middle": x - w / 2, "end": x - w}[anchor]
    return text, (x0, y - size, x0 + w, y + 0.3 * size)


def _sheet(path) -> tuple[float, float]:
    _, _, w, h = (float(v) for v in ET.parse(path).getroot().get("viewBox").split())
    return w, h


def _written(board) -> Counter:
    """What the diagram must write: every designator, every setting (pot settings, ICs,
    references, limits, tables), every input gain."""
    want = Counter(el.designator for el in board.elements)
    want.update(text for text in element_settings(board).values() if text)
    for el in board.elements:
        if ELEMENTS[el.kind].gains:
            want.update(format_number(inp.gain) for inp in el.inputs)
    return want


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@pytest.mark.parametrize("path", BOARD_FILES, ids=[p.stem for p in BOARD_FILES])
def test_draw_writes_every_designator_and_no_symbols_overlap(cli, tmp_path, path):
    out = tmp_path / f"{path.stem}.svg"
    status, stdout, stderr = cli("draw", path, "-o", out)
    assert status == 0, stderr
    assert f"wrote {out}" in stdout
    board = load_board(path)
    boxes, placed = _svg_read(out)
    texts = [t for t, _ in placed]
    designators = [el.designator for el in board.elements]
    assert sorted(boxes) == sorted(designators)
    assert set(designators) <= set(texts)
    missing = _written(board) - Counter(texts)
    assert not missing, f"{path.name}: not written: {dict(missing)}"
    width, height = _sheet(out)
    for text, (x0, y0, x1, y1) in placed:
        assert 0 <= x0 and x1 <= width and 0 <= y0 and y1 <= height, f"{path.name}: {text!r} is not all on the sheet"
    for (a, ba), (b, bb) in itertools.combinations(boxes.items(), 2):
        assert not _overlap(ba, bb), f"{path.name}: symbols {a} and {b} overlap: {ba} {bb}"


# -- the wires, as a circuit ----------------------------------------------------------------------
def _components(segments):
    """Union-find over the points of one net's wires (a point on a wire joins it)."""
    parent = {}

    def find(p):
        parent.setdefault(p, p)
        while parent[p] != p:
            parent[p] = parent[parent[p]]
            p = parent[p]
        return p

    def key(x, y):
        return (round(x, 6), round(y, 6))

    points = {key(x, y) for s in segments for x, y in ((s.x0, s.y0), (s.x1, s.y1))}
    for s in segments:
        on = [p for p in points if _on(s, *p)]
        for p in on:
            parent.setdefault(p, p)
            a, b = find(p), find(on[0])
            parent[a] = b
    return find, key


def _on(s, x, y) -> bool:
    lo_x, hi_x = sorted((s.x0, s.x1))
    lo_y, hi_y = sorted((s.y0, s.y1))
    return lo_x - 1e-6 <= x <= hi_x + 1e-6 and lo_y - 1e-6 <= y <= hi_y + 1e-6


@pytest.mark.parametrize("name", ["fig25_system_function_w0p1", "bouncing_ball", "lorenz", "balloon_coupled_ramp"])
def test_every_patch_cord_is_a_connected_wire(name):
    layout = laid_out(name)
    board = layout.board
    by_net = defaultdict(list)
    for s in layout.segments:
        assert s.x0 == s.x1 or s.y0 == s.y1, "wires run horizontally or vertically"
        by_net[s.net].append(s)
    for net, src, dst, port in connections(board):
        find, key = _components(by_net[net])
        a = key(*layout.placed[src].out())
        b = key(*layout.placed[dst].port(port))
        assert find(a) == find(b), f"{net}: {src} is not wired to {dst}.{port}"


@pytest.mark.parametrize("name", ["fig25_system_function_w0p1", "bouncing_ball", "lorenz", "balloon_coupled_ramp"])
def test_wires_of_different_nets_never_run_together_nor_through_symbols(name):
    layout = laid_out(name)
    segs = layout.segments
    for a, b in itertools.combinations(segs, 2):
        if a.net == b.net:
            continue
        if a.y0 == a.y1 == b.y0 == b.y1 or abs(a.y0 - b.y0) < 1e-9 and a.y0 == a.y1 and b.y0 == b.y1:
            lo, hi = max(min(a.x0, a.x1), min(b.x0, b.x1)), min(max(a.x0, a.x1), max(b.x0, b.x1))
            assert hi - lo < 1e-9, f"{a.net} and {b.net} run together at y={a.y0}"
        if abs(a.x0 - a.x1) < 1e-12 and abs(b.x0 - b.x1) < 1e-12 and abs(a.x0 - b.x0) < 1e-9:
            lo, hi = max(min(a.y0, a.y1), min(b.y0, b.y1)), min(max(a.y0, a.y1), max(b.y0, b.y1))
            assert hi - lo < 1e-9, f"{a.net} and {b.net} run together at x={a.x0}"
    eps = 1e-6
    for p in layout.placed.values():
        x0, y0, x1, y1 = p.box()
        for s in segs:
            sx0, sx1 = sorted((s.x0, s.x1))
            sy0, sy1 = sorted((s.y0, s.y1))
            inside = sx0 < x1 - eps and sx1 > x0 + eps and sy0 < y1 - eps and sy1 > y0 + eps
            assert not inside, f"a wire of {s.net} crosses {p.designator}"


@pytest.mark.parametrize("name", ["launch_vehicle_forward", "fig26_system_function_w0p01", "bouncing_ball"])
def test_no_label_overlaps_another_nor_lies_on_another_symbol(name):
    import matplotlib.pyplot as plt

    fig, layout = render(load_board(BOARDS / f"{name}.board"))
    try:
        ax = fig.axes[0]
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        to_data = ax.transData.inverted()
        boxes = [(t.get_text(), t.get_window_extent(renderer).transformed(to_data)) for t in ax.texts if t.get_text()]
    finally:
        plt.close(fig)
    assert len(boxes) > 2 * len(layout.placed)
    for (a, ba), (b, bb) in itertools.combinations(boxes, 2):
        w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
        h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
        assert w <= 0.01 or h <= 0.01, f"labels {a!r} and {b!r} overlap"
    for text, box in boxes:
        cx, cy = (box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2
        for p in layout.placed.values():
            x0, y0, x1, y1 = p.box()
            if x0 <= cx <= x1 and y0 <= cy <= y1:
                continue  # a label of this symbol, written inside it
            w, h = min(box.x1, x1) - max(box.x0, x0), min(box.y1, y1) - max(box.y0, y0)
            assert w <= 0.02 or h <= 0.02, f"label {text!r} lies on {p.designator}"


def test_a_chain_of_integrators_is_drawn_left_to_right_on_one_row():
    layout = laid_out("harmonic_oscillator")
    cols = {d: (p.col, p.row) for d, p in layout.placed.items()}
    assert cols == {"A1": (0, 0), "A2": (1, 0), "A3": (2, 0)}


def test_summing_points_start_rows_and_their_pots_stand_before_them():
    # Figure 25: the two equations (36), (37) are each a row A2 -> P5 -> A3 -> P6 -> A4
    placed = laid_out("fig25_system_function_w0p1").placed
    for chain in (("A2", "P5", "A3", "P6", "A4"), ("A6", "P11", "A7", "P12", "A8")):
        assert len({placed[d].row for d in chain}) == 1, chain
        cols = [placed[d].col for d in chain]
        assert cols == sorted(cols) and len(set(cols)) == len(cols)
    # the sign changers of -Hr and -Hi, whose wires run back anyway, stand among their
    # readers, the terms before the summing points, not at the end of the rows: their
    # outputs run into the channels their readers read from
    for changer, readers in (("A5", ("P4", "P8")), ("A9", ("P9",))):
        reads = [placed[r].col - 1 + placed[r].turned for r in readers]
        assert min(reads) <= placed[changer].col <= max(reads), changer
    for pot, amplifier in (("P10", "A6"), ("P5", "A3"), ("P11", "A7")):
        assert not placed[pot].turned and placed[pot].col == placed[amplifier].col - 1, pot  # just before what it feeds
    # the pots that read the feedback wires stand turned round in the column of what they
    # feed: the wire coming back from the right ends at them, not past them
    for pot, amplifier in (("P2", "A10"), ("P3", "A10"), ("P7", "A11"), ("P8", "A11")):
        assert placed[pot].turned and placed[pot].col == placed[amplifier].col, pot
        assert placed[pot].out()[0] < placed[pot].port(0)[0], pot  # its output on the left


def test_a_turned_pot_feeds_its_amplifier_down_the_room_beside_the_inputs():
    # Figure 25: P7 stands turned round just above A11 and feeds its first input; its wire
    # drops beside A11's inputs, not out into the channel before the column and back
    layout = laid_out("fig25_system_function_w0p1")
    pot, amplifier = layout.placed["P7"], layout.placed["A11"]
    assert pot.turned and pot.col == amplifier.col
    xs = [x for w in layout.wires if w.net == pot.element.output for x, _ in w.points]
    assert amplifier.x - SYMBOL_X < min(xs) < amplifier.x
    assert max(xs) == pytest.approx(pot.out()[0])


def test_a_drop_across_other_wires_is_taken_only_where_it_crosses_no_more_of_them(monkeypatch):
    # Figure 26: P13 and P14 feed inputs of A2 and A6 past the taps of their other inputs;
    # their drops cross those taps once each, where their lanes crossed as many wires
    layout = laid_out("fig26_system_function_w0p01")
    board = layout.board
    for pot, amplifier in (("P13", "A2"), ("P14", "A6")):
        xs = [x for w in layout.wires if w.net == layout.placed[pot].element.output for x, _ in w.points]
        assert layout.placed[amplifier].x - SYMBOL_X < min(xs), pot
    monkeypatch.setattr("analogsim.diagram.layout._crossing_gutters", lambda *a: {})
    lanes = layout_board(board)
    assert sum(map(len, crossings(layout.wires).values())) <= sum(map(len, crossings(lanes.wires).values()))
    assert _wire(layout) < _wire(lanes)


def _wire(layout) -> float:
    return sum(abs(q[0] - p[0]) + abs(q[1] - p[1]) for w in layout.wires for p, q in zip(w.points, w.points[1:]))


def test_an_element_leaves_the_tallest_column_only_where_the_signal_still_flows_left_to_right():
    # the launch vehicle's column of products, sign changers and function generators sets
    # the drawing's height; an element may move to a column beside it, never a pot (it
    # stands just before what it feeds) and never against a cord that is not feedback
    board = load_board(BOARDS / "launch_vehicle_forward.board")
    conns, hints = connections(board), placement_hints(board)
    col, turned = columns(board, conns, hints, False)
    back = feedback(board, conns)
    moves = shifts(board, conns, hints, col, turned)
    assert moves
    for name, to in moves:
        assert abs(to - col[name]) == 1 and ELEMENTS[board.element(name).kind].symbol.shape != "potentiometer"
        moved = {**col, name: to}
        assert all(moved[c.reader] > moved[c.source] for c in conns if (c.source, c.reader) not in back), name
    texts = element_settings(board)
    tallest = max(_stack(c) for c in columns_of(board, conns, col, texts, hints, turned))
    for moved, _ in _lighter(board, conns, hints, (col, turned)):
        assert max(_stack(c) for c in columns_of(board, conns, moved, texts, hints, turned)) < tallest


def _column(*ends):
    """Items of one column, each with one end (net, depth) on its left."""
    return [Item(f"I{i}", 1, left=[(net, 0.0)]) for i, (net, _) in enumerate(ends)], {f"I{i}": d for i, (_, d) in enumerate(ends)}


@pytest.mark.parametrize(
    "ends, fed_from_the_left, expected",
    [
        ((("n", 1.0), ("n", 3.0)), False, {0: {"n"}}),
        ((("n", 1.0), ("m", 2.0), ("n", 3.0)), False, {}),  # m's tap would cross n's drop
        ((("n", 1.0), ("n", 3.0), ("m", 4.0)), False, {0: {"n"}}),
        ((("n", 1.0), ("n", 3.0)), True, {}),  # n also leaves the column before: it needs its lane
    ],
)
def test_a_net_drops_beside_the_inputs_only_where_no_other_wire_enters_between(ends, fed_from_the_left, expected):
    column, at = _column(*ends)
    before = [Item("S", 0, right=[("n", 0.0)] if fed_from_the_left else [])]
    depth = {it: at.get(it.name, 0.0) for it in [*before, *column]}
    assert _gutters(_drops([before, column], depth)) == expected


def test_a_hint_keeps_a_pot_the_one_way_round_in_its_column(tmp_path):
    # P2 reads the feedback wire H̄r' and is drawn turned round, unless a hint pins it
    for name in ("wind_coefficients.csv", "system_function_w0p1.problem"):
        (tmp_path / name).write_text((BOARDS / name).read_text())
    text = (BOARDS / "fig25_system_function_w0p1.board").read_text()
    path = tmp_path / "fig25.board"
    path.write_text(text.replace("k=0.5           # 0.5 H̄r' of", "k=0.5           # @place col=2 0.5 H̄r' of", 1))
    placed = layout_board(load_board(path)).placed
    assert placed["P2"].col == 2 and not placed["P2"].turned
    assert placed["P2"].out()[0] > placed["P2"].port(0)[0]


def test_draw_writes_png_and_pdf_and_refuses_other_suffixes(cli, tmp_path):
    board = BOARDS / "damped_oscillator.board"
    for suffix in (".png", ".pdf"):
        status, _, err = cli("draw", board, "-o", tmp_path / f"d{suffix}")
        assert status == 0, err
        assert (tmp_path / f"d{suffix}").stat().st_size > 1000
    status, _, err = cli("draw", board, "-o", tmp_path / "d.jpg")
    assert status == 2
    assert "d.jpg: a diagram is written as .svg, .png, .pdf" in err
    assert not (tmp_path / "d.jpg").exists()


def test_the_same_board_draws_the_same_svg_whatever_the_hash_seed(tmp_path):
    # (string hashing differs from one interpreter to the next: no set order may reach the layout)
    import os
    import subprocess
    import sys

    board = BOARDS / "fig25_system_function_w0p1.board"
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        subprocess.run([sys.executable, "-m", "analogsim.cli", "draw", str(board), "-o", str(tmp_path / f"{seed}.svg")], check=True, env=env, capture_output=True)
    assert (tmp_path / "1.svg").read_bytes() == (tmp_path / "2.svg").read_bytes()


def test_pot_settings_ics_and_gains_are_written_as_numbers(tmp_path):
    board = load_board(BOARDS / "damped_oscillator.board")
    draw_board(board, tmp_path / "d.svg")
    _, texts = _svg_symbols(tmp_path / "d.svg")
    assert texts.count("0.4") == 2  # P1 and P2
    assert "IC −0.5" in texts and "IC 0" in texts
    assert "10" in texts and texts.count("1") >= 2  # the gains of A1, A2


# -- placement hints ------------------------------------------------------------------------------
_HINTED = board_text(
    "title hints",
    "operate 1",
    "A1  int  xdot  x   ic=0      # xdot  @place col=4 row=2",
    "A2  int  -x    xdot ic=-0.5  # @place row=3 the second integrator",
    "A3  inv  x     -x",
)


def test_place_hints_pin_elements_to_their_cells():
    board = loads(_HINTED, "h.board")
    hints = placement_hints(board)
    assert (hints["A1"].col, hints["A1"].row) == (4, 2)
    assert (hints["A2"].col, hints["A2"].row) == (None, 3)
    placed = layout_board(board).placed
    assert (placed["A1"].col, placed["A1"].row) == (4, 2)
    assert placed["A2"].row == 3
    assert loads(board.write(), "h.board") == board  # a hint is a comment: written back as read
    assert "@place col=4 row=2" in board.write()


@pytest.mark.parametrize(
    "comment, message",
    [
        ("@place", r"h.board:3:1: error: A1: @place without col= or row=; expected `@place col=N row=M`"),
        ("@place col=-1", r"h.board:3:1: error: A1: @place col='-1': expected a whole number from 0 to 200"),
        ("@place col=2.5", r"@place col='2.5': expected a whole number"),
        ("@place column=2", r"A1: @place has no setting 'column'; expected col= and/or row="),
        ("@place col=1 col=2", r"A1: @place col= given twice"),
        ("@place row", r"A1: @place expects `col=N row=M`, found 'row'"),
        ("@place col=1 @place row=2", r"A1: @place given twice in one comment"),
    ],
)
def test_bad_place_hints_name_the_element_line(comment, message):
    text = board_text("title hints", "operate 1", f"A1 int x -x ic=0 # {comment}", "A2 inv -x x")
    with pytest.raises(BoardError, match=re.escape(message) if message.startswith("h.board") else message):
        placement_hints(loads(text, "h.board"))


def test_two_elements_pinned_to_one_cell_are_refused(cli, tmp_path):
    path = tmp_path / "h.board"
    path.write_text(board_text("title hints", "operate 1", "A1 int x -x ic=0 # @place col=0 row=0", "A2 inv -x x # @place col=0 row=0"))
    status, _, err = cli("draw", path, "-o", tmp_path / "h.svg")
    assert status == 2
    assert err.strip() == f"{path}:4:1: error: A2: @place col=0 row=0 is the cell of A1 (line 3); expected one element per cell"


def test_elements_of_an_included_block_ignore_the_blocks_hints(tmp_path):
    (tmp_path / "block.board").write_text(board_text("title block", "P1 pot y x k=0.5 # @place col=7 row=7", "A1 inv -y y"))
    main = tmp_path / "main.board"
    main.write_text(board_text("title main", "operate 1", "R1 ref x value=1", "include X1 block.board x=x", "A2 inv z X1.-y # @place col=3 row=1"))
    board = load_board(main)
    assert set(placement_hints(board)) == {"A2"}
    placed = layout_board(board).placed
    assert (placed["A2"].col, placed["A2"].row) == (3, 1)
    assert (placed["X1.P1"].col, placed["X1.P1"].row) != (7, 7)


# -- the geometry (`draw --geometry`) agrees with the picture -------------------------------------
def _dark(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].min(axis=2) < 160


@pytest.mark.parametrize("name", ["fig25_system_function_w0p1", "lorenz", "bouncing_ball", "balloon_coupled_ramp"])
def test_the_geometrys_wires_drawn_alone_are_the_diagrams_wires(name):
    import matplotlib.pyplot as plt
    from scipy.ndimage import binary_dilation

    from analogsim.diagram import WIRE_PT
    from analogsim.diagram.geometry import geometry

    fig, layout = render(load_board(BOARDS / f"{name}.board"))
    try:
        ax = fig.axes[0]
        for artist in [*ax.texts, *ax.patches, *ax.lines]:
            artist.set_visible(str(artist.get_gid() or "").startswith("wire-"))
        fig.set_dpi(144)
        drawn = _dark(fig)
    finally:
        plt.close(fig)
    g = geometry(layout)
    width, height = g["sheet"]
    fig = plt.figure(figsize=(width / 72, height / 72), dpi=144)
    try:
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(0, width)
        ax.set_ylim(height, 0)
        ax.set_axis_off()
        for wire in g["wires"]:
            xs, ys = zip(*wire["points"])
            ax.plot(xs, ys, color="black", lw=WIRE_PT, solid_capstyle="projecting")
        alone = _dark(fig)
    finally:
        plt.close(fig)
    assert drawn.shape == alone.shape and drawn.sum() > 1000
    near = np.ones((13, 13), dtype=bool)  # 3 pt (the hops over the crossings rise 2.5 pt)
    extra = int((drawn & ~binary_dilation(alone, near)).sum())
    missing = int((alone & ~binary_dilation(drawn, near)).sum())
    assert (extra, missing) == (0, 0), f"{extra} dots of wire drawn that the geometry does not have, {missing} of it not drawn"


@pytest.mark.parametrize("name", ["fig25_system_function_w0p1", "lorenz", "launch_vehicle_forward"])
def test_junction_dots_stand_where_three_wires_of_a_net_meet_and_nowhere_else(name):
    layout = laid_out(name)
    ends: dict = defaultdict(Counter)
    for w in layout.wires:
        assert len(w.points) >= 2
        for p, q in zip(w.points, w.points[1:]):
            assert p[0] == q[0] or p[1] == q[1], f"{w.net}: a slanted wire"
        ends[w.net][w.points[0]] += 1
        ends[w.net][w.points[-1]] += 1
    meets = {p for count in ends.values() for p, n in count.items() if n >= 3}
    assert sorted(meets) == sorted(layout.dots)
    # a wire ends at a junction, at a port, or at a corner of its own: never on another net's wire
    from analogsim.diagram.figures import figures
    from analogsim.diagram.geometry import geometry

    assert figures(geometry(layout)).touches == 0
