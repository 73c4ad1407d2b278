"""The demo gallery: `analogsim demo`, its boards against closed forms, and
docs/gallery.md in step with the demos."""

from __future__ import annotations

import re

import numpy as np
import pytest

from analogsim.demos import DEMOS
from analogsim.cli.gallery import FIGURES, gallery_markdown
from analogsim.netlist import load_board
from analogsim.problem import load_problem
from analogsim.scaling.scaler import scale_problem

from tests.support import BOARDS, ROOT


def test_demo_list_shows_every_demo(cli):
    status, out, _ = cli("demo", "list")
    assert status == 0
    names = [line.split()[0] for line in out.splitlines()]
    assert names == list(DEMOS) and len(names) >= 8
    for name in ("harmonic-oscillator", "damped-oscillator", "van-der-pol", "lorenz", "bouncing-ball", "decay-chain", "fig25", "fig26"):
        assert name in names


@pytest.mark.parametrize("name", list(DEMOS))
def test_every_demo_passes_its_check(cli, name):
    status, out, err = cli("demo", name)
    assert status == 0, out + err
    assert out.startswith(f"demo {name}: ")
    assert "PASSED: worst" in out


def test_demo_plot_writes_the_diagram_and_the_picture(cli, tmp_path):
    status, out, err = cli("demo", "bouncing-ball", "--plot", tmp_path / "pics")
    assert status == 0, err
    for f in ("bouncing-ball-diagram.svg", "bouncing-ball.png"):
        path = tmp_path / "pics" / f
        assert path.stat().st_size > 5000
        assert f"wrote {path}" in out
    assert "C1" in (tmp_path / "pics" / "bouncing-ball-diagram.svg").read_text()


def test_an_unknown_demo_is_a_one_line_error(cli):
    status, out, err = cli("demo", "lorentz")
    assert status == 2 and out == ""
    assert err.strip().startswith("analogsim demo: error: no demo 'lorentz' (did you mean 'lorenz'?); the demos: harmonic-oscillator,")


@pytest.mark.parametrize("name", ["van_der_pol", "lorenz", "decay_chain"])
def test_the_scaled_demo_boards_are_what_the_scaler_writes(name):
    scaled = scale_problem(load_problem(BOARDS / f"{name}.problem"), problem_ref=f"{name}.problem")
    assert scaled.text == (BOARDS / f"{name}.board").read_text()


def test_decay_chain_against_batemans_closed_form():
    result = load_board(BOARDS / "decay_chain.board").run(samples=601)
    t = result.problem_t
    ka, kb = 0.5, 0.1
    a = np.exp(-ka * t)
    b = ka / (kb - ka) * (np.exp(-ka * t) - np.exp(-kb * t))
    got = result.problem_traces()
    np.testing.assert_allclose(got["a"], a, atol=1e-8)
    np.testing.assert_allclose(got["b"], b, atol=1e-8)
    np.testing.assert_allclose(got["c"], 1 - a - b, atol=1e-8)
    peak = np.log(ka / kb) / (ka - kb)  # the daughter's maximum, 4.02 h
    assert t[np.argmax(got["b"])] == pytest.approx(peak, abs=0.05)


def test_van_der_pol_settles_on_its_limit_cycle():
    # for mu = 1 the limit cycle's amplitude is 2.00862 (its period 6.6633)
    result = load_board(BOARDS / "van_der_pol.board").run(samples=4001)
    x = result.problem_traces()["x"]
    t = result.problem_t
    late = t > 12
    assert np.max(np.abs(x[late])) == pytest.approx(2.00862, abs=2e-3)
    assert not result.overloads


def test_gallery_page_is_in_step_with_the_demos():
    page = ROOT / "docs" / "gallery.md"
    assert page.read_text() == gallery_markdown(), "run `python -m analogsim.cli.gallery`"
    pictures = re.findall(r"\]\((figures/[^)]+)\)", page.read_text())
    assert len(pictures) == 2 * len(DEMOS)
    for rel in pictures:
        assert (ROOT / "docs" / rel).is_file(), rel
    assert all(rel.startswith(f"{FIGURES}/") for rel in pictures)


def test_readme_shows_the_reconstructed_figures_25_and_26():
    readme = (ROOT / "README.md").read_text()
    for fig in ("fig25", "fig26"):
        assert f"docs/figures/{fig}-diagram.svg" in readme
        assert (ROOT / "docs" / "figures" / f"{fig}-diagram.svg").is_file()


def test_kepler_orbit_keeps_to_its_ellipse_and_closes_after_one_period():
    result = load_board(BOARDS / "kepler_orbit.board").run(samples=2001)
    got = result.problem_traces()
    r, theta = got["r"], got["theta"]
    np.testing.assert_allclose(r, 0.75 / (1 + 0.5 * np.cos(theta)), atol=1e-8)  # r = p/(1 + e cos theta)
    assert theta[-1] == pytest.approx(2 * np.pi, abs=1e-8) and r[-1] == pytest.approx(0.5, abs=1e-8)
    assert r.max() == pytest.approx(1.5, abs=1e-6)  # the aphelion, half a period on
    np.testing.assert_allclose(got["x"], r * np.cos(theta), atol=1e-8)
    np.testing.assert_allclose(got["y"], r * np.sin(theta), atol=1e-8)


def test_the_projectile_with_drag_lands_short_of_the_parabola():
    from scipy.integrate import solve_ivp

    result = load_board(BOARDS / "projectile_drag.board").run(samples=2201)
    got = result.problem_traces()

    def fall(t, s):
        vx, vy = s[2], s[3]
        v = np.hypot(vx, vy)
        return [vx, vy, -0.05 * v * vx, -9.81 - 0.05 * v * vy]

    v0 = 20 / np.sqrt(2)
    exact = solve_ivp(fall, (0, 2.2), [0, 0, v0, v0], t_eval=result.problem_t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got["x"], exact.y[0], atol=1e-6)
    np.testing.assert_allclose(got["y"], exact.y[1], atol=1e-6)
    np.testing.assert_allclose(got["v"], np.hypot(exact.y[2], exact.y[3]), atol=1e-6)
    assert got["y"].max() == pytest.approx(6.035, abs=1e-3) and got["x"][-1] < 17.6 < 40.8
