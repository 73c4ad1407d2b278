"""The launch vehicle of the report's § V, digitally: a reconstructed
Saturn V-class ascent, the rigid-body pitch-plane coefficients of (39)-(46),
the wind filter carried from altitude to flight time, and the exact mean
response and bending-moment variance the emulated boards are checked against.

Every number comes from ``analogsim/data/saturn_v_pitch.json``, a
**reconstruction** (the report prints no vehicle data): see
docs/launch-vehicle.md for each value, sourced or assumed, and why.

* :func:`fly_ascent` -- vertical rise, a constant-rate pitch-over, then a
  zero-lift gravity turn, on the US Standard Atmosphere 1976 (3 degrees of
  freedom: altitude, speed, flight-path angle).
* :class:`PitchPlane` -- ``x' = A x + b v_w`` and ``BM = c·x + d v_w`` for
  ``x = [p, φ, r]`` from (39)-(43), with the accelerometer loop.
* :func:`wind_in_time` -- the wind filter with flight time as its
  independent variable (chain rule through ``h = ∫ v dt``, ``v`` the altitude
  rate ``v sin γ``) and unit white noise in altitude written as ``w/√v``.
* :func:`combined_system` -- the 5-state system (48): ``[p, φ, r, s1, s2]``,
  the wind ``v_w = s1``.
* :func:`mean_response` -- the response to the design wind (exact digital).
* :func:`bending_moment_variance` -- σ_BM(t) from the Lyapunov equation;
  :func:`weighting_function` -- the same from the adjoint, digitally.

Both references integrate the ascent's own differential equations beside the
vehicle's (no interpolation of a stored trajectory) and restart the solver
wherever a coefficient has a kink: the wind table's corner altitudes, the
tropopause at 11 km (the atmosphere's temperature lapse stops there) and the
peak of the design wind.

Units: SI (m, s, kg, N, rad) for the vehicle; the wind model keeps the
report's altitude in km, so its coefficients are converted with the speed in
km/s.  The wind model's output is taken in m/s times ``wind_model_scale``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ..errors import Location, ProblemError
from ..io.resources import data_path
from .wind_model import WindModel

__all__ = [
    "G0",
    "TROPOPAUSE_M",
    "REQUIRED",
    "VehicleData",
    "VehicleConstants",
    "load_vehicle_data",
    "atmosphere",
    "FlightState",
    "flight_state",
    "climb_rate",
    "Ascent",
    "fly_ascent",
    "PitchRows",
    "pitch_rows",
    "PitchPlane",
    "design_wind",
    "wind_in_time",
    "combined_system",
    "MeanResponse",
    "mean_response",
    "BendingMomentVariance",
    "bending_moment_variance",
    "weighting_function",
    "reconstruction_label",
]

G0 = 9.80665  # m/s^2, standard gravity (also the g of the accelerometer equation (41))
P0 = 101325.0  # Pa, sea-level pressure
TROPOPAUSE_M = 11000.0  # the US 1976 temperature lapse ends here: a kink in the density
_R_AIR, _GAMMA_AIR = 287.053, 1.4
_LAPSE, _T0 = 0.0065, 288.15
_T11 = _T0 - _LAPSE * TROPOPAUSE_M
_P11 = P0 * (_T11 / _T0) ** (G0 / (_LAPSE * _R_AIR))

#: The keys a parameter file must give (each with value, unit, status, source).
REQUIRED = (
    "engines", "thrust_sl_per_engine", "isp_sl", "isp_vac", "swivel_fraction", "liftoff_mass",
    "attitude_gain", "rate_gain", "accelerometer_gain", "reference_area", "inertia_per_mass",
    "gimbal_to_cg", "normal_force_slope", "cp_ahead_of_cg", "drag_coefficient", "pitch_start_s",
    "pitch_kick_deg", "pitch_kick_s", "bm_alpha_lever", "bm_beta_lever", "design_wind_peak",
    "design_wind_peak_km", "wind_model_scale", "noise_start_km", "time_start_s", "time_end_s",
)


# ---------------------------------------------------------------------------
# The parameter set
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class VehicleData:
    """The parameter set: ``data[name]`` is the value in SI; ``entries`` keep units, status and source."""

    name: str
    status: str
    note: str
    entries: dict
    path: str

    def __getitem__(self, key: str) -> float:
        return float(self.entries[key]["value"])

    def assumed(self) -> list[str]:
        """Keys whose status is not ``sourced``: the reconstruction's assumptions."""
        return [k for k, e in self.entries.items() if e.get("status") != "sourced"]

    def sourced(self) -> list[str]:
        return [k for k, e in self.entries.items() if e.get("status") == "sourced"]

    @property
    def label(self) -> str:
        """One line naming the set as a reconstruction (for every output)."""
        return reconstruction_label(self)

    def describe(self) -> dict:
        """The ``parameters`` entry of a JSON output."""
        return {
            "name": self.name,
            "status": self.status,
            "reconstruction": self.status != "sourced",
            "file": Path(self.path).name,
            "label": self.label,
            "sourced": self.sourced(),
            "assumed": self.assumed(),
        }


