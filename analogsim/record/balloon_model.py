"""The balloon-borne platform: a double pendulum on an accelerating support.

The digital side of the second source report ("Effect of wind gusts on the
motion of a balloon-borne observation platform", Marquette University,
NASA CR-168947; ``shared/seeds/001_0132dc7c8aa8182c.txt``).  Its equations
(2-6)-(2-7), written as (3-18), are

    M q'' + K q = F,   F = P x''(t),

    M = [[(m1+m2) l1², m2 l1 l2], [m2 l1 l2, m2 l2²]],
    K = diag((m1+m2) g l1, m2 g l2),      P = -[(m1+m2) l1, m2 l2],

with ``q = (theta1, theta2)`` the two pendulation angles and ``x''`` the
horizontal acceleration of the support (the balloon).  This module gives

* the Table I platform in SI (:class:`BalloonPlatform`) and its modal
  analysis (:func:`modal_analysis`), compared with the report's Tables II-III
  (:func:`report_tables`, :func:`compare_with_report`);
* the closed form for a straight-line input that the report's Appendix II
  used to check its program (:func:`appendix2_closed_form`,
  :func:`appendix2_response`);
* the report's own method, the convolution integral (3-17) by the trapezoid
  rule (:func:`duhamel_trapezoid`, :func:`trapezoid_response`);
* an exact solver for a piecewise-linear support acceleration
  (:func:`exact_response`) and an independent ``solve_ivp`` route
  (:func:`ivp_response`) to check it;
* a synthetic gust record with the report's statistics, shipped as
  ``analogsim/data/balloon_gust.csv`` (:func:`synthetic_gust_series`).

Units are SI throughout: metres, kilograms, seconds, radians, so ``M`` is in
kg m², ``K`` in N m/rad, ``P`` in kg m and ``F`` in N m.  ``docs/balloon.md``
explains the comparison with the report and the gust record.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.signal
from scipy.integrate import solve_ivp

from ..errors import Location, ParseError, ProblemError, RunError
from ..io.output import write_text
from ..io.resources import data_path

__all__ = [
    "FT_TO_M",
    "LBM_TO_KG",
    "G_STANDARD",
    "REPORT_G_FT_S2",
    "REPORT_G_M_S2",
    "REPORT_LB_TO_KG",
    "REPORT_MASS_UNIT_KG",
    "BalloonPlatform",
    "ModalAnalysis",
    "modal_analysis",
    "ReportValue",
    "report_tables",
    "Comparison",
    "compare_with_report",
    "appendix2_closed_form",
    "appendix2_response",
    "duhamel_trapezoid",
    "PlatformResponse",
    "trapezoid_response",
    "exact_response",
    "ivp_response",
    "free_mode_response",
    "GustSegment",
    "GUST_SEGMENTS",
    "GUST_DT",
    "GUST_SEED",
    "GUST_BAND_HZ",
    "GUST_CSV",
    "GustSeries",
    "synthetic_gust_series",
    "gust_csv_text",
    "write_gust_csv",
    "load_gust_series",
    "gust_responses",
]

# --------------------------------------------------------------------------
# Units

#: Feet to metres (exact, international foot of 1959).
FT_TO_M = 0.3048
#: Pound-mass to kilograms (exact, international pound of 1959).
LBM_TO_KG = 0.45359237
#: Standard gravity in m/s² (exact by definition, 3rd CGPM 1901).
G_STANDARD = 9.80665

#: Gravity the report's Fortran uses, in ft/s² (Appendix I, lines 16-17 and
#: 24-25: ``32.174*.3048``).
REPORT_G_FT_S2 = 32.174
#: The same in m/s² (9.8066352, 1.5e-6 relative above standard gravity).
REPORT_G_M_S2 = REPORT_G_FT_S2 * FT_TO_M
#: Pounds to kilograms as the report's Fortran rounds it (``.4536``).
REPORT_LB_TO_KG = 0.4536
#: The mass unit the report's Fortran computes in, in kilograms.  It reads
#: the Table I masses as *weights* ("INPUT WEIGHT 1 (LB)"), turns them into
#: kilograms-force with ``.4536`` and divides by g in m/s²
#: (``SM1=(WEIGHT1*.4536)/(32.174*.3048)``): the mass comes out in
#: kgf s²/m, the "metric slug" of the gravitational metric system, about
#: 9.8065 kg.  Angles do not depend on the mass unit (it cancels from
#: ``q = U Uᵀ P x''``) but modal coordinates do, as ``sqrt(unit)``: the
#: report's Appendix II value P = 4.8467 is in this unit.
REPORT_MASS_UNIT_KG = LBM_TO_KG * REPORT_G_M_S2 / REPORT_LB_TO_KG


def _positive(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ProblemError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ProblemError(f"{name} must be a positive finite number, got {value!r}")
    return x


# --------------------------------------------------------------------------
# The platform and its modes


@dataclass(frozen=True)
class BalloonPlatform:
    """The idealized LACATE system of the report's Table I.

    The lengths and masses are kept in the units Table I gives them (ft,
    lbm); every derived quantity is SI.  Defaults are Table I's values.

    Parameters
    ----------
    l1_ft : float
        Support point O to mass 1 (Table I: 75 ft).
    l2_ft : float
        Mass 1 to mass 2 (Table I: 15 ft).
    m1_lbm : float
        Lumped mass 1 (Table I: 135 lbm).
    m2_lbm : float
        Lumped mass 2, the platform (Table I: 375 lbm).
    g : float
        Gravity in m/s²; standard gravity unless told.  The report used
        :data:`REPORT_G_M_S2` (32.174 ft/s²), which moves every ω² by
        1.5e-6 relative.

    Raises
    ------
    ProblemError
        If a parameter is not a positive finite number.
    """

    l1_ft: float = 75.0
    l2_ft: float = 15.0
    m1_lbm: float = 135.0
    m2_lbm: float = 375.0
    g: float = G_STANDARD

    def __post_init__(self):
        for name in ("l1_ft", "l2_ft", "m1_lbm", "m2_lbm", "g"):
            object.__setattr__(self, name, _positive(f"BalloonPlatform.{name}", getattr(self, name)))

    @property
    def l1(self) -> float:
        """Length 1 in metres."""
        return self.l1_ft * FT_TO_M

    @property
    def l2(self) -> float:
        """Length 2 in metres."""
        return self.l2_ft * FT_TO_M

    @property
    def m1(self) -> float:
        """Mass 1 in kilograms."""
        return self.m1_lbm * LBM_TO_KG

    @property
    def m2(self) -> float:
        """Mass 2 in kilograms."""
        return self.m2_lbm * LBM_TO_KG

    @property
    def M(self) -> np.ndarray:
        """Mass matrix of (3-18), kg m²."""
        l1, l2, m2, mt = self.l1, self.l2, self.m2, self.m1 + self.m2
        return np.array([[mt * l1 * l1, m2 * l1 * l2], [m2 * l1 * l2, m2 * l2 * l2]])

    @property
    def K(self) -> np.ndarray:
        """Stiffness matrix of (3-18), N m/rad (gravity is the only spring)."""
        mt = self.m1 + self.m2
        return np.diag([mt * self.g * self.l1, self.m2 * self.g * self.l2])

    @property
    def P(self) -> np.ndarray:
        """Forcing vector of (3-18), kg m: ``F = P x''``."""
        return -np.array([(self.m1 + self.m2) * self.l1, self.m2 * self.l2])


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class ModalAnalysis:
    """Modes of a :class:`BalloonPlatform`, slow mode first.

    Attributes
    ----------
    platform : BalloonPlatform
    M, K : ndarray, shape (2, 2)
        Mass (kg m²) and stiffness (N m/rad) matrices.
    P : ndarray, shape (2,)
        Forcing vector (kg m), ``F = P x''``.
    omega2 : ndarray, shape (2,)
        Eigenvalues ω² (1/s²), ascending.
    omega : ndarray, shape (2,)
        Natural frequencies (rad/s).
    period : ndarray, shape (2,)
        Periods 2π/ω (s).
    shapes : ndarray, shape (2, 2)
        Mode shapes as columns, scaled so the first component (theta1) is 1,
        as the report's Tables II-III print them.
    U : ndarray, shape (2, 2)
        Mass-normalized modal matrix (columns): ``Uᵀ M U = I``,
        ``Uᵀ K U = diag(ω²)``; units 1/(kg^½ m).  Signed so ``U[0] > 0``,
        as the report's (3-29) with ``U11 = 1/C1``.
    modal_force : ndarray, shape (2,)
        ``Uᵀ P`` (kg^½): the modal forcing is ``N = modal_force * x''``.
    """

    platform: BalloonPlatform
    M: np.ndarray
    K: np.ndarray
    P: np.ndarray
    omega2: np.ndarray
    omega: np.ndarray
    period: np.ndarray
    shapes: np.ndarray
    U: np.ndarray
    modal_force: np.ndarray

    def to_modal(self, q) -> np.ndarray:
        """Modal coordinates ``η = Uᵀ M q`` of angles ``q`` (shape (2, ...))."""
        return self.U.T @ self.M @ np.asarray(q, dtype=float)

    def to_angles(self, eta) -> np.ndarray:
        """Angles ``q = U η`` of modal coordinates ``η`` (shape (2, ...))."""
        return self.U @ np.asarray(eta, dtype=float)


def modal_analysis(platform: BalloonPlatform | None = None) -> ModalAnalysis:
    """Solve ``ω² M u = K u`` (3-2) with ``Uᵀ M U = I`` (3-7).

    Parameters
    ----------
    platform : BalloonPlatform, optional
        Table I's platform unless told.

    Returns
    -------
    ModalAnalysis

    Examples
    --------
    >>> m = modal_analysis()
    >>> [round(float(x), 3) for x in m.period]
    [10.306, 2.055]
    """
    platform = platform or BalloonPlatform()
    M, K, P = platform.M, platform.K, platform.P
    # eigh(K, M) is the symmetric-definite generalized problem: it returns
    # ascending ω² and M-orthonormal eigenvectors, which is (3-3)-(3-4).
    omega2, U = scipy.linalg.eigh(K, M)
    # eigh's signs are arbitrary; fix them so theta1 is positive in every
    # mode, as the report's U11 = 1/C1, U12 = 1/C2 are.
    U = U * np.sign(U[0])
    omega = np.sqrt(omega2)
    return ModalAnalysis(
        platform=platform,
        M=_frozen(M),
        K=_frozen(K),
        P=_frozen(P),
        omega2=_frozen(omega2),
        omega=_frozen(omega),
        period=_frozen(2.0 * np.pi / omega),
        shapes=_frozen(U / U[0]),
        U=_frozen(U),
        modal_force=_frozen(U.T @ P),
    )


# --------------------------------------------------------------------------
# The report's numbers

_SOURCE = "NASA CR-168947 (Marquette Univ.), "


@dataclass(frozen=True)
class ReportValue:
    """One number printed in the report, with where it is printed."""

    name: str
    value: float
    unit: str
    source: str


def report_tables() -> tuple[ReportValue, ...]:
    """The numbers of the report's Tables II-III and Appendix II, as printed.

    Returns
    -------
    tuple of ReportValue
        ``omega2_1``, ``omega2_2`` (Table II), ``omega_1``, ``omega_2``
        (Tables II and III), ``period_1``, ``period_2`` (Table III),
        ``shape_1``, ``shape_2`` (Table II: second component of each mode
        shape, the first being 1.000), ``appendix2_P`` and
        ``appendix2_omega1`` (Appendix II listing, lines 3 and 5).
    """
    t2, t3, a2 = _SOURCE + "Table II", _SOURCE + "Table III", _SOURCE + "Appendix II"
    return (
        ReportValue("omega2_1", 0.3718, "1/s^2", t2),
        ReportValue("omega2_2", 9.3782, "1/s^2", t2),
        ReportValue("omega_1", 0.6098, "rad/s", t2),
        ReportValue("omega_2", 3.0624, "rad/s", t2),
        ReportValue("period_1", 10.303, "s", t3),
        ReportValue("period_2", 2.051, "s", t3),
        ReportValue("shape_1", 1.044, "theta2/theta1", t2),
        ReportValue("shape_2", -6.489, "theta2/theta1", t2),
        # The listing's P is |N1/x''| with masses in REPORT_MASS_UNIT_KG.
        ReportValue("appendix2_P", 4.8467, "(kgf s^2/m)^(1/2)", a2),
        ReportValue("appendix2_omega1", 0.60003, "rad/s", a2),
    )


@dataclass(frozen=True)
class Comparison:
    """A report value beside ours; ``diff_percent = 100 (ours - report) / report``."""

    name: str
    report: float
    computed: float
    diff_percent: float
    unit: str
    source: str


def compare_with_report(platform: BalloonPlatform | None = None) -> tuple[Comparison, ...]:
    """Our modal analysis of Table I beside the report's printed values.

    Parameters
    ----------
    platform : BalloonPlatform, optional
        Table I's platform with standard gravity unless told.

    Returns
    -------
    tuple of Comparison
        One row per :func:`report_tables` entry, in its order.
    """
    m = modal_analysis(platform)
    computed = {
        "omega2_1": m.omega2[0],
        "omega2_2": m.omega2[1],
        "omega_1": m.omega[0],
        "omega_2": m.omega[1],
        "period_1": m.period[0],
        "period_2": m.period[1],
        "shape_1": m.shapes[1, 0],
        "shape_2": m.shapes[1, 1],
        # The report's modal coordinates are in its own mass unit and carry
        # the square root of it; its listing prints the magnitude.
        "appendix2_P": abs(m.modal_force[0]) / math.sqrt(REPORT_MASS_UNIT_KG),
        "appendix2_omega1": m.omega[0],
    }
    rows = []
    for r in report_tables():
        ours = float(computed[r.name])
        rows.append(Comparison(r.name, r.value, ours, 100.0 * (ours - r.value) / r.value, r.unit, r.source))
    return tuple(rows)


# --------------------------------------------------------------------------
# Closed forms


def _one_minus_cos(x):
    # 2 sin²(x/2) keeps full relative precision where 1 - cos x cancels.
    return 2.0 * np.sin(0.5 * x) ** 2


def _x_minus_sin(x):
    # x - sin x loses all its digits to cancellation for small x; below 0.5
    # the alternating series x³/3! - x⁵/5! + ... converges to 1 ulp in 8 terms.
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 0.5
    xs = np.where(small, x, 0.0)
    series = np.zeros_like(xs)
    term = xs ** 3 / 6.0
    for k in range(8):
        series = series + term
        term = -term * xs * xs / ((2 * k + 4) * (2 * k + 5))
    return np.where(small, series, x - np.sin(x))


def appendix2_closed_form(omega, P, c0, c1, t) -> np.ndarray:
    """Modal response to a straight-line input, zero initial state (Appendix II).

    Solves ``η'' + ω² η = P (c0 + c1 t)``, ``η(0) = η'(0) = 0``:

        η(t) = P [c0 (1 - cos ωt) + c1 (t - sin(ωt)/ω)] / ω²

    Parameters
    ----------
    omega : float or array_like, shape (n_modes,)
        Natural frequencies (rad/s).
    P : float or array_like, shape (n_modes,)
        Modal forcing per unit support acceleration (``Uᵀ P``).
    c0 : float
        Support acceleration at t = 0 (m/s²).
    c1 : float
        Its slope (m/s³).
    t : array_like, shape (n,)
        Times (s) since the start of the line.

    Returns
    -------
    ndarray
        Shape (n,) for scalar ``omega``, (n_modes, n) otherwise.
    """
    omega = np.asarray(omega, dtype=float)
    P = np.asarray(P, dtype=float)
    t = np.asarray(t, dtype=float)
    w = omega[..., None] if omega.ndim else omega
    p = P[..., None] if P.ndim else P
    x = w * t
    return p * (c0 * _one_minus_cos(x) + c1 * _x_minus_sin(x) / w) / (w * w)


def appendix2_response(analysis: ModalAnalysis, c0: float, c1: float, t) -> np.ndarray:
    """Angles ``q = U η`` (rad, shape (2, n)) for the straight-line input ``c0 + c1 t``.

    Both modes are superposed, (3-32)-(3-33); the platform starts at rest.
    """
    eta = appendix2_closed_form(analysis.omega, analysis.modal_force, c0, c1, t)
    return analysis.to_angles(eta)


# --------------------------------------------------------------------------
# The report's method: (3-17) by the trapezoid rule


def _trapezoid_modal(omega, N, dt):
    """η and η' at the samples by the trapezoid rule; N has shape (modes, n)."""
    omega = np.asarray(omega, dtype=float)[:, None]
    tau = dt * np.arange(N.shape[-1])
    c, s = np.cos(omega * tau), np.sin(omega * tau)

    def cumtrapz(y):
        out = np.zeros_like(y)
        out[:, 1:] = np.cumsum(0.5 * dt * (y[:, 1:] + y[:, :-1]), axis=1)
        return out

    # sin ω(t - τ) = sin ωt cos ωτ - cos ωt sin ωτ turns the n convolution
    # sums Σ_j w_j N_j sin ω(t_k - τ_j) into two running trapezoid sums: the
    # same sums the report's TPZY formed, in O(n) instead of O(n²).
    C, S = cumtrapz(N * c), cumtrapz(N * s)
    eta = (s * C - c * S) / omega
    eta_dot = c * C + s * S
    return eta, eta_dot


