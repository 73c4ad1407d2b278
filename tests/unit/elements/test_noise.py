"""The noise generator: intensity, spectrum, record, segment boundaries, and its checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from scipy.stats import chi2

import analogsim
from analogsim.elements.noise import BLOCK, NoiseSource
from analogsim.errors import DiagnosticsError, ParseError

from tests.support import board_text


def _board(*lines: str, operate: float = 2.0):
    return analogsim.loads(board_text("title noise", f"operate {operate:g}", *lines))


def test_samples_have_the_variance_q_over_dt():
    source = NoiseSource(q=0.02, dt=0.5, seed=7)
    z = source.samples(np.arange(200_000))[0]
    n = z.size
    lo, hi = (n - 1) * z.var(ddof=1) / chi2.ppf([0.9995, 0.0005], n - 1)
    assert lo <= 0.02 / 0.5 <= hi
    assert abs(z.mean()) < 5 * np.sqrt(0.04 / n)


def test_spectrum_is_q_sinc4_below_the_sample_rate():
    q, dt, sub = 0.01, 1.0, 8
    source = NoiseSource(q, dt, seed=3)
    t = np.arange(2**18) * (dt / sub)
    f, psd = signal.welch(source(t), fs=sub / dt, nperseg=1024)  # one-sided, per Hz
    omega = 2 * np.pi * f
    expected = q * np.sinc(omega * dt / (2 * np.pi)) ** 4  # numpy's sinc is sin(pi x)/(pi x)
    for lo, hi in ((0.05, 0.6), (0.6, 1.4), (1.4, 2.6)):  # rad/s; sinc^4 falls to 0.29 at 2.6/dt
        band = (omega > lo) & (omega < hi)
        assert np.mean(psd[band] / 2.0 / expected[band]) == pytest.approx(1.0, abs=0.05), (lo, hi)
    # half power near 2/dt, as the element's documentation says
    k = int(np.argmin(np.abs(omega - 2.0 / dt)))
    assert expected[k] / q == pytest.approx(0.5, abs=0.01)


def test_the_record_is_reproducible_continuous_and_member_zero_is_the_single_record():
    a, b, c = NoiseSource(1.0, 0.1, 5), NoiseSource(1.0, 0.1, 5), NoiseSource(1.0, 0.1, 6)
    t = np.linspace(0, 300, 7001)  # crosses several blocks of samples
    assert np.array_equal(a(t), b(t))
    assert not np.allclose(a(t), c(t))
    assert [a.value(x) for x in t[::97]] == pytest.approx(a(t[::97]), rel=0, abs=1e-15)
    edge = BLOCK * 0.1
    assert a.value(edge - 1e-9) == pytest.approx(a.value(edge + 1e-9), abs=1e-6)  # no jump at a block boundary
    assert a.value(0.25) == pytest.approx(0.5 * (a.value(0.2) + a.value(0.3)), abs=1e-12)  # straight lines
    ens = a.for_members(40)
    assert ens(0.25).shape == (40,)
    assert ens(0.25)[0] == pytest.approx(a.value(0.25), abs=1e-15)
    assert ens(t[:5, None]).shape == (5, 40)
    assert len(set(np.round(ens(3.0), 12))) == 40


def test_knots_are_the_sample_instants_strictly_inside():
    source = NoiseSource(1.0, 0.25, 0)
    assert source.knots(0.0, 1.0) == pytest.approx([0.25, 0.5, 0.75])
    assert source.knots(0.3, 0.8) == pytest.approx([0.5, 0.75])


def test_an_integrated_record_is_the_trapezoid_sum_of_its_samples():
    # ∫ of straight lines between samples is exactly the trapezoid rule: the run
    # must be split at every sample instant to reproduce it to the solver's tolerance
    board = _board("N1 noise x q=0.0004 dt=0.02 seed=11", "A1 int -y x ic=0", "channel y -y scale=-1")
    result = board.run(until=2.0)
    z = NoiseSource(0.0004, 0.02, 11).samples(np.arange(101))[0]
    assert result.final["y"] == pytest.approx(-0.02 * (z.sum() - 0.5 * (z[0] + z[-1])), abs=1e-11)
    assert not result.overloads


def test_noise_settings_are_checked():
    def messages(line):
        return [str(d) for d in _board(line, "A1 int y x ic=0", "channel y y").lint()]

    assert any("q=-1; expected a positive intensity" in m and ":3:1:" in m for m in messages("N1 noise x q=-1 dt=0.1"))
    assert any("dt=0; expected a positive sample spacing" in m for m in messages("N1 noise x q=1 dt=0"))
    assert any("seed=1.5; expected a whole number" in m for m in messages("N1 noise x q=1 dt=0.1 seed=1.5"))
    assert any("seed=-2; expected a whole number" in m for m in messages("N1 noise x q=1 dt=0.1 seed=-2"))
    assert any("samples of 3.16 machine units rms" in m and "warning" in m for m in messages("N1 noise x q=1 dt=0.1"))
    big = _board("N1 noise x q=1e-9 dt=1e-6", "A1 int y x ic=0", "channel y y", operate=10)
    assert any("gives 1e+07 samples over the operate time; at most 1000000" in str(d) for d in big.lint())
    with pytest.raises(DiagnosticsError, match="q=-1; expected a positive intensity"):
        _board("N1 noise x q=-1 dt=0.1", "A1 int y x ic=0", "channel y y").run()


def test_two_generators_with_one_seed_draw_a_warning():
    board = _board("N1 noise x q=1e-3 dt=0.1 seed=4", "N2 noise w q=1e-3 dt=0.1 seed=4", "A1 int y x w ic=0", "channel y y")
    found = [str(d) for d in board.lint()]
    assert any("N2 has the same seed (4) as N1" in m for m in found)


def test_a_noise_generator_takes_no_inputs():
    with pytest.raises(ParseError, match=r"N1 \(noise\) has 1 input, expected 0"):
        _board("R1 ref r", "N1 noise x r q=1 dt=0.1")
