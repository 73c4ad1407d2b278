"""``reproduce reac-column``: what Table 1's *computer* column -- the report's own
REAC -- says about how carefully its pots were set.

Table 1's calculated column is no evidence for the emulator: the interim
coefficients are recovered from it, so the frozen boards give it back by
construction.  The computer column is the one independent measurement, and
the report explains its errors: "at least part of the error can be attributed
to inaccuracies in the simulation.  Discrepancies were reduced considerably
for the ω = 0.01 case by increased care in setting coefficients and
potentiometers."

For each frequency's set-up, ``members`` REACs are set up by hand
(:mod:`analogsim.record.hand_set`: every dial and breakpoint set with an error
``sigma``, component tolerances, the ``reac`` profile's clipping and static
imperfections), and each is frozen at every altitude of Table 1 that has a
computer value and run to rest, all members of an altitude in one batch.  The
setting error is fitted to the computer column by maximum likelihood
(:mod:`analogsim.record.column_fit`), separately for the ω = 0.1 and the
ω = 0.01 set-ups; the rows then give, at the fitted ``sigma`` of their set-up
(or at ``--sigma``), the emulated mean and spread of ``Hr`` and ``Hi`` and the
REAC value's standardized distance ``z`` from that distribution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import AnalogsimError
from . import Reproduction
from .column_fit import LEVEL, fit_sigma, log_likelihood, mahalanobis, printed_variance
from .hand_set import MAX_TIME, HandSet, Tolerances, settle
from .sysfun_boards import BOARD_FILES, HM, channel_scale, load_sysfun_board
from .table1 import read_table1

NAME = "reac-column"
TITLE = ("Table 1's computer column: the report's REAC beside hand-set emulated REACs, the setting error "
         "fitted per set-up")

#: The setting errors (dial units) at which the likelihood of a column is worked out.
SIGMA_GRID = tuple(5e-4 * 2.0**k for k in range(7))
#: Hand-set machines per set-up, and the seed of their draws.
MEMBERS = 200
SEED = 1
#: The error of reading the REAC's recorder, as a fraction of full scale (the RAND memo's
#: bound on the error of one operation, 0.1 %), independent from reading to reading.
READING_ERROR = 1e-3
#: The setting error at which the two set-ups' sensitivities are compared (a grid value).
SENSITIVITY_SIGMA = 1e-3
#: The readings of one entry, in the order of the likelihood's vectors.
CHANNELS = ("Hr", "Hi")


@dataclass(frozen=True)
class Entry:
    """One Table 1 entry with a computer value: the REAC's reading and its uncertainty."""

    altitude_km: float
    omega: float
    computer: complex
    reading: tuple[float, float]  # variances of the REAC's Hr, Hi: its reading error and the printed digits
    usable: bool  # the interim model has the report's coefficients here (in the fit)

    @property
    def observed(self) -> tuple[float, float]:
        return (self.computer.real, self.computer.imag)


def column_entries() -> dict[float, list[Entry]]:
    """Per frequency, the Table 1 entries that have a computer value, by altitude."""
    out: dict[float, list[Entry]] = {omega: [] for omega in BOARD_FILES}
    read = (READING_ERROR * HM) ** 2
    for r in sorted(read_table1(), key=lambda r: r["altitude_km"]):
        if r["computer_re"] is None or r["computer_im"] is None:
            continue
        text = r["printed"]
        reading = (read + printed_variance(text["computer_re"]), read + printed_variance(text["computer_im"]))
        out[r["omega"]].append(Entry(r["altitude_km"], r["omega"], complex(r["computer_re"], r["computer_im"]),
                                     reading, r["usable"]))
    return out


