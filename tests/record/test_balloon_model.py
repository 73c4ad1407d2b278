"""The balloon platform's digital side (analogsim.record.balloon_model).

Reference values come from closed forms, from the report's printed tables
(NASA CR-168947) or from independent routes (solve_ivp, the direct O(n²)
trapezoid sums, the report's own Fortran formulas) -- never from numbers the
module printed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp, trapezoid

from analogsim.errors import ParseError, ProblemError
from analogsim.record import balloon_model as md
from analogsim.io.resources import data_path

TABLE_I = dict(l1=75 * 0.3048, l2=15 * 0.3048, m1=135 * 0.45359237, m2=375 * 0.45359237, g=9.80665)


def closed_form_omega2(l1, l2, m1, m2, g):
    """The roots of (3-21)-(3-22), with the sum and product written out."""
    mt = m1 + m2
    s = mt * g * (l1 + l2) / (m1 * l1 * l2)  # ω1² + ω2² = trace(M⁻¹K)
    p = mt * g * g / (m1 * l1 * l2)  # ω1² ω2² = det K / det M
    root = math.sqrt(s * s - 4 * p)
    return np.array([(s - root) / 2, (s + root) / 2])


def closed_form_shape(omega2, l1, l2, m1, m2, g):
    """theta2/theta1 of a mode, (3-23): (k11 - ω² m11) / (ω² m12)."""
    mt = m1 + m2
    return mt * g / (m2 * l2 * omega2) - mt * l1 / (m2 * l2)


# ---------------------------------------------------------------- platform


def test_platform_is_table_i_in_si():
    p = md.BalloonPlatform()
    assert (p.l1_ft, p.l2_ft, p.m1_lbm, p.m2_lbm) == (75.0, 15.0, 135.0, 375.0)
    assert p.l1 == pytest.approx(22.86, abs=1e-12)
    assert p.l2 == pytest.approx(4.572, abs=1e-12)
    assert p.m1 == pytest.approx(61.23497, abs=1e-5)
    assert p.m2 == pytest.approx(170.09714, abs=1e-5)
    assert p.g == 9.80665
    # Checked through identities rather than by retyping the matrices.
    assert np.linalg.det(p.M) == pytest.approx(p.m1 * p.m2 * p.l1**2 * p.l2**2, rel=1e-12)
    assert p.K == pytest.approx(np.diag([(p.m1 + p.m2) * p.g * p.l1, p.m2 * p.g * p.l2]))
    assert p.P[0] == pytest.approx(-(p.m1 + p.m2) * p.l1)
    assert p.P[1] == pytest.approx(-p.m2 * p.l2)
    assert p.M[0, 1] == p.M[1, 0]


def test_report_unit_constants():
    assert md.REPORT_G_M_S2 == pytest.approx(9.8066352, abs=1e-9)
    # lb*.4536/(32.174*.3048) as the Fortran does: its mass number times the unit is kg.
    fortran_mass = 375 * 0.4536 / (32.174 * 0.3048)
    assert fortran_mass * md.REPORT_MASS_UNIT_KG == pytest.approx(375 * 0.45359237, rel=1e-14)


@pytest.mark.parametrize("name", ["l1_ft", "l2_ft", "m1_lbm", "m2_lbm", "g"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "x"])
def test_platform_rejects_bad_parameters(name, bad):
    with pytest.raises(ProblemError, match=rf"BalloonPlatform\.{name} must be a"):
        md.BalloonPlatform(**{name: bad})


# ---------------------------------------------------------------- modes


def test_mass_normalization_and_diagonal_stiffness():
    m = md.modal_analysis()
    assert m.U.T @ m.M @ m.U == pytest.approx(np.eye(2), abs=1e-13)
    assert m.U.T @ m.K @ m.U == pytest.approx(np.diag(m.omega2), abs=1e-12)
    assert np.all(m.U[0] > 0)


def test_eigen_residuals():
    m = md.modal_analysis()
    for i in range(2):
        u = m.U[:, i]
        residual = m.K @ u - m.omega2[i] * (m.M @ u)
        assert np.linalg.norm(residual) <= 1e-13 * np.linalg.norm(m.K @ u)


def test_eigenvalues_match_closed_form():
    m = md.modal_analysis()
    assert m.omega2 == pytest.approx(closed_form_omega2(**TABLE_I), rel=1e-13)
    assert m.omega == pytest.approx(np.sqrt(closed_form_omega2(**TABLE_I)), rel=1e-13)


def test_periods_against_report_and_closed_form():
    m = md.modal_analysis()
    # Tables II-III of the report, and the Table I values the brief gives.
    assert m.period == pytest.approx([10.303, 2.051], rel=3e-3)
    assert m.period == pytest.approx([10.306, 2.055], rel=3e-3)
    assert m.period == pytest.approx([10.306, 2.055], abs=1e-3)
    assert m.omega2 == pytest.approx([0.3718, 9.3782], rel=3e-3)
    assert m.period == pytest.approx(2 * np.pi / np.sqrt(closed_form_omega2(**TABLE_I)), rel=1e-13)


def test_mode_shapes():
    m = md.modal_analysis()
    assert m.shapes[0] == pytest.approx([1.0, 1.0], abs=0)
    expected = closed_form_shape(closed_form_omega2(**TABLE_I), **TABLE_I)
    assert m.shapes[1] == pytest.approx(expected, rel=1e-12)
    # The report's (1, 1.044) and (1, -6.489).
    assert m.shapes[1] == pytest.approx([1.044, -6.489], rel=5e-3)
    # M-orthogonality of the shapes: m11 + m12 (a + b) + m22 a b = 0.
    a, b = m.shapes[1]
    assert m.M[0, 0] + m.M[0, 1] * (a + b) + m.M[1, 1] * a * b == pytest.approx(0, abs=1e-9 * m.M[0, 0])


def test_eigenvalue_ratio_does_not_depend_on_g():
    """Why no choice of g reproduces the report: ω² scales with g, so the ratio
    ω2²/ω1² (25.16 from Table I) cannot move; the report's is 25.224."""
    ratios, per_g = [], []
    for g in (md.G_STANDARD, md.REPORT_G_M_S2, 32.2 * 0.3048):
        m = md.modal_analysis(md.BalloonPlatform(g=g))
        ratios.append(m.omega2[1] / m.omega2[0])
        per_g.append(m.omega2 / g)
    assert ratios == pytest.approx([ratios[0]] * 3, rel=1e-13)
    assert per_g[0] == pytest.approx(per_g[2], rel=1e-13)
    assert abs(ratios[0] / (9.3782 / 0.3718) - 1) > 2e-3