def reconstruction_label(data: VehicleData) -> str:
    return (f"parameter set: {data.name} from {Path(data.path).name}, a {data.status} -- the report gives no "
            f"vehicle data; {len(data.assumed())} of {len(data.entries)} values are assumptions")


def load_vehicle_data(path: str | Path | None = None) -> VehicleData:
    """Read a parameter file (default: the shipped Saturn V-class reconstruction).

    Raises
    ------
    ProblemError
        naming the file (and the line, for malformed JSON) for a file that
        cannot be read, a missing key, or a value that is not a finite number.
    """
    path = Path(path) if path else data_path("saturn_v_pitch.json")
    where = Location(str(path))
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise ProblemError(f"cannot read the vehicle parameter file: {err.strerror or err}", where) from None
    except json.JSONDecodeError as err:
        raise ProblemError(f"not valid JSON: {err.msg}", Location(str(path), err.lineno, err.colno)) from None
    except UnicodeDecodeError:
        raise ProblemError("not UTF-8 text", where) from None
    entries = raw.get("parameters") if isinstance(raw, dict) else None
    if not isinstance(entries, dict):
        raise ProblemError("expected an object with a \"parameters\" object of entries", where)
    missing = [k for k in REQUIRED if k not in entries]
    if missing:
        raise ProblemError(f"missing parameter(s) {', '.join(missing)}; each needs value, unit, status and source", where)
    for k, e in entries.items():
        try:
            value = float(e["value"])
        except (KeyError, TypeError, ValueError):
            raise ProblemError(f"parameter {k!r}: expected {{\"value\": NUMBER, \"unit\": ..., \"status\": ..., "
                               "\"source\": ...}", where) from None
        if not math.isfinite(value):
            raise ProblemError(f"parameter {k!r}: {value!r} is not a finite number", where)
    positive = ("thrust_sl_per_engine", "isp_sl", "isp_vac", "liftoff_mass", "reference_area", "inertia_per_mass",
                "engines", "pitch_kick_s", "time_end_s")
    for k in positive:
        if not float(entries[k]["value"]) > 0:
            raise ProblemError(f"parameter {k!r} must be positive, got {entries[k]['value']!r}", where)
    if not float(entries["time_end_s"]["value"]) > float(entries["time_start_s"]["value"]):
        raise ProblemError("time_end_s must exceed time_start_s", where)
    return VehicleData(str(raw.get("name", path.stem)), str(raw.get("status", "reconstruction")),
                       str(raw.get("note", "")), entries, str(path))


# ---------------------------------------------------------------------------
# Atmosphere and ascent
# ---------------------------------------------------------------------------


def atmosphere(h):
    """US Standard Atmosphere 1976 below 20 km: density (kg/m³), speed of sound (m/s), pressure (Pa)."""
    h = np.asarray(h, dtype=float)
    T = np.where(h < TROPOPAUSE_M, _T0 - _LAPSE * h, _T11)
    p = np.where(
        h < TROPOPAUSE_M,
        P0 * (T / _T0) ** (G0 / (_LAPSE * _R_AIR)),
        _P11 * np.exp(-G0 * (h - TROPOPAUSE_M) / (_R_AIR * _T11)),
    )
    return p / (_R_AIR * T), np.sqrt(_GAMMA_AIR * _R_AIR * T), p


def _atmosphere1(h: float) -> tuple[float, float]:
    """(density, pressure) at one altitude, in plain floats (the solvers' inner loop)."""
    if h < TROPOPAUSE_M:
        T = _T0 - _LAPSE * h
        p = P0 * (T / _T0) ** (G0 / (_LAPSE * _R_AIR))
    else:
        T = _T11
        p = _P11 * math.exp(-G0 * (h - TROPOPAUSE_M) / (_R_AIR * T))
    return p / (_R_AIR * T), p