def _uniform_step(accel_t) -> float:
    t = np.asarray(accel_t, dtype=float)
    steps = np.diff(t)
    dt = float(steps.mean())
    if not np.allclose(steps, dt, rtol=1e-9, atol=0.0):
        raise ProblemError("the trapezoid convolution needs equally spaced samples")
    return dt


def duhamel_trapezoid(omega, N_samples, dt) -> np.ndarray:
    """The convolution integral (3-17) by the trapezoid rule, as the report did.

    ``η_i(t_k) = (1/ω_i) ∫_0^{t_k} N_i(τ) sin ω_i(t_k - τ) dτ`` with the
    integral replaced by the trapezoid sum over the samples ``τ_j = j dt``,
    ``j = 0..k``.  The sums are formed as two running sums (the addition
    theorem splits the kernel), O(n) work and memory, equal to the direct
    O(n²) sums up to rounding.  The error against the exact integral of a
    smooth ``N`` is O(dt²).

    Parameters
    ----------
    omega : float or array_like, shape (n_modes,)
        Natural frequencies (rad/s).
    N_samples : array_like, shape (n,) or (n_modes, n)
        Modal forcing at ``t = 0, dt, 2 dt, ...``.
    dt : float
        Sample interval (s).

    Returns
    -------
    ndarray
        η at the samples, the shape of ``N_samples`` (a 1-D ``N_samples``
        with several ω gives shape (n_modes, n)).
    """
    dt = _positive("dt", dt)
    omega_arr = np.atleast_1d(np.asarray(omega, dtype=float))
    if np.any(~np.isfinite(omega_arr)) or np.any(omega_arr <= 0):
        raise ProblemError(f"omega must be positive and finite, got {omega!r}")
    N = np.asarray(N_samples, dtype=float)
    if N.ndim == 2 and N.shape[0] not in (1, omega_arr.size):
        raise ProblemError(f"N_samples has {N.shape[0]} rows for {omega_arr.size} frequencies")
    if N.ndim not in (1, 2) or not np.all(np.isfinite(N)):
        raise ProblemError("N_samples must be a finite 1-D or 2-D array")
    squeeze = N.ndim == 1 and np.ndim(omega) == 0
    N2 = np.broadcast_to(np.atleast_2d(N), (omega_arr.size, N.shape[-1]))
    eta, _ = _trapezoid_modal(omega_arr, N2, dt)
    return eta[0] if squeeze else eta