def test_fortran_listing_reproduces_our_modes():
    """The report's Appendix I formulas, typed in, give our ω and modal force
    once our g is the report's 32.174 ft/s² -- a route independent of eigh."""
    w1lb, w2lb, c1ft, c2ft = 135.0, 375.0, 75.0, 15.0
    SM1 = (w1lb * 0.4536) / (32.174 * 0.3048)
    SM2 = (w2lb * 0.4536) / (32.174 * 0.3048)
    SL1, SL2 = c1ft * 0.3048, c2ft * 0.3048
    SM11, SM12, SM22 = SL1 * SL1 * (SM1 + SM2), SM2 * SL1 * SL2, SM2 * SL2**2
    SM21 = SM12
    SK11 = 32.174 * 0.3048 * SL1 * (SM1 + SM2)
    SK22 = 32.174 * 0.3048 * SM2 * SL2
    D = SM11 * SM22 - SM12 * SM21
    AAA = 0.5 * (SK11 * SM22 + SK22 * SM11) / D
    BRR = 0.5 * ((SK11 * SM22 + SK22 * SM11) ** 2 / D**2 - 4 * SK11 * SK22 / D) ** 0.5
    W1SQ, W2SQ = AAA - BRR, AAA + BRR
    CONS1 = (SM11 + (SK11 - W1SQ * SM11) * (SM21 + SM12) / (W1SQ * SM12)
             + (SK11 - W1SQ * SM11) ** 2 * SM22 / (W1SQ * SM12) ** 2) ** 0.5
    U11 = 1.0 / CONS1
    U21 = (SK11 - W1SQ * SM11) / (W1SQ * SM12 * CONS1)
    P1 = -(SM1 * SL1 + SM2 * SL1) * U11 - SM2 * SL2 * U21  # N1 per unit x'' (lines 58-62)

    m = md.modal_analysis(md.BalloonPlatform(g=md.REPORT_G_M_S2))
    assert m.omega2 == pytest.approx([W1SQ, W2SQ], rel=1e-12)
    assert m.modal_force[0] / math.sqrt(md.REPORT_MASS_UNIT_KG) == pytest.approx(P1, rel=1e-12)
    assert abs(P1) == pytest.approx(4.8467, rel=2e-3)  # Appendix II, line 3