@dataclass(frozen=True)
class VehicleConstants:
    """The parameter set as plain floats, in SI."""

    f_sl: float
    f_vac: float
    mdot: float
    m0: float
    area: float
    cd: float
    t_kick: float
    t_turn: float
    kick_rate: float
    swivel: float
    f0: float  # Q F0 alpha: normal force per dynamic pressure per radian
    f1: float  # Q F1 alpha: pitching moment about the centre of mass (negative: destabilizing)
    xe: float
    ipm: float
    a0: float
    a1: float
    g2: float
    bm_a: float
    bm_b: float

    @classmethod
    def of(cls, d: VehicleData) -> "VehicleConstants":
        f_sl = d["engines"] * d["thrust_sl_per_engine"]
        f0 = d["normal_force_slope"] * d["reference_area"]
        return cls(
            f_sl=f_sl, f_vac=f_sl * d["isp_vac"] / d["isp_sl"], mdot=f_sl / d["isp_sl"], m0=d["liftoff_mass"],
            area=d["reference_area"], cd=d["drag_coefficient"], t_kick=d["pitch_start_s"],
            t_turn=d["pitch_start_s"] + d["pitch_kick_s"], kick_rate=math.radians(d["pitch_kick_deg"]) / d["pitch_kick_s"],
            swivel=d["swivel_fraction"], f0=f0, f1=-f0 * d["cp_ahead_of_cg"], xe=d["gimbal_to_cg"],
            ipm=d["inertia_per_mass"], a0=d["attitude_gain"], a1=d["rate_gain"], g2=d["accelerometer_gain"],
            bm_a=d["bm_alpha_lever"], bm_b=d["bm_beta_lever"],
        )


class FlightState(NamedTuple):
    dh: float
    dv: float
    dgamma: float
    m: float
    thrust: float
    drag: float
    q: float


def flight_state(k: VehicleConstants, t: float, h: float, v: float, gamma: float) -> FlightState:
    """The ascent's right-hand side and the quantities the vehicle equations need."""
    rho, p = _atmosphere1(h)
    thrust = k.f_vac - (k.f_vac - k.f_sl) * p / P0
    q = 0.5 * rho * v * v
    drag = q * k.area * k.cd
    m = k.m0 - k.mdot * t
    dv = (thrust - drag) / m - G0 * math.sin(gamma)
    if t < k.t_kick:
        dgamma = 0.0
    elif t < k.t_turn:
        dgamma = -k.kick_rate
    else:  # zero-lift gravity turn: the path bends under gravity alone
        dgamma = -G0 * math.cos(gamma) / v
    return FlightState(v * math.sin(gamma), dv, dgamma, m, thrust, drag, q)


def climb_rate(f: FlightState, v: float, gamma: float) -> tuple[float, float]:
    """The altitude rate dh/dt = v sin(gamma) and its derivative (m/s, m/s²)."""
    return f.dh, f.dv * math.sin(gamma) + v * math.cos(gamma) * f.dgamma


@dataclass
class Ascent:
    """A reconstructed ascent: samples for plots and tables, and the stitched
    dense output of its solution for smooth values at any time.

    ``segments`` are ``(t_start, t_end, OdeSolution)``: the solver restarted at
    the end of the vertical rise, at the end of the pitch-over and where the
    vehicle passes the tropopause.
    """

    t: np.ndarray
    h: np.ndarray
    v: np.ndarray
    gamma: np.ndarray  # flight-path angle, rad from horizontal
    m: np.ndarray
    thrust: np.ndarray
    drag: np.ndarray
    q: np.ndarray
    mach: np.ndarray
    consts: VehicleConstants = field(repr=False, default=None)
    segments: tuple = field(repr=False, default=())

    def state(self, t) -> np.ndarray:
        """``[h, v, gamma]`` at ``t`` (float: shape (3,); array: shape (3, n))."""
        t_arr = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((3, t_arr.size))
        edges = np.array([s[0] for s in self.segments] + [self.segments[-1][1]])
        which = np.clip(np.searchsorted(edges, t_arr, side="right") - 1, 0, len(self.segments) - 1)
        for i in np.unique(which):
            a, b, sol = self.segments[i]
            mask = which == i
            out[:, mask] = sol(np.clip(t_arr[mask], a, b))
        return out[:, 0] if np.ndim(t) == 0 else out

    def flight(self, t: float) -> FlightState:
        h, v, g = self.state(float(t))
        return flight_state(self.consts, float(t), float(h), float(v), float(g))

    def at(self, name: str, t):
        """``h``, ``v``, ``gamma``, ``m``, ``thrust``, ``drag``, ``q`` or ``dv`` (dv/dt) at time ``t``."""
        if name in ("h", "v", "gamma"):
            return self.state(t)[("h", "v", "gamma").index(name)]
        values = [getattr(self.flight(x), "dv" if name == "dv" else name) for x in np.atleast_1d(t)]
        return values[0] if np.ndim(t) == 0 else np.array(values)

    def dvdt(self, t):
        return self.at("dv", t)

    def climb(self, t: float) -> tuple[float, float]:
        """``(dh/dt, d²h/dt²)`` at time ``t``: the altitude rate the wind filter is converted with."""
        h, v, g = (float(x) for x in self.state(float(t)))
        return climb_rate(flight_state(self.consts, float(t), h, v, g), v, g)

    @cached_property
    def max_q(self) -> tuple[float, float, float]:
        """``(t, Q, h)`` at the maximum dynamic pressure (refined off the sample grid)."""
        i = int(np.argmax(self.q))
        lo, hi = self.t[max(i - 1, 0)], self.t[min(i + 1, self.t.size - 1)]
        best = minimize_scalar(lambda x: -self.flight(x).q, bounds=(lo, hi), method="bounded",
                               options={"xatol": 1e-6})
        t = float(best.x)
        return t, float(self.flight(t).q), float(self.state(t)[0])

    def time_at_altitude(self, h_m: float) -> float:
        """The flight time at which the vehicle passes altitude ``h_m`` (m), to solver precision."""
        if not self.h[0] <= h_m <= self.h[-1]:
            raise ProblemError(f"the ascent does not pass {h_m:g} m (it spans {self.h[0]:g} to {self.h[-1]:g} m)")
        i = int(np.searchsorted(self.h, h_m))
        if self.h[i] == h_m:
            return float(self.t[i])
        return float(brentq(lambda x: self.state(x)[0] - h_m, self.t[i - 1], self.t[i], xtol=1e-12, rtol=1e-14))


