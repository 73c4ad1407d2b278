"""Property tests: random stable linear boards agree with the exact digital
solver, and the same board gives the same bytes every time.

Each board is patched here by rules independent of the automatic scaler
(tests/unit/scaling/test_scaler.py covers that one): every state on an integrator of
random sign, every coefficient on a direct gain, a pot before a gain-1 or
gain-10 input, or a summer in front of the integrator; forcing from the +1
or -1 reference through a pot; initial conditions as numbers or from a pot
on a reference; a random time scale; the ideal or the REAC profile.  The
problem file states the equations the board implements (pot settings taken
at their dial's four digits), and ``check_board`` compares the two.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import expm

from analogsim.verify.compare import check_board
from analogsim.netlist import load_board

from tests.support import ROOT

BOARDS = 200
TOLERANCE_PCT = 0.1


def _fmt(v: float) -> str:
    return repr(float(v))


@functools.lru_cache(maxsize=None)
def random_board(seed: int) -> tuple[str, str]:
    """(board text, problem text) of a random stable linear system x' = A x + b."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    profile = "reac" if rng.random() < 0.25 else "ideal"
    m = rng.uniform(-1.0, 1.0, (n, n))
    s = rng.uniform(-1.5, 1.5, (n, n))
    a = -(m @ m.T + rng.uniform(0.2, 0.6) * np.eye(n)) + (s - s.T) / 2
    b = np.where(rng.random(n) < 0.5, rng.uniform(-0.5, 0.5, n), 0.0)
    x0 = rng.uniform(-1.0, 1.0, n)
    t_end = float(rng.choice([3.0, 5.0, 8.0]))
    beta = float(rng.choice([0.5, 1.0, 2.0]))  # problem seconds per machine second

    # scales: one machine unit stands for s_i, a little above the largest |x_i| (closed form)
    big = np.block([[a, b[:, None]], [np.zeros((1, n + 1))]])
    step, z, xs = expm(big * t_end / 400), np.append(x0, 1.0), []
    for _ in range(401):
        xs.append(z[:n])
        z = step @ z
    xs = np.array(xs)
    scale = np.array([2.0 ** np.ceil(np.log2(1.05 * max(np.max(np.abs(xs[:, i])), 0.05))) for i in range(n)])
    sigma = rng.choice([-1.0, 1.0], n)  # sign of each integrator's output: sigma_i X_i
    while profile == "reac" and np.max(np.abs(beta * a * scale[None, :] / scale[:, None])) > 9.9:
        beta /= 2  # the REAC's largest coefficient is one pot on a gain-10 input

    lines = [f"# random stable linear board, seed {seed}", f"title random linear system {seed}", f"profile {profile}",
             f"operate {_fmt(t_end / beta)}", f"time s per_second={_fmt(beta)} start=0", "problem p.problem", ""]
    count = {"A": 0, "P": 0, "R": 0}
    refs: dict[float, str] = {}
    inverted: dict[int, str] = {}

    def name(letter: str) -> str:
        count[letter] += 1
        return f"{letter}{count[letter]}"

    def ref(sign: float) -> str:
        if sign not in refs:
            refs[sign] = f"ref{'p' if sign > 0 else 'm'}"
            lines.append(f"{name('R')} ref {refs[sign]} value={'1' if sign > 0 else '-1'}")
        return refs[sign]

    def state_net(j: int, sign: float) -> str:
        """The net carrying sign * X_j."""
        if sign * sigma[j] > 0:
            return f"s{j}"
        if j not in inverted:
            inverted[j] = f"i{j}"
            lines.append(f"{name('A')} inv i{j} s{j}")
        return inverted[j]

    effective = np.zeros((n, n))  # the coefficients the board implements (pots at four digits)
    forcing = np.zeros(n)

    def term(net_of_sign, coef: float) -> tuple[str, float]:
        """An input carrying ``coef`` times a signal of value sign*(signal), and the coefficient it makes.
        ``net_of_sign(sign)`` gives the net of the signal with that sign."""
        w = abs(coef)
        net = net_of_sign(1.0 if coef > 0 else -1.0)
        way = rng.choice(["gain", "pot"]) if profile == "ideal" else "pot"
        if (way == "gain" and w > 1e-3) or w > 10.0:  # (coefficients above 10 only on the ideal profile)
            return f"{net}*{_fmt(w)}", w * np.sign(coef)
        gain = 1.0 if w <= 1.0 else 10.0
        k = float(round(w / gain, 4))
        pot = f"q{count['P'] + 1}"
        lines.append(f"{name('P')} pot {pot} {net} k={k!r}")
        return (pot if gain == 1.0 else f"{pot}*10"), k * gain * np.sign(coef)

    for i in range(n):
        c = beta * a[i] * scale / scale[i]  # dX_i/dtau = sum_j c_ij X_j + d_i
        d = beta * b[i] / scale[i]
        # d(sigma_i X_i)/dtau = -(sum of the integrator's inputs): each input carries -sigma_i * (term)
        # a summer in front (its output is the rate, so only where the rate stays in range)
        # inverts once more; its output enters the integrator on gain 1 or 10
        rate = float(np.sum(np.abs(c)) + abs(d))
        via_summer = rng.random() < 0.4 and rate <= 9.5
        g_int = 1.0 if rate <= 0.95 else 10.0
        flip, per = (-1.0, g_int) if via_summer else (1.0, 1.0)
        inputs = []
        for j in range(n):
            if c[j] == 0:
                continue
            text, made = term(lambda sg, j=j: state_net(j, sg), flip * -sigma[i] * c[j] / per)
            inputs.append(text)
            effective[i, j] = flip * -sigma[i] * made * per  # the c_ij it implements
        if d != 0:
            text, made = term(ref, flip * -sigma[i] * d / per)
            inputs.append(text)
            forcing[i] = flip * -sigma[i] * made * per
        ic = sigma[i] * x0[i] / scale[i]
        if rng.random() < 0.3 and abs(ic) > 1e-3:
            k = float(round(abs(ic), 4))
            ic_net = f"q{count['P'] + 1}"
            lines.append(f"{name('P')} pot {ic_net} {ref(1.0 if ic > 0 else -1.0)} k={k!r}")
            ic_text, x0[i] = ic_net, sigma[i] * np.sign(ic) * k * scale[i]
        else:
            ic_text = _fmt(ic)
        if via_summer:
            summer = f"u{i}"
            lines.append(f"{name('A')} sum {summer} {' '.join(inputs)}")
            inputs = [summer if per == 1.0 else f"{summer}*10"]
        lines.append(f"{name('A')} int s{i} {' '.join(inputs)} ic={ic_text}")
    for i in range(n):
        lines.append(f"channel x{i} s{i} scale={_fmt(sigma[i] * scale[i])} unit=m var=x{i}")

    # the equations the board implements, back in problem units
    a_eff = effective * scale[:, None] / scale[None, :] / beta
    b_eff = forcing * scale / beta
    problem = [f"independent t unit=s from=0 to={_fmt(t_end)}"]
    for i in range(n):
        problem += [f"var x{i} unit=m", f"init x{i} = {_fmt(x0[i])}"]
    for i in range(n):
        terms = [f"({_fmt(a_eff[i, j])})*x{j}" for j in range(n) if a_eff[i, j] != 0] + [f"({_fmt(b_eff[i])})"]
        problem.append(f"eq x{i}' = {' + '.join(terms)}")
    return "\n".join(lines) + "\n", "\n".join(problem) + "\n"