def _check_options(profile, members, sigma, seed, grid) -> None:
    name = getattr(profile, "name", profile)
    if name not in ("ideal", "reac"):
        raise AnalogsimError(f"reproduce {NAME} sets up the REAC itself (the reac profile and its tolerances); "
                             f"--profile {name} does not apply")
    if isinstance(members, bool) or not isinstance(members, (int, np.integer)) or not 2 <= members <= 5000:
        raise AnalogsimError(f"--members {members!r}: expected a whole number from 2 to 5000")
    if sigma is not None and not (isinstance(sigma, (int, float)) and np.isfinite(sigma) and 0.0 <= sigma <= 0.5):
        raise AnalogsimError(f"--sigma {sigma!r}: expected a setting error from 0 to 0.5 dial units")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise AnalogsimError(f"--seed {seed!r}: expected a whole number, 0 or more")
    if any(not (np.isfinite(g) and g > 0) for g in grid):
        raise AnalogsimError("the grid of setting errors must hold positive numbers")
    if sigma is None and not grid:
        raise AnalogsimError(f"reproduce {NAME}: without a grid to fit the setting error on, give --sigma")


def _runs(machines: HandSet, entries: list[Entry], sigmas) -> dict[float, object]:
    """Every machine at each setting error of ``sigmas``, frozen at each entry's altitude."""
    h_scale = channel_scale(machines.original, "h")
    out = {}
    for e in entries:
        freeze = {"h": e.altitude_km / h_scale}
        out[e.altitude_km] = settle(machines.board, machines.profile, freeze, machines.sweep(sigmas, freeze), MAX_TIME)
    return out


def _samples(run, part: slice, ok=None) -> np.ndarray:
    ok = run.settled[part] if ok is None else ok
    return np.column_stack([run.readings[ch][part][ok] for ch in CHANNELS])


def _likelihoods(runs, fitted: list[Entry], k: int, count: int) -> dict[str, list]:
    """At each of ``count`` setting errors (``k`` machines each): the log-likelihood of the
    fitted entries' computer values as one column (``joint``: a machine counts where it
    settled at all of them) and as entries set up anew each (``separate``: the sum over
    the entries of each one's own), and the machines that settled at all of them."""
    observed = np.array([v for e in fitted for v in e.observed])
    reading = np.array([v for e in fitted for v in e.reading])
    out = {"joint": [], "separate": [], "machines": []}
    for i in range(count):
        part = slice(i * k, (i + 1) * k)
        ok = np.all([runs[e.altitude_km].settled[part] for e in fitted], axis=0)
        joint = np.column_stack([_samples(runs[e.altitude_km], part, ok) for e in fitted])
        out["machines"].append(int(np.count_nonzero(ok)))
        out["joint"].append(log_likelihood(joint, observed, reading) if joint.shape[0] > observed.size else np.nan)
        out["separate"].append(float(sum(log_likelihood(_samples(runs[e.altitude_km], part), e.observed, e.reading)
                                         for e in fitted)))
    return out


def _spread(runs, fitted: list[Entry], k: int, i: int) -> float | None:
    """The RMS spread of Hr and Hi over the fitted entries at grid point ``i``, in % of Hm."""
    part = slice(i * k, (i + 1) * k)
    spreads = [float(np.std(s)) for e in fitted for s in _samples(runs[e.altitude_km], part).T]
    return float(np.sqrt(np.mean(np.square(spreads)))) / HM * 100.0 if spreads else None


def _finite(values) -> list:
    return [float(v) if np.isfinite(v) else None for v in values]


def _fit(runs, fitted: list[Entry], grid, members: int) -> dict:
    """The fit of one set-up: the joint estimate and interval (``sigma``, ``low``, ``high``),
    the one for altitudes set up anew each, and the log-likelihoods on the grid."""
    if not grid:
        return {"sigma": None, "low": None, "high": None, "level": LEVEL, "note": "not fitted (no grid)"}
    lik = _likelihoods(runs, fitted, members, len(grid))
    fit = fit_sigma(grid, lik["joint"])
    separate = fit_sigma(grid, lik["separate"])
    at = list(grid).index(SENSITIVITY_SIGMA) if SENSITIVITY_SIGMA in grid else None
    fit.update({
        "set_up_anew_each_altitude": {k: separate[k] for k in ("sigma", "low", "high", "at_edge")},
        "grid": list(grid),
        "log_likelihood_grid": _finite(lik["joint"]),
        "log_likelihood_grid_anew": _finite(lik["separate"]),
        "machines_settled": lik["machines"],
        "entries_km": [e.altitude_km for e in fitted],
        "spread_pct_hm": None if at is None else _spread(runs, fitted, members, at),
    })
    return fit


