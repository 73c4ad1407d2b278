"""The figures of a drawing (`analogsim draw --stats`), on geometries made by hand."""

from __future__ import annotations

import json
import math

import pytest

from analogsim.diagram.figures import figures
from analogsim.diagram.geometry import geometry

from tests.support import BOARDS, laid_out


def _geometry(*wires, elements=(), pens=(), sheet=(300.0, 400.0)):
    return {
        "sheet": list(sheet),
        "elements": [{"name": n, "box": list(b), "nets": list(nets)} for n, b, nets in elements],
        "pens": [{"name": n, "net": net, "box": list(b)} for n, net, b in pens],
        "wires": [{"net": net, "points": [list(p) for p in pts]} for net, pts in wires],
        "junctions": [],
    }


def test_a_crossing_of_two_nets_is_counted_once():
    g = _geometry(("a", [(0, 50), (100, 50)]), ("b", [(50, 0), (50, 100)]))
    f = figures(g)
    assert (f.crossings, f.near_parallel, f.touches, f.through_boxes, f.bends) == (1, 0, 0, 0, 0)
    assert f.length == pytest.approx(200 / 500)


def test_a_wire_split_at_the_crossing_still_crosses_and_one_net_never_crosses_itself():
    g = _geometry(
        ("a", [(0, 50), (100, 50)]),
        ("b", [(50, 0), (50, 50)]),
        ("b", [(50, 50), (50, 100)]),
        ("a", [(20, 0), (20, 100)]),  # a crossing a: a junction's business, not a crossing
    )
    assert figures(g).crossings == 1


def test_wires_that_only_meet_end_to_end_or_at_a_corner_do_not_cross():
    g = _geometry(("a", [(0, 50), (100, 50)]), ("b", [(100, 50), (100, 100)]), ("c", [(0, 60), (0, 100)]))
    f = figures(g)
    assert f.crossings == 0
    assert f.touches == 1  # b starts on a's end: it reads as a junction


def test_the_end_of_one_net_on_another_nets_wire_is_a_touch():
    g = _geometry(("a", [(0, 50), (100, 50)]), ("b", [(50, 50), (50, 100)]))
    f = figures(g)
    assert (f.crossings, f.touches) == (0, 1)


@pytest.mark.parametrize(
    "gap, overlap, expected",
    [(5.0, 30.0, 1), (0.0, 30.0, 1), (6.0, 30.0, 0), (8.0, 30.0, 0), (5.0, 10.0, 0), (5.0, 12.0, 1)],
)
def test_a_near_parallel_run_is_closer_than_6_pt_over_more_than_10_pt(gap, overlap, expected):
    g = _geometry(("a", [(0, 50), (100, 50)]), ("b", [(100 - overlap, 50 + gap), (200, 50 + gap)]))
    assert figures(g).near_parallel == expected
    # the same, turned upright
    g = _geometry(("a", [(50, 0), (50, 100)]), ("b", [(50 + gap, 100 - overlap), (50 + gap, 200)]))
    assert figures(g).near_parallel == expected


def test_one_nets_pieces_along_another_are_one_run():
    g = _geometry(("a", [(0, 50), (100, 50)]), ("b", [(0, 53), (40, 53)]), ("b", [(40, 53), (90, 53)]))
    assert figures(g).near_parallel == 1
    g = _geometry(("a", [(0, 50), (100, 50)]), ("a", [(0, 53), (100, 53)]))
    assert figures(g).near_parallel == 0  # one net beside itself


def test_a_wire_through_a_box_it_does_not_connect_to():
    box = (40, 40, 60, 60)
    through = _geometry(("a", [(0, 50), (100, 50)]), elements=[("A1", box, ["x", "y"])])
    assert figures(through).through_boxes == 1
    own = _geometry(("x", [(0, 50), (100, 50)]), elements=[("A1", box, ["x", "y"])])
    assert figures(own).through_boxes == 0
    along_the_edge = _geometry(("a", [(0, 40), (100, 40)]), elements=[("A1", box, ["x"])])
    assert figures(along_the_edge).through_boxes == 0
    twice = _geometry(("a", [(0, 50), (100, 50)]), ("a", [(50, 0), (50, 100)]), elements=[("A1", box, [])])
    assert figures(twice).through_boxes == 1  # one net, one box
    pen = _geometry(("a", [(0, 50), (100, 50)]), pens=[("x", "x", box)])
    assert figures(pen).through_boxes == 1