def fly_ascent(data: VehicleData, t_end: float = 110.0) -> Ascent:
    """The reconstructed ascent from liftoff to ``t_end`` s (see the module doc).

    Raises
    ------
    ProblemError
        if the solver fails or the vehicle does not climb (thrust below weight).
    """
    k = VehicleConstants.of(data)
    if k.f_sl <= k.m0 * G0:
        raise ProblemError(f"liftoff thrust {k.f_sl:.4g} N does not exceed the weight {k.m0 * G0:.4g} N",
                           Location(data.path))

    def rhs(t, y):
        f = flight_state(k, t, y[0], y[1], y[2])
        return [f.dh, f.dv, f.dgamma]

    def tropopause(t, y):
        return y[0] - TROPOPAUSE_M

    tropopause.terminal, tropopause.direction = True, 1
    phases = [x for x in (0.0, k.t_kick, k.t_turn) if x < t_end] + [t_end]
    y = np.array([0.0, 0.0, math.pi / 2])
    segments = []
    for a, b in zip(phases, phases[1:]):
        while a < b:
            sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=[1e-9, 1e-11, 1e-14],
                            dense_output=True, events=tropopause if y[0] < TROPOPAUSE_M else None)
            if not sol.success:
                raise ProblemError(f"the ascent solve failed between {a:g} and {b:g} s: {sol.message}")
            end = float(sol.t[-1])
            segments.append((a, end, sol.sol))
            y = sol.y[:, -1].copy()
            if sol.status == 1:  # at the tropopause: restart above it
                y[0] = max(y[0], TROPOPAUSE_M)
            a = end
    t = np.linspace(0.0, t_end, int(round(t_end / 0.05)) + 1)
    asc = Ascent(t, *(np.zeros(t.size) for _ in range(8)), consts=k, segments=tuple(segments))
    h, v, g = asc.state(t)
    flights = [flight_state(k, float(ti), float(hi), float(vi), float(gi)) for ti, hi, vi, gi in zip(t, h, v, g)]
    _, a_sound, _ = atmosphere(h)
    asc.h, asc.v, asc.gamma = h, v, g
    asc.m, asc.thrust, asc.drag, asc.q = (np.array([getattr(f, n) for f in flights]) for n in ("m", "thrust", "drag", "q"))
    asc.mach = v / a_sound
    if np.any(np.diff(h[t > 1.0]) <= 0):
        raise ProblemError("the reconstructed ascent does not climb monotonically: check the pitch program",
                           Location(data.path))
    return asc


# ---------------------------------------------------------------------------
# The pitch plane, (39)-(46)
# ---------------------------------------------------------------------------


class PitchRows(NamedTuple):
    """``p' = A[0]·x + b[0] v_w``, ``r' = A[2]·x + b[2] v_w``, ``BM = c·x + d v_w`` (x = [p, φ, r])."""

    a11: float
    a12: float
    a13: float
    c1: float
    a31: float
    a32: float
    a33: float
    c2: float
    a61: float
    a62: float
    a63: float
    a64: float