def test_compare_with_report_rows():
    rows = md.compare_with_report()
    reported = md.report_tables()
    assert [r.name for r in rows] == [r.name for r in reported]
    by_name = {r.name: r for r in rows}
    for r in reported:
        row = by_name[r.name]
        assert row.report == r.value
        assert row.diff_percent == pytest.approx(100 * (row.computed - r.value) / r.value)
        assert "CR-168947" in row.source
    for name in ("omega2_1", "omega2_2", "omega_1", "omega_2", "period_1", "period_2", "shape_2"):
        assert abs(by_name[name].diff_percent) < 0.3
    assert abs(by_name["shape_1"].diff_percent) < 0.5
    assert abs(by_name["appendix2_P"].diff_percent) < 0.2
    assert by_name["period_1"].computed == pytest.approx(10.306, abs=1e-3)


@settings(max_examples=40, deadline=None)
@given(
    l1=st.floats(1.0, 200.0), l2=st.floats(1.0, 200.0),
    m1=st.floats(1.0, 1e4), m2=st.floats(1.0, 1e4),
)
def test_modes_for_any_platform(l1, l2, m1, m2):
    p = md.BalloonPlatform(l1_ft=l1, l2_ft=l2, m1_lbm=m1, m2_lbm=m2)
    m = md.modal_analysis(p)
    assert m.U.T @ m.M @ m.U == pytest.approx(np.eye(2), abs=1e-9)
    assert m.omega2 == pytest.approx(closed_form_omega2(p.l1, p.l2, p.m1, p.m2, p.g), rel=1e-9)


# ---------------------------------------------------------------- Appendix II