# --------------------------------------------------------------------------
# Responses


@dataclass(frozen=True)
class PlatformResponse:
    """Motion of the platform at times ``t``; SI units, angles in radians.

    Attributes
    ----------
    t : ndarray, shape (n,)
    accel : ndarray, shape (n,)
        Support acceleration x'' (m/s²).
    q, qdot, qddot : ndarray, shape (2, n)
        Angles (theta1, theta2), their rates and accelerations.
    eta, eta_dot : ndarray, shape (2, n)
        Modal coordinates and their rates.
    method : str
        ``"exact"``, ``"solve_ivp"``, ``"trapezoid"`` or ``"free"``.
    """

    t: np.ndarray
    accel: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    eta: np.ndarray
    eta_dot: np.ndarray
    method: str

    @property
    def angles_deg(self) -> np.ndarray:
        """``q`` in degrees."""
        return np.degrees(self.q)

    def peaks(self) -> dict[str, np.ndarray]:
        """Largest magnitudes of ``q``, ``qdot``, ``qddot`` (per angle) and
        of ``angles_deg``: what a machine scaling needs."""
        return {
            "q": np.max(np.abs(self.q), axis=1),
            "qdot": np.max(np.abs(self.qdot), axis=1),
            "qddot": np.max(np.abs(self.qddot), axis=1),
            "angles_deg": np.max(np.abs(self.angles_deg), axis=1),
        }