def _write(folder, seed):
    board, problem = random_board(seed)
    (folder / "p.problem").write_text(problem)
    path = folder / "b.board"
    path.write_text(board)
    return path


def _limits_only(name: str):
    from dataclasses import fields, replace

    from analogsim.machine.profiles import get_profile

    profile = get_profile(name)
    if "nonideal" in {f.name for f in fields(profile)}:
        profile = replace(profile, nonideal=None)
    return profile


def test_random_stable_linear_boards_agree_with_the_exact_solver(tmp_path):
    worst, failed, profiles = 0.0, [], set()
    for seed in range(BOARDS):
        folder = tmp_path / str(seed)
        folder.mkdir()
        board = load_board(_write(folder, seed))
        assert not [d for d in board.lint() if d.severity == "error"], board.write()
        # the REAC's limits (gains 1 and 10, four-digit dials, clipping) with ideal elements:
        # its imperfections are not in the equations (docs/machine-profiles.md)
        profile = _limits_only(board.profile)
        # rtol 1e-8: the solver's share of the error stays below 1e-6 of full scale
        report = check_board(board, profile=profile, tolerance_pct=TOLERANCE_PCT, samples=401, rtol=1e-8)
        profiles.add(report.profile)
        worst = max(worst, report.worst_pct_fs)
        if not report.passed or report.overloads:
            failed.append(f"seed {seed}:\n{board.write()}\n{report.to_text()}")
    assert not failed, f"{len(failed)} of {BOARDS} boards off:\n\n" + "\n\n".join(failed[:3])
    assert profiles == {"ideal", "reac"}
    assert worst < TOLERANCE_PCT