def test_bends_are_the_corners_of_a_net():
    g = _geometry(("a", [(0, 0), (10, 0), (10, 20), (30, 20)]), ("a", [(10, 5), (0, 5)]))
    # two corners; the tee at (10, 5) is a junction, not a bend
    assert figures(g).bends == 2
    length = 10 + 20 + 20 + 10
    assert figures(g).length == pytest.approx(length / math.hypot(300, 400))


def test_a_slanted_wire_is_refused():
    with pytest.raises(ValueError, match="not horizontal or vertical"):
        figures(_geometry(("a", [(0, 0), (10, 10)])))


def test_draw_writes_the_geometry_and_prints_its_figures(cli, tmp_path):
    out = tmp_path / "g.json"
    status, stdout, err = cli("draw", BOARDS / "damped_oscillator.board", "--geometry", out, "--stats")
    assert status == 0, err
    g = json.loads(out.read_text())
    assert set(g) == {"sheet", "elements", "pens", "wires", "junctions"}
    assert {e["name"] for e in g["elements"]} == {"A1", "A2", "A3", "P1", "P2"}
    f = figures(g)
    assert f"crossings               {f.crossings}" in stdout
    assert "wire length / diagonal" in stdout
    for e in g["elements"]:
        x0, y0, x1, y1 = e["box"]
        assert 0 <= x0 < x1 <= g["sheet"][0] and 0 <= y0 < y1 <= g["sheet"][1]


def test_draw_refuses_a_geometry_not_json_and_nothing_to_do(cli, tmp_path):
    status, _, err = cli("draw", BOARDS / "damped_oscillator.board", "--geometry", tmp_path / "g.txt")
    assert status == 2 and "--geometry" in err and ".json" in err
    status, _, err = cli("draw", BOARDS / "damped_oscillator.board")
    assert status == 2 and "nothing to do" in err


# -- the boards of patchboards/ -------------------------------------------------------------------
#: Crossings and wire length / diagonal of the grid layout that came before the layered one
#: (docs/diagrams.md).
BEFORE = {
    "balloon_coupled": (11, 3.97), "balloon_coupled_ramp": (15, 4.34), "balloon_coupled_seg2": (11, 3.97),
    "balloon_modal": (12, 2.85), "balloon_modal_ramp": (10, 3.62), "balloon_modal_seg2": (12, 2.85),
    "bouncing_ball": (5, 3.47), "damped_oscillator": (1, 2.42), "decay_chain": (1, 1.65),
    "euler_system_function": (11, 4.65), "fig25_system_function_w0p1": (108, 11.05),
    "fig26_system_function_w0p01": (126, 11.75), "harmonic_oscillator": (0, 1.60),
    "launch_vehicle_adjoint": (183, 13.67), "launch_vehicle_forward": (208, 13.26), "lorenz": (28, 6.86),
    "mass_spring_damper": (2, 2.15), "overload_demo": (0, 1.64), "sysfun_sweep": (159, 13.81),
    "van_der_pol": (10, 4.24), "wind_filter_0_20km": (39, 6.28), "wind_filter_adjoint": (46, 5.77),
    "wind_filter_forward": (39, 6.28),
}
BOARD_FILES = sorted(BOARDS.glob("*.board"))


#: Boards added after the layered layout (their kinds had no symbol in the grid layout): held
#: to at most one crossing for every two elements.
LATER = {"delay_demo", "division", "kepler_orbit", "pendulum_large", "projectile_drag", "square_root", "track_hold"}


def test_every_board_of_patchboards_is_measured():
    assert sorted([*BEFORE, *LATER]) == sorted(p.stem for p in BOARD_FILES)


@pytest.mark.parametrize("path", BOARD_FILES, ids=[p.stem for p in BOARD_FILES])
def test_the_drawing_of_every_board_reads(path):
    layout = laid_out(path.stem)
    board = layout.board
    f = figures(geometry(layout))
    assert (f.near_parallel, f.through_boxes, f.touches) == (0, 0, 0)
    if path.stem in LATER:
        assert 2 * f.crossings <= len(board.elements), f"{f.crossings} crossings of {len(board.elements)} elements"
        assert f.length <= 7.0
        return
    crossings, _ = BEFORE[path.stem]
    if len(board.elements) >= 20:
        assert 3 * f.crossings <= crossings, f"{f.crossings} crossings, before {crossings}"
    else:
        assert f.crossings <= crossings, f"{f.crossings} crossings, before {crossings}"
    assert f.length <= 7.0