def pitch_rows(k: VehicleConstants, m: float, thrust: float, drag: float, q: float, v: float) -> PitchRows:
    """(39)-(43) solved for the state form (45)-(46), with the accelerometer loop.

    With ``D = m - Fs g2`` (the accelerometer makes β depend on Ÿ):
    ``Ÿ = [Fs a1 p + (F - X + Fs(a0 - g2 g) + Q F0) φ - Q F0 r/v + Q F0 v_w/v] / D``,
    ``β = a1 p + (a0 - g2 g) φ + g2 Ÿ``, ``α = φ - r/v + v_w/v``,
    ``I p' = -Fs X_E β - Q F1 α``, ``BM = M'β β + M'α α``.
    """
    fs = k.swivel * thrust
    inertia = k.ipm * m
    g2 = k.g2
    den = m - fs * g2
    qf0 = q * k.f0
    y1, y2, y3, yw = fs * k.a1 / den, (thrust - drag + fs * (k.a0 - g2 * G0) + qf0) / den, -qf0 / (v * den), qf0 / (v * den)
    b1, b2, b3, bw = k.a1 + g2 * y1, k.a0 - g2 * G0 + g2 * y2, g2 * y3, g2 * yw
    mb, ma = fs * k.bm_b, qf0 * k.bm_a
    ctl, aero = -fs * k.xe / inertia, -q * k.f1 / inertia
    return PitchRows(
        ctl * b1, ctl * b2 + aero, ctl * b3 - aero / v, ctl * bw + aero / v,
        y1, y2, y3, yw,
        mb * b1, mb * b2 + ma, mb * b3 - ma / v, mb * bw + ma / v,
    )


class PitchPlane:
    """Rigid-body pitch plane with attitude/rate/accelerometer control, (39)-(46).

    States ``[p, phi, r]`` (pitch rate, attitude, lateral velocity); the wind
    ``v_w`` enters through the angle of attack (42).  ``matrices(t)`` gives
    ``A`` (3×3), ``b`` (wind input), ``c`` and ``d`` of ``BM = c·x + d·v_w``:
    Table 2's ``a11 … a34`` and ``a61 … a63``, and ``d = a64``, the wind's own
    term of the angle of attack (the report's (46) leaves it out; with the wind
    a state of (48) it belongs to the output).
    """

    def __init__(self, data: VehicleData, ascent: Ascent):
        self.data, self.ascent = data, ascent
        self.consts = VehicleConstants.of(data)

    def coefficients(self, t: float) -> dict[str, float]:
        """The physical coefficients of (39)-(43) at time ``t`` (SI)."""
        k, f = self.consts, self.ascent.flight(t)
        v = float(self.ascent.state(t)[1])
        fs = k.swivel * f.thrust
        return {
            "I": k.ipm * f.m, "m": f.m, "F": f.thrust, "X": f.drag, "Q": f.q, "v": v, "Fs": fs, "XE": k.xe,
            "F0": k.f0, "F1": k.f1, "a0": k.a0, "a1": k.a1, "g2": k.g2, "g": G0,
            "Mb": fs * k.bm_b, "Ma": f.q * k.f0 * k.bm_a,
        }

    def rows(self, t: float) -> PitchRows:
        f = self.ascent.flight(t)
        return pitch_rows(self.consts, f.m, f.thrust, f.drag, f.q, float(self.ascent.state(t)[1]))

    def matrices(self, t: float):
        """``(A, b, c, d)`` at time ``t``."""
        r = self.rows(t)
        A = np.array([[r.a11, r.a12, r.a13], [1.0, 0.0, 0.0], [r.a31, r.a32, r.a33]])
        return A, np.array([r.c1, 0.0, r.c2]), np.array([r.a61, r.a62, r.a63]), r.a64


def design_wind(data: VehicleData, h_m):
    """The stand-in for the 95 % speed / 99 % shear design profile (m/s): a
    triangle, rising at a constant shear from zero at the ground to its peak,
    then falling at the same shear to zero at twice the peak's altitude."""
    peak, at = data["design_wind_peak"], 1000.0 * data["design_wind_peak_km"]
    h = np.asarray(h_m, dtype=float)
    out = peak * np.clip(np.where(h <= at, h / at, 2.0 - h / at), 0.0, None)
    return float(out) if np.ndim(h_m) == 0 else out


# ---------------------------------------------------------------------------
# The wind filter in flight time, and the combined system (48)
# ---------------------------------------------------------------------------


def _piece(model, h_mid_km: float):
    """The coefficient piece of the wind model for the segment holding ``h_mid_km``."""
    return model.piece(h_mid_km) if hasattr(model, "piece") else model


