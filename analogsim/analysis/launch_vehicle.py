"""The launch vehicle of the report's § V, digitally: a reconstructed
Saturn V-class ascent, the rigid-body pitch-plane coefficients of (39)-(46),
the wind filter carried from altitude to flight time, and the exact mean
response and bending-moment variance the emulated boards are checked against.

Every number comes from ``analogsim/data/saturn_v_pitch.json``, a
reconstruction (the report prints no vehicle data): see docs/launch-vehicle.md.

Units: SI (m, s, kg, N, rad) for the vehicle; the wind model keeps the
report's altitude in km, so its coefficients are converted with the speed in
km/s.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ProblemError
from ..resources import data_path
from .wind import WindModel

__all__ = [
    "VehicleData",
    "load_vehicle_data",
    "atmosphere",
    "Ascent",
    "fly_ascent",
    "PitchPlane",
    "design_wind",
    "mean_response",
    "bending_moment_variance",
    "G0",
]

G0 = 9.80665  # m/s^2
_R_AIR, _GAMMA_AIR = 287.053, 1.4
_EARTH_RADIUS = 6.371e6


@dataclass(frozen=True)
class VehicleData:
    """The parameter set: ``values[name]`` in SI; ``entries`` keep units, status and source."""

    name: str
    status: str
    note: str
    entries: dict
    path: str

    def __getitem__(self, key: str) -> float:
        return float(self.entries[key]["value"])

    def assumed(self) -> list[str]:
        return [k for k, e in self.entries.items() if e.get("status") != "sourced"]

    def describe(self) -> dict:
        return {"name": self.name, "status": self.status, "file": Path(self.path).name, "assumed": self.assumed()}


def load_vehicle_data(path: str | Path | None = None) -> VehicleData:
    path = Path(path) if path else data_path("saturn_v_pitch.json")
    try:
        raw = json.loads(path.read_text())
        entries = raw["parameters"]
        for k, e in entries.items():
            if not math.isfinite(float(e["value"])):
                raise ValueError(f"{k} is not finite")
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ProblemError(f"cannot read the vehicle parameter file: {err}") from None
    return VehicleData(raw.get("name", path.stem), raw.get("status", "reconstruction"), raw.get("note", ""), entries, str(path))


def atmosphere(h):
    """US Standard Atmosphere 1976 below 20 km: density (kg/m^3) and speed of sound (m/s)."""
    h = np.asarray(h, dtype=float)
    t11, p11 = 216.65, 22632.06
    T = np.where(h < 11000.0, 288.15 - 0.0065 * h, t11)
    p = np.where(
        h < 11000.0,
        101325.0 * (T / 288.15) ** (G0 / (0.0065 * _R_AIR)),
        p11 * np.exp(-G0 * (h - 11000.0) / (_R_AIR * t11)),
    )
    return p / (_R_AIR * T), np.sqrt(_GAMMA_AIR * _R_AIR * T), p


@dataclass
class Ascent:
    """A reconstructed ascent: samples for plots and tables, and smooth
    functions of time (the solver's dense output) for the dynamics."""

    t: np.ndarray
    h: np.ndarray
    v: np.ndarray
    gamma: np.ndarray  # flight-path angle, rad from horizontal
    m: np.ndarray
    thrust: np.ndarray
    drag: np.ndarray
    q: np.ndarray
    state: object = None  # t -> (h, v), the dense output
    derived: object = None  # (t, h, v) -> dict of thrust, drag, q, m, gamma, dv

    def at(self, name: str, t):
        """``h``, ``v``, ``gamma``, ``m``, ``thrust``, ``drag`` or ``q`` at time ``t`` (smooth)."""
        h, v = self.state(t)
        if name == "h":
            return h
        if name == "v":
            return v
        return self.derived(t, h, v)[name]

    def dvdt(self, t):
        h, v = self.state(t)
        return self.derived(t, h, v)["dv"]

    @cached_property
    def max_q(self) -> tuple[float, float, float]:
        i = int(np.argmax(self.q))
        return float(self.t[i]), float(self.q[i]), float(self.h[i])

    def time_at_altitude(self, h_m: float) -> float:
        return float(np.interp(h_m, self.h, self.t))


def fly_ascent(data: VehicleData, t_end: float = 110.0) -> Ascent:
    """Vertical rise, then a pitch program turning the flight path at a constant
    rate (3 degrees of freedom: speed along the path, altitude, path angle)."""
    n_eng = data["engines"]
    f_sl = n_eng * data["thrust_sl_per_engine"]
    f_vac = f_sl * data["isp_vac"] / data["isp_sl"]
    mdot = f_sl / data["isp_sl"]
    m0, area, cd = data["liftoff_mass"], data["reference_area"], data["drag_coefficient"]
    t_kick, rate = data["pitch_start_s"], math.radians(data["pitch_rate_deg_s"])

    def derived(t, h, v):
        rho, _, p = atmosphere(h)
        thrust = f_vac - (f_vac - f_sl) * p / 101325.0
        q = 0.5 * rho * v * v
        gamma = np.maximum(math.pi / 2 - rate * np.maximum(np.asarray(t) - t_kick, 0.0), math.radians(20.0))
        m = m0 - mdot * np.asarray(t)
        drag = q * area * cd
        return {"thrust": thrust, "drag": drag, "q": q, "m": m, "gamma": gamma,
                "dv": (thrust - drag) / m - G0 * np.sin(gamma)}

    def rhs(t, y):
        h, v = y
        d = derived(t, h, v)
        return [v * math.sin(float(d["gamma"])), float(d["dv"])]

    # the pitch program starts with a kink: integrate the two pieces separately
    first = solve_ivp(rhs, (0.0, t_kick), [0.0, 0.0], rtol=1e-11, atol=1e-9, dense_output=True)
    second = solve_ivp(rhs, (t_kick, t_end), first.y[:, -1], rtol=1e-11, atol=1e-9, dense_output=True)

    def state(t):
        t = np.asarray(t, dtype=float)
        return np.where(t <= t_kick, first.sol(np.minimum(t, t_kick)), second.sol(np.maximum(t, t_kick)))

    t = np.linspace(0.0, t_end, 2201)
    h, v = state(t)
    d = derived(t, h, v)
    return Ascent(t, h, v, d["gamma"], d["m"], d["thrust"], d["drag"], d["q"], state, derived)


class PitchPlane:
    """Rigid-body pitch plane with attitude/rate/accelerometer control, (39)-(46).

    States ``[p, phi, r]`` (pitch rate, attitude, lateral velocity); the wind
    ``v_w`` enters through the angle of attack (42).  With g2 = 0 the
    accelerometer drops out.  ``matrices(t)`` gives ``A`` (3×3), ``b`` (wind
    input), ``c`` and ``d`` of ``BM = c·x + d·v_w`` (46).
    """

    def __init__(self, data: VehicleData, ascent: Ascent):
        self.data, self.ascent = data, ascent

    def coefficients(self, t: float) -> dict[str, float]:
        d, a = self.data, self.ascent
        m, thrust, drag, q, v = (float(a.at(k, t)) for k in ("m", "thrust", "drag", "q", "v"))
        fs = d["swivel_fraction"] * thrust
        f0 = d["normal_force_slope"] * d["reference_area"]
        f1 = -f0 * d["cp_ahead_of_cg"]  # cp ahead of cg: the aerodynamic moment destabilizes
        return {
            "I": d["inertia_per_mass"] * m, "m": m, "F": thrust, "X": drag, "Q": q, "v": v, "Fs": fs,
            "XE": d["gimbal_to_cg"], "F0": f0, "F1": f1, "a0": d["attitude_gain"], "a1": d["rate_gain"],
            "g2": d["accelerometer_gain"], "Mb": fs * d["bm_beta_lever"], "Ma": q * f0 * d["bm_alpha_lever"],
        }

    def matrices(self, t: float):
        """Derived from (39)-(43) (Table 2's formulas follow from them with the same algebra)."""
        c = self.coefficients(t)
        m, fs, g2, q, v = c["m"], c["Fs"], c["g2"], c["Q"], c["v"]
        den = m - fs * g2  # the accelerometer loop makes beta depend on Y''
        # alpha = phi - r/v + w/v ; beta = a0 phi + a1 p + g2 (Y'' - g phi)
        # m Y'' = (F - X) phi + Fs beta + Q F0 alpha  ->  Y'' = (row_y . [p, phi, r] + wy w)
        row_y = np.array([fs * c["a1"], c["F"] - c["X"] + fs * (c["a0"] - g2 * G0) + q * c["F0"], -q * c["F0"] / v]) / den
        wy = q * c["F0"] / (v * den)
        beta_row = np.array([c["a1"], c["a0"] - g2 * G0, 0.0]) + g2 * row_y
        beta_w = g2 * wy
        alpha_row, alpha_w = np.array([0.0, 1.0, -1.0 / v]), 1.0 / v
        pdot_row = (-fs * c["XE"] * beta_row - q * c["F1"] * alpha_row) / c["I"]
        pdot_w = (-fs * c["XE"] * beta_w - q * c["F1"] * alpha_w) / c["I"]
        A = np.array([pdot_row, [1.0, 0.0, 0.0], row_y])
        b = np.array([pdot_w, 0.0, wy])
        cb = c["Mb"] * beta_row + c["Ma"] * alpha_row
        db = c["Mb"] * beta_w + c["Ma"] * alpha_w
        return A, b, cb, db


def design_wind(data: VehicleData, h_m):
    """A stand-in for the 95 % speed / 99 % shear design profile: speed rising
    at a constant shear to its peak, then falling at the same shear (m/s)."""
    peak, at = data["design_wind_peak"], 1000.0 * data["design_wind_peak_km"]
    h = np.asarray(h_m, dtype=float)
    return peak * np.clip(np.where(h <= at, h / at, 1.0 - (h - at) / at), 0.0, None)


def mean_response(data: VehicleData, ascent: Ascent, t0: float = 40.0, t1: float = 90.0, t_eval=None, rtol: float = 1e-11):
    """Vehicle states and bending moment for the design wind, zero state at ``t0``."""
    plane = PitchPlane(data, ascent)

    def rhs(t, x):
        A, b, _, _ = plane.matrices(t)
        return A @ x + b * design_wind(data, ascent.at("h", t))

    t_eval = np.linspace(t0, t1, 501) if t_eval is None else np.asarray(t_eval)
    sol = solve_ivp(rhs, (t0, t1), np.zeros(3), t_eval=t_eval, method="DOP853", rtol=rtol, atol=1e-14)
    if not sol.success:
        raise ProblemError(f"the mean-response solve failed: {sol.message}")
    bm = np.empty(sol.t.size)
    for i, t in enumerate(sol.t):
        _, _, c, d = plane.matrices(t)
        bm[i] = c @ sol.y[:, i] + d * design_wind(data, ascent.at("h", t))
    return sol.t, sol.y, bm


def _wind_in_time(model: WindModel, ascent: Ascent, t):
    """The wind filter's coefficients in flight time (equations.md §6):
    y'' + (v a1 - v'/v) y' + v² a0 y = v b1 x' + v² b0 x, v in km/s, and
    unit white noise in altitude x = w/√v for unit white noise w in time."""
    vk = float(ascent.at("v", t)) / 1000.0
    dvk = float(ascent.dvdt(t)) / 1000.0
    h = float(ascent.at("h", t)) / 1000.0
    a1 = vk * model.a1(h) - dvk / vk
    a0 = vk * vk * model.a0(h)
    # input x = w / sqrt(v): its derivative adds (v^{-1/2})' w to the b0 term
    b1 = vk * model.b1(h) / math.sqrt(vk)
    b0 = vk * vk * model.b0(h) / math.sqrt(vk) + vk * model.b1(h) * (-0.5 * dvk / vk**1.5)
    return a0, a1, b0, b1, vk


def _combined(plane: PitchPlane, model: WindModel, ascent: Ascent, t: float, dt: float = 1e-3):
    """5-state combined system [p, phi, r, s1, s2] with s1 = wind, s2 = wind' - b1 w."""
    A3, b3, c3, d3 = plane.matrices(t)
    a0, a1, b0, b1, _ = _wind_in_time(model, ascent, t)
    b1_dot = (_wind_in_time(model, ascent, t + dt)[3] - _wind_in_time(model, ascent, t - dt)[3]) / (2 * dt)
    A = np.zeros((5, 5))
    A[:3, :3] = A3
    A[:3, 3] = b3
    A[3, 4] = 1.0
    A[4, 3], A[4, 4] = -a0, -a1
    B = np.array([0.0, 0.0, 0.0, b1, b0 - b1_dot - a1 * b1])
    C = np.concatenate([c3, [d3, 0.0]])
    return A, B, C


def bending_moment_variance(data: VehicleData, ascent: Ascent, model: WindModel | None = None, t_eval=None, h_start_km: float = 2.0, rtol: float = 1e-10):
    """Lyapunov covariance of the combined system: sigma_BM(t) at ``t_eval``.

    The wind filter starts in zero state where the vehicle passes ``h_start_km``
    (the lowest usable altitude of the wind model), the vehicle at rest there.
    """
    model = model or WindModel.interim()
    plane = PitchPlane(data, ascent)
    t0 = ascent.time_at_altitude(1000.0 * h_start_km)
    t_eval = np.linspace(40.0, 90.0, 11) if t_eval is None else np.asarray(t_eval, dtype=float)

    def rhs(t, y):
        P = y.reshape(5, 5)
        A, B, _ = _combined(plane, model, ascent, t)
        return (A @ P + P @ A.T + np.outer(B, B)).ravel()

    t1 = float(t_eval[-1])
    # the wind coefficients have corners at the table altitudes: restart the solver there
    corners = [ascent.time_at_altitude(1000.0 * c) for c in model.corners]
    edges = [t0, *sorted(c for c in corners if t0 < c < t1), t1]
    y = np.zeros(25)
    P_at = np.empty((t_eval.size, 25))
    for ta, tb in zip(edges, edges[1:]):
        sol = solve_ivp(rhs, (ta, tb), y, method="DOP853", rtol=rtol, atol=1e-16, dense_output=True)
        if not sol.success:
            raise ProblemError(f"the Lyapunov solve failed between {ta:g} and {tb:g} s: {sol.message}")
        inside = (t_eval >= ta) & (t_eval <= tb)
        if inside.any():
            P_at[inside] = sol.sol(t_eval[inside]).T
        y = sol.y[:, -1]
    sigma = np.empty(t_eval.size)
    for i, t in enumerate(t_eval):
        _, _, C = _combined(plane, model, ascent, t)
        P = P_at[i].reshape(5, 5)
        sigma[i] = math.sqrt(max(C @ P @ C, 0.0))
    return t_eval, sigma, t0