def _row(e: Entry, run, sigma: float, part: slice) -> dict:
    samples = _samples(run, part)
    hr, hi = samples[:, 0], samples[:, 1]
    some = samples.shape[0] > 0
    notes = []
    if not e.usable:
        notes.append("not in the fit: the interim model's coefficients here are interpolated, not the report's")
    saturated = int(run.saturated[part].sum())
    if saturated:
        notes.append(f"{saturated} members came to rest with an amplifier at the clip (no reading)")
    return {
        "altitude_km": e.altitude_km,
        "omega": e.omega,
        "computer_re": e.computer.real,
        "computer_im": e.computer.imag,
        "mean_re": float(hr.mean()) if some else None,
        "mean_im": float(hi.mean()) if some else None,
        "std_re": float(hr.std()) if some else None,
        "std_im": float(hi.std()) if some else None,
        "z": mahalanobis(samples, e.observed, e.reading),
        "sigma": sigma,
        "members": int(part.stop - part.start),
        "settled": int(samples.shape[0]),
        "saturated": saturated,
        "diverged": int(run.diverged[part].sum()),
        "overloaded": int(run.overloaded[part].sum()),
        "in_fit": e.usable,
        "note": "; ".join(notes),
    }


def _set_up(omega: float, entries: list[Entry], machines: HandSet, sigma, grid, members: int) -> tuple[list[dict], dict]:
    """One set-up: the fit over the grid and the rows at the fitted (or the given)
    setting error.  With ``sigma`` given, its members run in the same batches as the grid's."""
    fitted = [e for e in entries if e.usable]
    extra = [] if sigma is None else [float(sigma)]
    runs = _runs(machines, fitted, [*grid, *extra]) if grid or extra else {}
    fit = _fit(runs, fitted, grid, members)
    row_sigma = float(sigma) if sigma is not None else fit["sigma"]
    if row_sigma is None:
        raise AnalogsimError(f"omega = {omega:g}: too few machines settled to fit the setting error; give --sigma "
                             "or more --members")
    again = entries if sigma is None else [e for e in entries if e.altitude_km not in runs]
    runs.update(_runs(machines, again, [row_sigma]))
    rows = []
    for e in entries:
        offset = len(grid) * members if e not in again else 0
        rows.append(_row(e, runs[e.altitude_km], row_sigma, slice(offset, offset + members)))
    return rows, fit


def reproduce(plot_dir=None, profile: str = "ideal", seed: int = SEED, members: int = MEMBERS, sigma: float | None = None,
              tolerances: bool = True, grid=SIGMA_GRID) -> Reproduction:
    grid = tuple(float(g) for g in grid)
    _check_options(profile, members, sigma, seed, grid)
    tol = Tolerances() if tolerances else None
    streams = np.random.SeedSequence(int(seed)).spawn(len(BOARD_FILES))
    rows, fits = [], {}
    for (omega, entries), stream in zip(column_entries().items(), streams):
        machines = HandSet(load_sysfun_board(omega), members, np.random.default_rng(stream), tol)
        these, fit = _set_up(omega, entries, machines, sigma, grid, int(members))
        rows += these
        fits[str(omega)] = fit
    verdict = verdict_of(fits)
    notes = _notes(tol, members, seed, sigma, grid) + [verdict]
    return Reproduction(NAME, TITLE, rows, notes, extra={"sigma_fit": fits, "verdict": verdict})


def _interval(fit: dict) -> str:
    low = "below the grid" if fit["low"] is None else f"{fit['low']:.2g}"
    high = "beyond the grid" if fit["high"] is None else f"{fit['high']:.2g}"
    return f"{fit['sigma']:.2g} ({fit['level'] * 100:g} % interval {low} to {high})"