def wind_in_time(piece, h_km: float, v_kms: float, dv_kms2: float, scale: float = 1.0) -> tuple[float, float, float, float]:
    """The wind filter with flight time as independent variable (docs/launch-vehicle.md, the chain rule).

    Here ``v`` is the **altitude rate** ``dh/dt`` (``h = ∫ v dt``), which on an
    inclined path is ``v sin γ``, not the vehicle's speed along it.
    ``y_hh + a1 y_h + a0 y = b1 x_h + b0 x`` with ``d/dh = (1/v) d/dt`` is
    ``ÿ + A1 ẏ + A0 y = v b1 ẋ + v² b0 x``, ``A1 = v a1 - v̇/v``, ``A0 = v² a0``;
    unit white noise in altitude is ``x = w/√v`` (``w`` unit white noise in
    time), so the input side is ``B1 ẇ + B0 w`` with ``B1 = √v b1`` and
    ``B0 = v^{3/2} b0 - b1 v̇/(2√v)``.  In state-space form (``s1 = y``,
    ``s2 = ẏ - B1 w``) the input vector is ``[B1, B2]``, ``B2 = B0 - Ḃ1 - A1 B1``,
    ``Ḃ1 = b1 v̇/(2√v) + v^{3/2} db1/dh``.

    ``piece`` gives ``coefficients(h)`` and ``b1_slope(h)`` (a
    :class:`~analogsim.record.wind_model.LinearPiece` or a :class:`~analogsim.analysis.coefficients.FunctionModel`);
    ``v_kms`` (dh/dt) in km/s, ``dv_kms2`` (d²h/dt²) in km/s²; ``scale`` multiplies the output
    (m/s per unit of the model).  Returns ``(A0, A1, B1, B2)``, B scaled.
    """
    a0, a1, b0, b1 = piece.coefficients(h_km)
    b1h = piece.b1_slope(h_km)
    sv = math.sqrt(v_kms)
    A0 = v_kms * v_kms * a0
    A1 = v_kms * a1 - dv_kms2 / v_kms
    B1 = sv * b1
    B0 = v_kms * sv * b0 - 0.5 * b1 * dv_kms2 / sv
    dB1 = 0.5 * b1 * dv_kms2 / sv + sv * v_kms * b1h
    return A0, A1, scale * B1, scale * (B0 - dB1 - A1 * B1)