def _check_series(accel_t, accel_values):
    t = np.asarray(accel_t, dtype=float)
    a = np.asarray(accel_values, dtype=float)
    if t.ndim != 1 or a.shape != t.shape:
        raise ProblemError(
            f"accel_t and accel_values must be 1-D and of equal length, got shapes {t.shape} and {a.shape}"
        )
    if t.size < 2:
        raise ProblemError("a support-acceleration series needs at least two samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(a))):
        raise ProblemError("the support-acceleration series has non-finite values")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ProblemError(f"accel_t must increase strictly; sample {k + 1} (t = {t[k + 1]:g} s) does not")
    return t, a


def _check_eval(t_eval, t):
    if t_eval is None:
        return t.copy()
    te = np.atleast_1d(np.asarray(t_eval, dtype=float))
    if te.ndim != 1 or not np.all(np.isfinite(te)):
        raise ProblemError("t_eval must be a 1-D array of finite times")
    # A piecewise-linear record says nothing outside its span.
    slack = 1e-12 * max(1.0, abs(t[0]), abs(t[-1]))
    if np.any(te < t[0] - slack) or np.any(te > t[-1] + slack):
        raise ProblemError(f"t_eval must lie within the record, [{t[0]:g}, {t[-1]:g}] s")
    return np.clip(te, t[0], t[-1])


def _initial(q0, qdot0):
    """Validated initial angles and rates (rad, rad/s); at rest if None."""

    def vec(name, v):
        v = np.zeros(2) if v is None else np.asarray(v, dtype=float)
        if v.shape != (2,) or not np.all(np.isfinite(v)):
            raise ProblemError(f"{name} must be two finite numbers (theta1, theta2), got {v!r}")
        return v

    return vec("q0", q0), vec("qdot0", qdot0)


def _ramp_moments(theta):
    """``f0 = ∫_0^1 e^{-iθu} du`` and ``f1 = ∫_0^1 u e^{-iθu} du``."""
    theta = np.asarray(theta, dtype=float)
    small = np.abs(theta) < 0.1
    th = np.where(small, 1.0, theta)  # keep the closed forms away from 0/0
    z = -1j * th
    e = np.exp(z)
    f0 = np.expm1(z) / z
    f1 = (e - f0) / z
    # Below 0.1 the closed form of f1 cancels (f0 and e agree to O(θ));
    # the Taylor series Σ z^k/(k!(k+1)), Σ z^k/(k!(k+2)) converges to 1 ulp
    # in 10 terms.
    zs = -1j * np.where(small, theta, 0.0)
    s0 = np.zeros_like(zs)
    s1 = np.zeros_like(zs)
    term = np.ones_like(zs)
    for k in range(10):
        s0 = s0 + term / (k + 1)
        s1 = s1 + term / (k + 2)
        term = term * zs / (k + 1)
    return np.where(small, s0, f0), np.where(small, s1, f1)


def _response(analysis, t, accel, eta, eta_dot, method):
    N = analysis.modal_force[:, None] * accel
    eta_ddot = N - analysis.omega2[:, None] * eta
    return PlatformResponse(
        t=_frozen(t),
        accel=_frozen(accel),
        q=_frozen(analysis.to_angles(eta)),
        qdot=_frozen(analysis.to_angles(eta_dot)),
        qddot=_frozen(analysis.to_angles(eta_ddot)),
        eta=_frozen(eta),
        eta_dot=_frozen(eta_dot),
        method=method,
    )


def exact_response(
    platform: BalloonPlatform | None,
    accel_t,
    accel_values,
    t_eval=None,
    *,
    q0=None,
    qdot0=None,
) -> PlatformResponse:
    """Exact response to a support acceleration linear between its samples.

    Between two samples the forcing is a straight line, so each mode obeys
    the Appendix II equation on that segment and has a closed form.  With
    ``ζ = η' + iωη`` each mode is ``ζ' = iωζ + N(t)``, so

        ζ(t) = e^{iω(t - t0)} [ζ(t0) + ∫_{t0}^{t} e^{-iω(τ - t0)} N(τ) dτ],

    and the integral over each straight piece is closed form; a running sum
    over the pieces gives every sample at once.  The only errors are
    rounding (about 1e-15 relative per segment).

    Parameters
    ----------
    platform : BalloonPlatform or None
        Table I's platform if None.
    accel_t : array_like, shape (n,)
        Sample times (s), strictly increasing; the samples are the corners.
    accel_values : array_like, shape (n,)
        Support acceleration x'' at the samples (m/s²).
    t_eval : array_like, optional
        Output times within ``[accel_t[0], accel_t[-1]]``; the samples if
        omitted.
    q0, qdot0 : array_like, shape (2,), optional
        Angles (rad) and rates (rad/s) at ``accel_t[0]``; at rest if omitted.

    Returns
    -------
    PlatformResponse

    Raises
    ------
    ProblemError
        If the series is not 1-D, strictly increasing and finite, or
        ``t_eval`` leaves it.
    """
    analysis = modal_analysis(platform)
    t, a = _check_series(accel_t, accel_values)
    te = _check_eval(t_eval, t)
    q0, qdot0 = _initial(q0, qdot0)
    eta0, etadot0 = analysis.to_modal(q0), analysis.to_modal(qdot0)
    w = analysis.omega[:, None]
    N = analysis.modal_force[:, None] * a  # (2, n)
    r = t - t[0]  # phases from the start keep e^{iωr} accurate
    h = np.diff(t)
    slope = np.diff(N, axis=1) / h
    f0, f1 = _ramp_moments(w * h)
    pieces = np.exp(-1j * w * r[:-1]) * (N[:, :-1] * h * f0 + slope * h * h * f1)
    before = np.zeros((2, t.size), dtype=complex)
    before[:, 1:] = np.cumsum(pieces, axis=1)
    # Each output time: the whole pieces before its segment plus the part of
    # its own segment up to it.
    j = np.clip(np.searchsorted(t, te, side="right") - 1, 0, t.size - 2)
    s = te - t[j]
    g0, g1 = _ramp_moments(w * s)
    part = np.exp(-1j * w * r[j]) * (N[:, j] * s * g0 + slope[:, j] * s * s * g1)
    zeta0 = (etadot0 + 1j * analysis.omega * eta0)[:, None]
    zeta = np.exp(1j * w * (te - t[0])) * (zeta0 + before[:, j] + part)
    accel = np.interp(te, t, a)
    return _response(analysis, te, accel, zeta.imag / w, zeta.real, "exact")


def ivp_response(
    platform: BalloonPlatform | None,
    accel_t,
    accel_values,
    t_eval=None,
    *,
    q0=None,
    qdot0=None,
    rtol: float = 1e-11,
    atol: float = 1e-15,
) -> PlatformResponse:
    """The coupled equations ``M q'' + K q = P x''`` by :func:`scipy.integrate.solve_ivp`.

    An independent check on :func:`exact_response`: it integrates the
    angles, not the modes, with DOP853, and restarts at every sample so no
    step straddles a corner of the piecewise-linear input (a step across a
    kink loses the method's order there).  Cost grows with the number of
    samples (about 1 ms each); use it on short records.

    Parameters
    ----------
    platform, accel_t, accel_values, t_eval, q0, qdot0
        As :func:`exact_response`.
    rtol, atol : float
        Solver tolerances; ``atol`` applies to angles (rad) and rates
        (rad/s), which here are 1e-4 .. 1e-1.

    Returns
    -------
    PlatformResponse

    Raises
    ------
    ProblemError
        As :func:`exact_response`.
    RunError
        If the solver fails on a segment.
    """
    analysis = modal_analysis(platform)
    t, a = _check_series(accel_t, accel_values)
    te = _check_eval(t_eval, t)
    y = np.concatenate(_initial(q0, qdot0))
    Minv_K = np.linalg.solve(analysis.M, analysis.K)
    Minv_P = np.linalg.solve(analysis.M, analysis.P)
    out = np.empty((4, te.size))
    j_of = np.clip(np.searchsorted(t, te, side="right") - 1, 0, t.size - 2)
    for j in range(t.size - 1):
        t_a, t_b, a_a = t[j], t[j + 1], a[j]
        slope = (a[j + 1] - a_a) / (t_b - t_a)

        def rhs(tt, yy):
            x_dd = a_a + slope * (tt - t_a)
            return np.concatenate([yy[2:], Minv_P * x_dd - Minv_K @ yy[:2]])

        sol = solve_ivp(rhs, (t_a, t_b), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        if not sol.success:
            raise RunError(f"solve_ivp failed on [{t_a:g}, {t_b:g}] s: {sol.message}")
        idx = np.flatnonzero(j_of == j)
        if idx.size:
            out[:, idx] = sol.sol(te[idx])
        y = sol.y[:, -1]
    q, qdot = out[:2], out[2:]
    accel = np.interp(te, t, a)
    return _response(analysis, te, accel, analysis.to_modal(q), analysis.to_modal(qdot), "solve_ivp")


def trapezoid_response(platform: BalloonPlatform | None, accel_t, accel_values) -> PlatformResponse:
    """The report's route: (3-30)-(3-33) with the trapezoid rule, at the samples.

    Starts at rest.  ``eta_dot`` comes from the same sums with the kernel
    ``cos ω(t - τ)``.

    Raises
    ------
    ProblemError
        If the samples are not equally spaced, or as :func:`exact_response`.
    """
    analysis = modal_analysis(platform)
    t, a = _check_series(accel_t, accel_values)
    dt = _uniform_step(t)
    N = analysis.modal_force[:, None] * a
    eta, eta_dot = _trapezoid_modal(analysis.omega, N, dt)
    return _response(analysis, t, a, eta, eta_dot, "trapezoid")


def free_mode_response(
    platform: BalloonPlatform | None, mode: int, theta1_0: float, t
) -> PlatformResponse:
    """Free oscillation released from rest in mode shape ``mode`` (0 or 1).

    ``q(t) = shape_mode * theta1_0 * cos(ω t)``: the set-up a patchboard
    for the modal equations is checked and scaled with.

    Parameters
    ----------
    platform : BalloonPlatform or None
    mode : int
        0 for the slow (≈10.3 s) mode, 1 for the fast (≈2.05 s) one.
    theta1_0 : float
        Initial theta1 (rad).
    t : array_like
        Times (s).
    """
    analysis = modal_analysis(platform)
    if mode not in (0, 1):
        raise ProblemError(f"mode must be 0 or 1, got {mode!r}")
    t = np.asarray(t, dtype=float)
    w = analysis.omega[mode]
    amp = np.zeros((2, 1))
    amp[mode, 0] = theta1_0 / analysis.U[0, mode]  # η amplitude giving theta1_0
    eta = amp * np.cos(w * t)
    eta_dot = -amp * w * np.sin(w * t)
    return _response(analysis, t, np.zeros_like(t), eta, eta_dot, "free")


# --------------------------------------------------------------------------
# The synthetic gust record


@dataclass(frozen=True)
class GustSegment:
    """A flight segment of the report (section 4.2) and its acceleration range (4.4)."""

    number: int
    t_start: float
    t_end: float
    accel_min: float
    accel_max: float


#: The report's two flight segments: 0-500 s and 5889-6389 s, with support
#: accelerations from -0.123 to 0.095 m/s² and from -0.055 to 0.10 m/s².
GUST_SEGMENTS = (
    GustSegment(1, 0.0, 500.0, -0.123, 0.095),
    GustSegment(2, 5889.0, 6389.0, -0.055, 0.10),
)
#: Sample interval: the report's program reads 1001 samples per 500 s
#: segment (Appendix I, ``DATA NDIM/1001/``), and Appendix II steps 0.5 s.
GUST_DT = 0.5
#: Seed of the shipped record.
GUST_SEED = 1982
#: Pass band of the shaping filter (Hz), around the slow mode's 0.097 Hz.
GUST_BAND_HZ = (0.05, 0.2)
#: File name of the shipped record under ``analogsim/data``.
GUST_CSV = "balloon_gust.csv"
#: Samples of filtered noise dropped at each end (250 s): the filter's
#: start-up transient, which would not look like the middle of a flight.
_GUST_PAD = 500


@dataclass(frozen=True)
class GustSeries:
    """A support-acceleration record of one or more flight segments.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time (s), in flight time as the report counts it.
    accel : ndarray, shape (n,)
        Support acceleration x'' (m/s²).
    segment : ndarray of int, shape (n,)
        Flight segment number of each sample.
    """

    t: np.ndarray
    accel: np.ndarray
    segment: np.ndarray

    def part(self, number: int) -> tuple[np.ndarray, np.ndarray]:
        """``(t, accel)`` of flight segment ``number``."""
        mask = self.segment == number
        if not np.any(mask):
            raise ProblemError(f"no flight segment {number!r} in the record")
        return self.t[mask], self.accel[mask]


def _gust_segment(seg: GustSegment, seed: int, dt: float, band) -> tuple[np.ndarray, np.ndarray]:
    n = int(round((seg.t_end - seg.t_start) / dt)) + 1
    # One generator per segment, keyed by (seed, segment): segments do not
    # shift when another one changes length.
    rng = np.random.default_rng([seed, seg.number])
    noise = rng.standard_normal(n + 2 * _GUST_PAD)
    sos = scipy.signal.butter(2, band, btype="bandpass", fs=1.0 / dt, output="sos")
    shaped = scipy.signal.sosfiltfilt(sos, noise)[_GUST_PAD:_GUST_PAD + n]
    # The affine map puts the extremes exactly on the report's range; it
    # adds a mean of about the range's midpoint, as a record whose extremes
    # are not symmetric has.
    lo, hi = shaped.min(), shaped.max()
    accel = seg.accel_min + (shaped - lo) * (seg.accel_max - seg.accel_min) / (hi - lo)
    t = seg.t_start + dt * np.arange(n)
    return t, accel


def synthetic_gust_series(
    seed: int = GUST_SEED,
    *,
    dt: float = GUST_DT,
    band_hz: tuple[float, float] = GUST_BAND_HZ,
    segments: tuple[GustSegment, ...] = GUST_SEGMENTS,
) -> GustSeries:
    """A synthetic support-acceleration record with the report's statistics.

    The report's measured accelerations (its Figs. 5-6, lost in the scan)
    are replaced by band-limited Gaussian noise: white noise through a
    2nd-order Butterworth band-pass (``band_hz``, run forward and backward,
    so 4th order in amplitude and no phase shift) puts the energy near the
    slow pendulum mode; each segment is then shifted and scaled so its
    minimum and maximum are exactly the report's.

    Parameters
    ----------
    seed : int
        Seed of :func:`numpy.random.default_rng` (with the segment number).
    dt : float
        Sample interval (s).
    band_hz : (float, float)
        Pass band of the shaping filter (Hz).
    segments : tuple of GustSegment
        Flight segments and their ranges.

    Returns
    -------
    GustSeries
    """
    dt = _positive("dt", dt)
    ts, accels, numbers = [], [], []
    for seg in segments:
        t, a = _gust_segment(seg, seed, dt, band_hz)
        ts.append(t)
        accels.append(a)
        numbers.append(np.full(t.size, seg.number, dtype=int))
    return GustSeries(np.concatenate(ts), np.concatenate(accels), np.concatenate(numbers))


_CSV_HEADER = ("t_s", "accel_m_s2", "segment")


def gust_csv_text(series: GustSeries | None = None) -> str:
    """The CSV text of ``series`` (the shipped record if omitted)."""
    series = series or synthetic_gust_series()
    lines = [",".join(_CSV_HEADER)]
    lines += [f"{t:.1f},{a:.12f},{s:d}" for t, a, s in zip(series.t, series.accel, series.segment)]
    return "\n".join(lines) + "\n"


def write_gust_csv(path: str | Path | None = None) -> Path:
    """Write the shipped record (``analogsim/data/balloon_gust.csv`` unless told)."""
    path = Path(path) if path is not None else data_path(GUST_CSV)
    write_text(path, gust_csv_text())
    return path


def load_gust_series(path: str | Path | None = None) -> GustSeries:
    """Read a record written by :func:`write_gust_csv` (the shipped one if omitted).

    Raises
    ------
    ParseError
        On a wrong header, a short row or a bad number, with its line.
    """
    path = Path(path) if path is not None else data_path(GUST_CSV)
    t, a, s = [], [], []
    with open(path, newline="", encoding="utf-8") as f:
        rows = csv.reader(f)
        header = next(rows, None)
        if header is None or tuple(h.strip() for h in header) != _CSV_HEADER:
            raise ParseError(f"expected the header {','.join(_CSV_HEADER)}", Location(str(path), 1, 1))
        for line, row in enumerate(rows, start=2):
            if not row:
                continue
            if len(row) != 3:
                raise ParseError(f"expected 3 fields (t_s,accel_m_s2,segment), got {len(row)}",
                                 Location(str(path), line, 1))
            try:
                t.append(float(row[0]))
                a.append(float(row[1]))
                s.append(int(row[2]))
            except ValueError as err:
                raise ParseError(f"bad number: {err}", Location(str(path), line, 1)) from None
    return GustSeries(np.array(t), np.array(a), np.array(s, dtype=int))


def gust_responses(
    series: GustSeries | None = None, platform: BalloonPlatform | None = None
) -> dict[int, dict[str, PlatformResponse]]:
    """Each flight segment's response, exact and by the report's trapezoid rule.

    Every segment starts from rest at its first sample, as the report's
    zero initial conditions (3-17) assume.

    Returns
    -------
    dict
        ``{segment number: {"exact": PlatformResponse, "trapezoid": PlatformResponse}}``.
    """
    series = series or load_gust_series()
    out = {}
    for number in np.unique(series.segment):
        t, a = series.part(int(number))
        out[int(number)] = {
            "exact": exact_response(platform, t, a),
            "trapezoid": trapezoid_response(platform, t, a),
        }
    return out


if __name__ == "__main__":  # regenerate the shipped record
    print(write_gust_csv())