def _apart(lo: dict, hi: dict) -> bool:
    """The interval of ``lo`` lies wholly below that of ``hi``."""
    return lo["high"] is not None and hi["low"] is not None and lo["high"] < hi["low"]


def verdict_of(fits: dict) -> str:
    """The fit, in plain words, against the report's sentence on more care at ω = 0.01."""
    hi, lo = fits.get("0.1"), fits.get("0.01")
    if hi is None or lo is None or hi.get("sigma") is None or lo.get("sigma") is None:
        return "the setting error was not fitted for both set-ups"
    ratio = hi["sigma"] / lo["sigma"]
    if _apart(lo, hi):
        what = (f"the ω = 0.01 column was set with more care: its setting error is {ratio:.2g} times smaller and the "
                "two intervals do not overlap -- the REAC's own column bears the report's sentence out")
    elif _apart(hi, lo):
        what = "the ω = 0.01 column needs a larger setting error than the ω = 0.1 one: the report's sentence is not borne out"
    else:
        what = (f"the two intervals overlap (the ω = 0.1 estimate is {ratio:.2g} times the ω = 0.01 one): the column does "
                "not show that the ω = 0.01 set-up was set with more care")
    anew = [f.get("set_up_anew_each_altitude") for f in (hi, lo)]
    if all(a and a["sigma"] for a in anew):
        same = _apart(anew[1], anew[0]) == _apart(lo, hi)
        what += (f"; with every altitude set up anew the estimates are {anew[0]['sigma']:.2g} and {anew[1]['sigma']:.2g}"
                 + (", the same conclusion" if same else ", which does not separate them in the same way"))
    if hi.get("spread_pct_hm") and lo.get("spread_pct_hm"):
        what += (f"; at one setting error ({SENSITIVITY_SIGMA:g}) the ω = 0.1 readings spread "
                 f"{hi['spread_pct_hm'] / lo['spread_pct_hm']:.2g} times as far as the ω = 0.01 ones "
                 f"({hi['spread_pct_hm']:.2g} % against {lo['spread_pct_hm']:.2g} % of Hm), so part of the smaller "
                 "discrepancies at ω = 0.01 is the set-up, not the care")
    return (f"setting error fitted to the REAC's column: ω = 0.1 {_interval(hi)}, ω = 0.01 {_interval(lo)} dial units; "
            + what)


def _notes(tol, members, seed, sigma, grid) -> list[str]:
    fit = (f"fit: maximum likelihood of each frequency's computer column (its usable altitudes together, one machine "
           f"at all of them) under the normal distribution of the members' readings, on a grid of sigma from "
           f"{grid[0]:g} to {grid[-1]:g} (the same machines at each); interval: likelihood ratio, {LEVEL * 100:g} %"
           if grid else "fit: none (no grid)")
    return [
        f"{members} REACs set up by hand per frequency (seed {seed}); each is frozen at every Table 1 altitude with a "
        "computer value and run until every integrator's rate is below 1e-9 machine units per second, all members of "
        "an altitude in one batch",
        "setting error sigma (dial units, the dial reading 0 to 1): each pot's dial and each function-generator "
        "breakpoint set to round(k + sigma z) at the dial's resolution, z standard normal",
        ("tolerances: " + tol.describe() + "; the reac profile's clipping, finite gain, capacitor leakage and drift")
        if tol is not None else "tolerances off: the ideal machine, exact dials; only the setting error sigma",
        f"the REAC's readings: printed digits (uniform within half a unit) and a reading error of "
        f"{READING_ERROR * 100:g} % of full scale",
        fit,
        "z: the REAC value's standardized (Mahalanobis) distance from the members' distribution of (Hr, Hi), its "
        "reading uncertainty included",
        "rows: the members at " + (f"sigma = {sigma:g}" if sigma is not None else "the fitted sigma of their set-up"),
    ]