def _assemble(r: PitchRows, w: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A0, A1, B1, B2 = w
    A = np.array([
        [r.a11, r.a12, r.a13, r.c1, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [r.a31, r.a32, r.a33, r.c2, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, -A0, -A1],
    ])
    return A, np.array([0.0, 0.0, 0.0, B1, B2]), np.array([r.a61, r.a62, r.a63, r.a64, 0.0])


def combined_system(data: VehicleData, ascent: Ascent, model=None, t: float = 60.0, piece=None):
    """``(A, B, C)`` of (48) at time ``t``: state ``[p, phi, r, s1, s2]``,
    ``s' = A s + B w`` for unit white noise ``w`` in time, ``BM = C·s``.

    ``piece`` selects the wind-table segment (default: the one holding the
    altitude at ``t``; at a corner, the segment above it).
    """
    model = model or WindModel.interim()
    k = VehicleConstants.of(data)
    h, v, g = (float(x) for x in ascent.state(float(t)))
    f = flight_state(k, float(t), h, v, g)
    piece = piece or _piece(model, h / 1000.0)
    rate, accel = climb_rate(f, v, g)
    w = wind_in_time(piece, h / 1000.0, rate / 1000.0, accel / 1000.0, data["wind_model_scale"])
    return _assemble(pitch_rows(k, f.m, f.thrust, f.drag, f.q, v), w)


# ---------------------------------------------------------------------------
# Exact references
# ---------------------------------------------------------------------------


def _time_edges(ascent: Ascent, t0: float, t1: float, altitudes_m) -> list[float]:
    """``t0``, the times the vehicle passes ``altitudes_m`` strictly between, ``t1``."""
    times = []
    for hm in altitudes_m:
        if ascent.h[0] <= hm <= ascent.h[-1]:
            tc = ascent.time_at_altitude(hm)
            if t0 + 1e-9 < tc < t1 - 1e-9:
                times.append(tc)
    return [t0, *sorted(set(times)), t1]


class MeanResponse(NamedTuple):
    """The response to the design wind: ``t`` (s), ``x`` (3, n) = [p, φ, r], ``bm`` (N·m), ``wind`` (m/s)."""

    t: np.ndarray
    x: np.ndarray
    bm: np.ndarray
    wind: np.ndarray


def mean_response(data: VehicleData, ascent: Ascent | None = None, t0: float | None = None, t1: float | None = None,
                  t_eval=None, rtol: float = 1e-11) -> MeanResponse:
    """Vehicle states and bending moment for the design wind, zero state at ``t0``
    (default the set's ``time_start_s``), exact digital (DOP853, restarted at
    the tropopause and at the wind's peak)."""
    ascent = ascent or fly_ascent(data)
    k = VehicleConstants.of(data)
    t0 = data["time_start_s"] if t0 is None else float(t0)
    t1 = data["time_end_s"] if t1 is None else float(t1)
    t_eval = np.linspace(t0, t1, 501) if t_eval is None else np.asarray(t_eval, dtype=float)
    peak, at = data["design_wind_peak"], 1000.0 * data["design_wind_peak_km"]

    def wind(h):
        return peak * max(h / at if h <= at else 2.0 - h / at, 0.0)

    def rhs(t, y):
        f = flight_state(k, t, y[0], y[1], y[2])
        r = pitch_rows(k, f.m, f.thrust, f.drag, f.q, y[1])
        vw = wind(y[0])
        p, phi, lat = y[3], y[4], y[5]
        return [f.dh, f.dv, f.dgamma, r.a11 * p + r.a12 * phi + r.a13 * lat + r.c1 * vw, p,
                r.a31 * p + r.a32 * phi + r.a33 * lat + r.c2 * vw]

    edges = _time_edges(ascent, t0, t1, [TROPOPAUSE_M, at, 2 * at])
    y = np.concatenate([ascent.state(t0), np.zeros(3)])
    out = np.empty((6, t_eval.size))
    for i, (a, b) in enumerate(zip(edges, edges[1:])):
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=[1e-8, 1e-10, 1e-13, 1e-15, 1e-14, 1e-11],
                        dense_output=True)
        if not sol.success:
            raise ProblemError(f"the mean-response solve failed between {a:g} and {b:g} s: {sol.message}")
        inside = (t_eval >= a) & ((t_eval < b) | (i == len(edges) - 2))
        if inside.any():
            out[:, inside] = sol.sol(t_eval[inside])
        y = sol.y[:, -1]
    bm = np.empty(t_eval.size)
    vw = np.empty(t_eval.size)
    for i, t in enumerate(t_eval):
        h, v, g = out[:3, i]
        f = flight_state(k, float(t), h, v, g)
        r = pitch_rows(k, f.m, f.thrust, f.drag, f.q, v)
        vw[i] = wind(h)
        bm[i] = r.a61 * out[3, i] + r.a62 * out[4, i] + r.a63 * out[5, i] + r.a64 * vw[i]
    return MeanResponse(t_eval, out[3:], bm, vw)


class BendingMomentVariance(NamedTuple):
    """``t`` (s), ``sigma`` (N·m), ``variance`` (N²m²) of the bending moment, the
    noise start ``t_start`` (s) and the state covariance ``P`` (n, 5, 5)."""

    t: np.ndarray
    sigma: np.ndarray
    variance: np.ndarray
    t_start: float
    P: np.ndarray


_IU = np.triu_indices(5)


def _wind_segments(model, ascent: Ascent, t0: float, t1: float) -> list[tuple[float, float, object]]:
    """``(ta, tb, piece)``: time segments with one wind piece each, split at the
    wind table's corners and at the tropopause."""
    corners = [1000.0 * c for c in np.atleast_1d(model.corners)]
    edges = _time_edges(ascent, t0, t1, [*corners, TROPOPAUSE_M])
    out = []
    for a, b in zip(edges, edges[1:]):
        h_mid = float(ascent.state(0.5 * (a + b))[0]) / 1000.0
        out.append((a, b, _piece(model, h_mid)))
    return out


def bending_moment_variance(data: VehicleData, ascent: Ascent | None = None, model=None, t_eval=None,
                            rtol: float = 1e-10) -> BendingMomentVariance:
    """σ_BM(t) from the Lyapunov equation ``P' = A P + P Aᵀ + B Bᵀ`` of (48).

    The wind filter starts at rest, its white noise switched on, where the
    vehicle passes ``noise_start_km``; the vehicle is at rest there too (its
    perturbation state is zero).  Only the 15 distinct entries of the
    symmetric ``P`` are integrated, beside the ascent's own equations.
    """
    ascent = ascent or fly_ascent(data)
    model = model or WindModel.interim()
    k = VehicleConstants.of(data)
    scale = data["wind_model_scale"]
    t_start = ascent.time_at_altitude(1000.0 * data["noise_start_km"])
    t_eval = np.linspace(data["time_start_s"], data["time_end_s"], 11) if t_eval is None else np.atleast_1d(
        np.asarray(t_eval, dtype=float))
    if t_eval.min() < t_start:
        raise ProblemError(f"sigma_BM is wanted at t = {t_eval.min():g} s, before the noise starts at {t_start:.4g} s")

    def rhs_for(piece):
        def rhs(t, y):
            f = flight_state(k, t, y[0], y[1], y[2])
            rate, accel = climb_rate(f, y[1], y[2])
            w = wind_in_time(piece, y[0] / 1000.0, rate / 1000.0, accel / 1000.0, scale)
            A, B, _ = _assemble(pitch_rows(k, f.m, f.thrust, f.drag, f.q, y[1]), w)
            P = np.empty((5, 5))
            P[_IU] = y[3:]
            P.T[_IU] = y[3:]
            M = A @ P
            dP = M + M.T + np.outer(B, B)
            return np.concatenate(([f.dh, f.dv, f.dgamma], dP[_IU]))

        return rhs

    y = np.concatenate([ascent.state(t_start), np.zeros(15)])
    atol = np.concatenate([[1e-8, 1e-10, 1e-13], np.full(15, 1e-22)])
    t_top = float(t_eval.max())
    states = np.empty((t_eval.size, 18))
    segments = _wind_segments(model, ascent, t_start, t_top) if t_top > t_start else []
    for i, (a, b, piece) in enumerate(segments):
        sol = solve_ivp(rhs_for(piece), (a, b), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        if not sol.success:
            raise ProblemError(f"the Lyapunov solve failed between {a:g} and {b:g} s: {sol.message}")
        inside = (t_eval >= a) & ((t_eval < b) | (i == len(segments) - 1))
        if inside.any():
            states[inside] = sol.sol(t_eval[inside]).T
        y = sol.y[:, -1]
    states[t_eval == t_start] = np.concatenate([ascent.state(t_start), np.zeros(15)])
    P = np.empty((t_eval.size, 5, 5))
    var = np.empty(t_eval.size)
    for i, t in enumerate(t_eval):
        P[i][_IU] = states[i, 3:]
        P[i].T[_IU] = states[i, 3:]
        h, v, g = states[i, :3]
        f = flight_state(k, float(t), h, v, g)
        C = _assemble(pitch_rows(k, f.m, f.thrust, f.drag, f.q, v), (0.0, 0.0, 0.0, 0.0))[2]
        var[i] = float(C @ P[i] @ C)
    return BendingMomentVariance(t_eval, np.sqrt(np.maximum(var, 0.0)), var, t_start, P)


def weighting_function(data: VehicleData, ascent: Ascent, t1: float, model=None, points: int = 401,
                       rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray, float]:
    """The bending-moment weighting function by the adjoint, digitally.

    ``λ' = -Aᵀ λ`` from ``λ(t1) = C(t1)`` back to the noise start, ``g(t1, τ) = λ(τ)·B(τ)``
    and ``σ²(t1) = ∫ g² dτ``.  Returns ``(tau, g, variance)``, ``tau`` ascending.
    The ascent is read from its dense output (it runs backwards here).
    """
    model = model or WindModel.interim()
    k = VehicleConstants.of(data)
    scale = data["wind_model_scale"]
    t_start = ascent.time_at_altitude(1000.0 * data["noise_start_km"])
    segments = _wind_segments(model, ascent, t_start, float(t1))
    last = segments[-1][2]

    def system(t, piece):
        h, v, g = (float(x) for x in ascent.state(t))
        f = flight_state(k, t, h, v, g)
        rate, accel = climb_rate(f, v, g)
        w = wind_in_time(piece, h / 1000.0, rate / 1000.0, accel / 1000.0, scale)
        return _assemble(pitch_rows(k, f.m, f.thrust, f.drag, f.q, v), w)

    lam = system(float(t1), last)[2]
    y = np.concatenate([lam, [0.0]])
    taus, gs = [], []
    for a, b, piece in reversed(segments):
        def rhs(t, y, piece=piece):
            A, B, _ = system(t, piece)
            g = y[:5] @ B
            return np.concatenate([-A.T @ y[:5], [-g * g]])

        sol = solve_ivp(rhs, (b, a), y, method="DOP853", rtol=rtol, atol=1e-20, dense_output=True)
        if not sol.success:
            raise ProblemError(f"the adjoint solve failed between {b:g} and {a:g} s: {sol.message}")
        n = max(int(points * (b - a) / (t1 - t_start)), 3)
        tt = np.linspace(b, a, n)
        lam_t = sol.sol(tt)
        taus.append(tt)
        gs.append(np.array([lam_t[:5, j] @ system(float(x), piece)[1] for j, x in enumerate(tt)]))
        y = sol.y[:, -1]
    tau = np.concatenate(taus)[::-1]
    g = np.concatenate(gs)[::-1]
    return tau, g, float(y[5])
