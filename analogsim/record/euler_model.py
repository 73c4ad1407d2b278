"""The Euler equation of the report's § IV.5, ``Y' + Y/(a + t) = X``, in closed form.

Its system function (24) is known exactly, so the emulated system-function
board (``reproduce euler``) is judged against it, and a digital solution of
(26) started off it shows how slowly a wrong start decays.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..analysis.segments import DEFAULT_ATOL
from ..analysis.sysfun import check_omega
from ..errors import ProblemError, RunError

__all__ = ["euler_system_function", "solve_euler_system_function"]


def _check_euler(omega, t, a) -> tuple[np.ndarray, np.ndarray]:
    omega_arr = np.asarray(omega, dtype=float)
    t_arr = np.asarray(t, dtype=float)
    if np.any(omega_arr == 0):
        raise ProblemError("the Euler system function (24) has a double pole at omega = 0")
    if np.any(a + t_arr <= 0):
        raise ProblemError(f"the Euler equation needs a + t > 0 (a = {a:g})")
    return omega_arr, t_arr


def euler_system_function(omega, t, a: float = 1.0):
    """System function (24) of ``Y' + Y/(a + t) = X``.

    ``H(jω, t) = 1/(jω) - 1/((a + t)(jω)²) = 1/((a + t)ω²) - j/ω``.

    Parameters
    ----------
    omega : float or array_like
        Frequency (rad per unit t), nonzero.
    t : float or array_like
        Time, with ``a + t > 0``; broadcast against ``omega``.
    a : float
        The equation's constant (the report's Figure 19 uses ``a = 1``).

    Returns
    -------
    complex or numpy.ndarray of complex
    """
    omega_arr, t_arr = _check_euler(omega, t, a)
    value = 1.0 / ((a + t_arr) * omega_arr**2) - 1j / omega_arr
    return complex(value) if np.ndim(value) == 0 else value


def solve_euler_system_function(
    omega: float,
    t0: float,
    t1: float,
    a: float = 1.0,
    H0: complex | None = None,
    t_eval=None,
    rtol: float = 1e-11,
) -> tuple[np.ndarray, np.ndarray]:
    """Digitally solve (26) for the Euler equation: ``H' + (jω + 1/(a + t)) H = 1``.

    In real form ``Hr' = 1 - Hr/(a+t) + ω Hi``, ``Hi' = -ω Hr - Hi/(a+t)``.

    Parameters
    ----------
    omega : float
        Frequency, nonzero.
    t0, t1 : float
        Span, ``t1 > t0`` and ``a + t0 > 0``.
    a : float
        The equation's constant.
    H0 : complex, optional
        ``H(t0)``; default the closed form (24), on which the solution stays.
        Started elsewhere, the error decays only like ``1/(a + t)``.
    t_eval : array_like, optional
        Sample times (default 201 even points).
    rtol : float
        Relative tolerance.

    Returns
    -------
    t, H : numpy.ndarray
        Sample times and complex ``H``.
    """
    omega = check_omega(omega)
    _check_euler(omega, t0, a)
    if not t1 > t0:
        raise ProblemError(f"need t1 > t0, got {t0:g}, {t1:g}")
    start = euler_system_function(omega, t0, a) if H0 is None else complex(H0)
    grid = np.linspace(t0, t1, 201) if t_eval is None else np.asarray(t_eval, dtype=float)

    def rhs(t, y):
        decay = 1.0 / (a + t)
        return [1.0 - decay * y[0] + omega * y[1], -omega * y[0] - decay * y[1]]

    sol = solve_ivp(
        rhs, (t0, t1), [start.real, start.imag], method="DOP853",
        t_eval=grid, rtol=rtol, atol=DEFAULT_ATOL,
    )
    if not sol.success:
        raise RunError(f"Euler system-function run failed: {sol.message}")
    return sol.t, sol.y[0] + 1j * sol.y[1]