def _modal_ivp(omega, P, c0, c1, t):
    sol = solve_ivp(lambda tt, y: [y[1], P * (c0 + c1 * tt) - omega**2 * y[0]],
                    (0, t[-1]), [0.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-16, t_eval=t)
    return sol.y[0]


def test_appendix2_closed_form_against_solve_ivp():
    m = md.modal_analysis()
    t = np.linspace(0, 200, 401)
    eta = md.appendix2_closed_form(m.omega, m.modal_force, -0.04, 0.0002, t)
    assert eta.shape == (2, t.size)
    for i in range(2):
        ref = _modal_ivp(m.omega[i], m.modal_force[i], -0.04, 0.0002, t)
        assert np.max(np.abs(eta[i] - ref)) <= 1e-9 * np.max(np.abs(ref))
    scalar = md.appendix2_closed_form(m.omega[0], m.modal_force[0], -0.04, 0.0002, t)
    assert scalar.shape == t.shape
    assert scalar == pytest.approx(eta[0], rel=1e-15)


def test_appendix2_listing_at_its_end_time():
    """Appendix II's FUN(T1), typed in from the listing, is η(T1) of the closed form."""
    P, W1, T1 = 4.8467, 0.60003, 200.0
    fun = (0.0002 * P * T1 * math.cos(0) / W1**2 + 0.0002 * P * math.sin(0) / W1**3
           - 0.0002 * P * math.sin(W1 * T1) / W1**3 - 0.04 * P * math.cos(0) / W1**2
           + 0.04 * P * math.cos(W1 * T1) / W1**2)
    assert md.appendix2_closed_form(W1, P, -0.04, 0.0002, [T1])[0] == pytest.approx(fun, rel=1e-13)


def test_appendix2_closed_form_keeps_precision_at_small_times():
    w, P, c0, c1 = 3.0, 2.0, 0.3, 0.7
    t = np.array([1e-6, 1e-4, 1e-2])
    taylor = P * (c0 * t**2 / 2 - c0 * w**2 * t**4 / 24 + c1 * t**3 / 6 - c1 * w**2 * t**5 / 120)
    assert md.appendix2_closed_form(w, P, c0, c1, t) == pytest.approx(taylor, rel=1e-9)


def test_appendix2_response_is_both_modes():
    m = md.modal_analysis()
    t = np.linspace(0, 50, 101)
    q = md.appendix2_response(m, 0.01, -0.0003, t)
    sol = solve_ivp(
        lambda tt, y: np.r_[y[2:], np.linalg.solve(m.M, m.P * (0.01 - 0.0003 * tt) - m.K @ y[:2])],
        (0, 50), np.zeros(4), method="DOP853", rtol=1e-13, atol=1e-16, t_eval=t)
    assert np.max(np.abs(q - sol.y[:2])) <= 1e-9 * np.max(np.abs(sol.y[:2]))


# ---------------------------------------------------------------- exact solver


def _random_series(n, seed, step=(0.3, 1.7)):
    rng = np.random.default_rng(seed)
    t = 3.0 + np.concatenate([[0.0], np.cumsum(rng.uniform(*step, n - 1))])
    return t, 0.05 * rng.standard_normal(n)


# Long steps take the closed-form moments; steps with ω h < 0.1 their series.
@pytest.mark.parametrize("step", [(0.3, 1.7), (0.005, 0.06)])
def test_exact_response_against_solve_ivp(step):
    t, a = _random_series(30, 7, step)
    t_eval = np.linspace(t[0], t[-1], 257)
    q0, qdot0 = np.array([0.01, -0.02]), np.array([0.003, 0.01])
    ex = md.exact_response(None, t, a, t_eval, q0=q0, qdot0=qdot0)
    iv = md.ivp_response(None, t, a, t_eval, q0=q0, qdot0=qdot0)
    for name in ("q", "qdot", "qddot"):
        e, r = getattr(ex, name), getattr(iv, name)
        assert np.max(np.abs(e - r)) <= 1e-9 * np.max(np.abs(r)), name
    assert ex.q[:, 0] == pytest.approx(q0, abs=1e-15)
    assert ex.qdot[:, 0] == pytest.approx(qdot0, abs=1e-15)


def test_exact_response_satisfies_the_equations():
    t, a = _random_series(20, 3)
    r = md.exact_response(None, t, a, np.linspace(t[0], t[-1], 97))
    m = md.modal_analysis()
    residual = m.M @ r.qddot + m.K @ r.q - np.outer(m.P, r.accel)
    assert np.max(np.abs(residual)) <= 1e-12 * np.max(np.abs(m.K @ r.q))
    assert r.accel == pytest.approx(np.interp(r.t, t, a))


def test_exact_response_of_one_straight_line_is_appendix2():
    m = md.modal_analysis()
    t = np.linspace(0, 200, 333)
    r = md.exact_response(None, [0.0, 200.0], [-0.04, 0.0], t)
    q = md.appendix2_response(m, -0.04, 0.0002, t)
    assert np.max(np.abs(r.q - q)) <= 1e-12 * np.max(np.abs(q))


def test_exact_response_defaults_to_the_samples():
    t, a = _random_series(12, 1)
    r = md.exact_response(md.BalloonPlatform(), t, a)
    assert r.t == pytest.approx(t, abs=0)
    assert r.method == "exact"
    assert r.angles_deg == pytest.approx(np.degrees(r.q))


def test_free_mode_response():
    m = md.modal_analysis()
    t = np.linspace(0, 30, 301)
    theta0 = math.radians(1.0)
    for mode in (0, 1):
        free = md.free_mode_response(None, mode, theta0, t)
        assert free.q[:, 0] == pytest.approx(theta0 * m.shapes[:, mode])
        assert free.q[0] == pytest.approx(theta0 * np.cos(m.omega[mode] * t), abs=1e-15)
        assert np.max(np.abs(m.M @ free.qddot + m.K @ free.q)) <= 1e-12 * np.max(np.abs(m.K @ free.q))
        released = md.exact_response(None, [0, 30], [0, 0], t, q0=theta0 * m.shapes[:, mode])
        assert released.q == pytest.approx(free.q, abs=1e-14)
    with pytest.raises(ProblemError, match="mode must be 0 or 1"):
        md.free_mode_response(None, 2, theta0, t)


@pytest.mark.parametrize(
    "t, a, match",
    [
        ([0, 1, 1, 2], [0, 0, 0, 0], "accel_t must increase strictly; sample 2"),
        ([0, 1, 2], [0, 0], "must be 1-D and of equal length"),
        ([0], [0], "at least two samples"),
        ([0, 1, 2], [0, float("nan"), 0], "non-finite"),
    ],
)
def test_exact_response_rejects_bad_series(t, a, match):
    with pytest.raises(ProblemError, match=match):
        md.exact_response(None, t, a)
    with pytest.raises(ProblemError, match=match):
        md.ivp_response(None, t, a)


def test_exact_response_rejects_bad_eval_and_state():
    with pytest.raises(ProblemError, match=r"t_eval must lie within the record, \[0, 2\] s"):
        md.exact_response(None, [0, 1, 2], [0, 1, 0], [2.5])
    with pytest.raises(ProblemError, match="t_eval must be a 1-D array of finite times"):
        md.exact_response(None, [0, 1, 2], [0, 1, 0], [0.5, float("nan")])
    with pytest.raises(ProblemError, match=r"q0 must be two finite numbers"):
        md.exact_response(None, [0, 1, 2], [0, 1, 0], q0=[1, 2, 3])
    with pytest.raises(ProblemError, match=r"qdot0 must be two finite numbers"):
        md.ivp_response(None, [0, 1, 2], [0, 1, 0], qdot0=[1, float("inf")])


# ---------------------------------------------------------------- trapezoid


def test_duhamel_trapezoid_equals_the_direct_sums():
    rng = np.random.default_rng(11)
    n, dt = 180, 0.5
    N = rng.standard_normal(n)
    tau = dt * np.arange(n)
    for w in (0.61, 3.06):
        direct = np.empty(n)
        for k in range(n):
            y = N[: k + 1] * np.sin(w * (tau[k] - tau[: k + 1])) / w
            direct[k] = trapezoid(y, dx=dt) if k else 0.0
        assert md.duhamel_trapezoid(w, N, dt) == pytest.approx(direct, abs=1e-12 * np.max(np.abs(direct)))
    both = md.duhamel_trapezoid([0.61, 3.06], np.vstack([N, 2 * N]), dt)
    assert both.shape == (2, n)
    assert both[1] == pytest.approx(2 * md.duhamel_trapezoid(3.06, N, dt))


def _sine_line_eta(w, P, c0, c1, A, nu, t):
    """Closed form for N = P (c0 + c1 t + A sin νt), zero initial state."""
    line = P * (c0 * (1 - np.cos(w * t)) + c1 * (t - np.sin(w * t) / w)) / w**2
    sine = P * A * (np.sin(nu * t) - (nu / w) * np.sin(w * t)) / (w**2 - nu**2)
    return line + sine


def test_duhamel_trapezoid_converges_at_second_order():
    w, P, c0, c1, A, nu, T = 0.61, 15.0, -0.04, 0.0002, 0.03, 0.45, 200.0
    errors = []
    for dt in (1.0, 0.5, 0.25, 0.125):
        t = np.arange(0, T + dt / 2, dt)
        N = P * (c0 + c1 * t + A * np.sin(nu * t))
        errors.append(np.max(np.abs(md.duhamel_trapezoid(w, N, dt) - _sine_line_eta(w, P, c0, c1, A, nu, t))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([2.0, 2.0, 2.0], abs=0.1)


def test_trapezoid_response_converges_to_exact_response():
    """The report's route tends to the exact solver as the record is refined."""
    T = 120.0
    fine_t = np.linspace(0, T, 24001)
    accel = lambda t: 0.05 * np.sin(0.4 * t) + 0.02 * np.cos(1.1 * t)  # noqa: E731
    errs = []
    for dt in (0.5, 0.25):
        t = np.arange(0, T + dt / 2, dt)
        tr = md.trapezoid_response(None, t, accel(t))
        ex = md.exact_response(None, fine_t, accel(fine_t), t)
        errs.append(np.max(np.abs(tr.q - ex.q)))
        assert np.max(np.abs(tr.qdot - ex.qdot)) < 0.02 * np.max(np.abs(ex.qdot))
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)


def test_trapezoid_rejects_uneven_samples():
    with pytest.raises(ProblemError, match="equally spaced samples"):
        md.trapezoid_response(None, [0, 1, 3], [0, 1, 0])
    with pytest.raises(ProblemError, match="dt must be a positive finite number"):
        md.duhamel_trapezoid(1.0, [0, 1], 0.0)
    with pytest.raises(ProblemError, match="omega must be positive"):
        md.duhamel_trapezoid([1.0, -1.0], [0, 1], 0.5)
    with pytest.raises(ProblemError, match=r"N_samples has 3 rows for 2 frequencies"):
        md.duhamel_trapezoid([1.0, 2.0], np.zeros((3, 4)), 0.5)
    with pytest.raises(ProblemError, match="N_samples must be a finite 1-D or 2-D array"):
        md.duhamel_trapezoid(1.0, [0.0, float("nan")], 0.5)


# ---------------------------------------------------------------- gust record


def test_shipped_gust_csv_is_the_generator_output():
    path = data_path(md.GUST_CSV)
    shipped = path.read_text(encoding="utf-8")
    generated = md.gust_csv_text()
    assert shipped.splitlines()[0] == generated.splitlines()[0] == "t_s,accel_m_s2,segment"
    a, b = md.load_gust_series(path), md.synthetic_gust_series()
    assert a.t == pytest.approx(b.t, abs=1e-9)
    assert np.array_equal(a.segment, b.segment)
    assert a.accel == pytest.approx(b.accel, abs=1e-11)


def test_gust_series_has_the_report_statistics():
    s = md.load_gust_series()
    for seg in md.GUST_SEGMENTS:
        t, a = s.part(seg.number)
        assert (t[0], t[-1], t.size) == (seg.t_start, seg.t_end, 1001)
        assert np.diff(t) == pytest.approx(np.full(1000, 0.5))
        assert (a.min(), a.max()) == pytest.approx((seg.accel_min, seg.accel_max), abs=1e-12)
        f = np.fft.rfftfreq(a.size, 0.5)
        power = np.abs(np.fft.rfft(a - a.mean())) ** 2
        assert power[(f >= 0.05) & (f <= 0.2)].sum() > 0.8 * power.sum()
    assert [(g.accel_min, g.accel_max) for g in md.GUST_SEGMENTS] == [(-0.123, 0.095), (-0.055, 0.10)]
    with pytest.raises(ProblemError, match="no flight segment 3"):
        s.part(3)


def test_gust_series_depends_on_the_seed_only_through_the_noise():
    a, b = md.synthetic_gust_series(1), md.synthetic_gust_series(2)
    assert np.array_equal(a.t, b.t)
    assert not np.allclose(a.accel, b.accel)
    assert md.synthetic_gust_series(1).accel == pytest.approx(a.accel, abs=0)


def test_gust_response_exact_and_trapezoid_agree_and_mode_one_dominates():
    m = md.modal_analysis()
    for number, r in md.gust_responses().items():
        ex, tr = r["exact"].peaks(), r["trapezoid"].peaks()
        # dt = 0.5 s: the trapezoid's relative error on mode 1 is about (ω1 dt)²/12.
        assert tr["angles_deg"] == pytest.approx(ex["angles_deg"], rel=0.02)
        # The slow mode carries the motion: theta2/theta1 near its shape ratio.
        ratio = ex["angles_deg"][1] / ex["angles_deg"][0]
        assert ratio == pytest.approx(m.shapes[1, 0], rel=0.05)
        mode2_share = np.max(np.abs(m.U[:, 1:] @ r["exact"].eta[1:]), axis=1)
        assert np.all(mode2_share < 0.02 * ex["q"])


def test_gust_exact_response_against_solve_ivp_on_a_stretch():
    t, a = md.load_gust_series().part(1)
    t, a = t[:121], a[:121]
    ex, iv = md.exact_response(None, t, a), md.ivp_response(None, t, a)
    assert np.max(np.abs(ex.q - iv.q)) <= 1e-9 * np.max(np.abs(iv.q))


def test_write_and_load_gust_csv(tmp_path):
    path = md.write_gust_csv(tmp_path / "g.csv")
    assert path.read_text(encoding="utf-8") == md.gust_csv_text()
    assert md.load_gust_series(path).t.size == 2002


@pytest.mark.parametrize(
    "text, match",
    [
        ("time,accel,segment\n0,0,1\n", r"g\.csv:1:1: error: expected the header t_s,accel_m_s2,segment"),
        ("t_s,accel_m_s2,segment\n0,0,1\n0.5,0\n", r"g\.csv:3:1: error: expected 3 fields"),
        ("t_s,accel_m_s2,segment\n0,zero,1\n", r"g\.csv:2:1: error: bad number"),
    ],
)
def test_load_gust_series_errors(tmp_path, text, match):
    path = tmp_path / "g.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParseError, match=match):
        md.load_gust_series(path)