def test_generated_boards_use_every_way_of_patching():
    texts = [random_board(seed)[0] for seed in range(BOARDS)]
    every = "\n".join(texts)
    for what in (" sum ", " inv ", " pot ", "*10", " ref ", "ic=q", "profile reac", "per_second=0.5", "per_second=2.0"):
        assert what in every, what
    assert any("*" in w and not w.endswith("*10") for t in texts for w in t.split() if not w.startswith("#"))


def test_the_same_board_gives_byte_identical_csv(tmp_path):
    path = _write(tmp_path, 12345)
    board = load_board(path)
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    board.run(samples=301).to_csv(first)
    load_board(path).run(samples=301).to_csv(second)
    assert first.read_bytes() == second.read_bytes()
    # and from the command line, in fresh processes with different hash seeds
    for hash_seed in ("0", "4242"):
        out = tmp_path / f"cli{hash_seed}.csv"
        env = {**os.environ, "PYTHONHASHSEED": hash_seed, "PYTHONPATH": str(ROOT)}
        done = subprocess.run(
            [sys.executable, "-m", "analogsim.cli", "run", str(path), "--samples", "301", "--csv", str(out)],
            capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120,
        )
        assert done.returncode == 0, done.stderr
        assert out.read_bytes() == first.read_bytes()


def test_the_reference_is_the_closed_form():
    # the exact solver against the matrix exponential on a few of the generated problems
    from analogsim.problem import parse_problem, solve_exact

    for seed in (0, 1, 2, 3):
        _, text = random_board(seed)
        problem = parse_problem(text)
        n = len(problem.variables)
        a = np.zeros((n, n))
        b = np.zeros(n)
        for i in range(n):
            rhs = problem.equations[f"x{i}"]
            env = {f"x{j}": 0.0 for j in range(n)}
            b[i] = rhs.evaluate(env)
            for j in range(n):
                a[i, j] = rhs.evaluate({**env, f"x{j}": 1.0}) - b[i]
        x0 = np.array([problem.variables[f"x{i}"].initial[0] for i in range(n)])
        t = problem.independent.stop
        big = np.block([[a, b[:, None]], [np.zeros((1, n + 1))]])
        closed = (expm(big * t) @ np.append(x0, 1.0))[:n]
        exact = solve_exact(problem, t_eval=[t])
        got = np.array([exact.traces[f"x{i}"][-1] for i in range(n)])
        np.testing.assert_allclose(got, closed, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("seed", [3, 77])
def test_random_boards_write_back_unchanged(seed):
    from analogsim import loads

    text, _ = random_board(seed)
    board = loads(text)
    assert loads(board.write()) == board
