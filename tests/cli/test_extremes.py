"""Numeric extremes and option values at the command line: each ends in one
``error:`` line and exit 2, quickly (docs/reliability.md, "Options and extremes")."""

from __future__ import annotations

import time

import pytest

from tests.support import BOARDS, board_text

HO = BOARDS / "harmonic_oscillator.board"
#: Processor seconds a refusal may take.
QUICK = 10.0


def _refused(cli, *args) -> str:
    start = time.process_time()
    status, out, err = cli(*args)
    took = time.process_time() - start
    lines = err.strip().splitlines()
    assert status == 2 and len(lines) == 1 and "error:" in lines[0] and "Traceback" not in err, (status, err)
    assert took < QUICK, f"{took:.1f} s"
    return lines[0]


def _board(tmp_path, *lines: str):
    path = tmp_path / "extreme.board"
    path.write_text(board_text("title extremes", "operate 1", *lines))
    return path


def test_a_gain_product_beyond_floating_point_is_one_error(cli, tmp_path):
    # the two gains fold into one coefficient of 2e308: the element's own code computes it,
    # and the run names the element whose rate is beyond floating point
    line = _refused(cli, "run", _board(tmp_path, "R1 ref r value=-1", "A1 int x r*1e308 r*1e308"))
    assert "A1" in line and "inf" in line and "name 'inf'" not in line


def test_a_chain_of_large_gains_is_one_error(cli, tmp_path):
    line = _refused(cli, "run", _board(tmp_path, "R1 ref r value=-1", "A1 sum a r*1e200", "A2 sum b a*1e200", "A3 int x b"))
    assert "A2" in line and "inf" in line


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--diverge", "1e200"], "--diverge"),
        (["--profile", "reac", "--nonideal", "bandwidth=1e308"], "bandwidth"),
        (["--profile", "reac", "--nonideal", "leakage=1e-320"], "leakage"),
        (["--profile", "reac", "--nonideal", "absorption_tau=1e-320"], "absorption_tau"),
        (["--until", "1e308"], "--until"),
        (["--samples", "999999999999"], "--samples"),
        (["--hold", "1:1e309"], "--hold"),
        (["--rep", "1:1000000000"], "--rep"),
    ],
)
def test_run_options_beyond_their_range_are_one_error_naming_the_option(cli, args, names):
    assert names in _refused(cli, "run", HO, *args)


def test_a_csv_file_name_too_long_for_the_file_system_is_one_error(cli, tmp_path):
    line = _refused(cli, "run", HO, "--csv", str(tmp_path / ("a" * 300 + ".csv")))
    assert "--csv" in line and "too long" in line


@pytest.mark.parametrize("option", ["-o", "--output"])
def test_an_output_name_too_long_is_one_error_for_every_writer(cli, tmp_path, option):
    long = str(tmp_path / ("b" * 300))
    assert "-o" in _refused(cli, "scale", BOARDS / "harmonic_oscillator.problem", option, long + ".board")
    assert "-o" in _refused(cli, "draw", HO, "-o", long + ".svg")


def test_scale_of_a_problem_with_a_constant_function(cli, tmp_path):
    # launch_vehicle_combined.problem declares `function x(t) = 0`: the scaler samples it as a constant
    line = _refused(cli, "scale", BOARDS / "launch_vehicle_combined.problem", "-o", tmp_path / "x.board")
    assert "iteration" not in line and "launch_vehicle_combined.problem" in line


def test_scale_of_a_problem_whose_coefficients_are_beyond_floating_point(cli, tmp_path):
    problem = tmp_path / "huge.problem"
    problem.write_text("title huge\nindependent t from=0 to=1 unit=s\nvar x max=1\ninit x = 0\neq x' = 1e308*1e308*t\n")
    assert "beyond floating point" in _refused(cli, "scale", problem, "-o", tmp_path / "x.board")


def test_scale_of_a_problem_the_estimate_run_cannot_get_through_is_bounded(cli, tmp_path):
    problem = tmp_path / "fast.problem"
    problem.write_text("title fast\nindependent t from=0 to=1 unit=s\nvar x\ninit x = 0\neq x' = sin(1e308*t)\n")
    _refused(cli, "scale", problem, "-o", tmp_path / "x.board")


@pytest.mark.parametrize(
    ("command", "args", "names"),
    [
        ("scale", ["--time-scale", "5e-324"], "--time-scale"),
        ("scale", ["--time-scale", "nan"], "--time-scale"),
        ("sysfun", ["--omega", "inf"], "--omega"),
        ("sysfun", ["--omega", "1", "--time-scale", "1e300"], "--time-scale"),
        ("sysfun", ["--omega", "1", "--init", "Hr=1e308*10"], "--init Hr"),
        ("adjoint", ["--input", "x", "--output", "y", "--intensity=-inf"], "--intensity"),
        ("check", ["--tolerance", "nan"], "--tolerance"),
    ],
)
def test_options_of_the_other_commands_are_checked_where_they_are_read(cli, tmp_path, command, args, names):
    source = {
        "scale": BOARDS / "harmonic_oscillator.problem",
        "sysfun": BOARDS / "wind_shaping_filter.problem",
        "adjoint": BOARDS / "wind_filter_forward.problem",
        "check": HO,
    }[command]
    out = [] if command == "check" else ["-o", str(tmp_path / "x.board")]
    assert names in _refused(cli, command, source, *args, *out)


def test_a_non_finite_number_never_reaches_the_generated_code():
    from analogsim.compile.namespace import namespace, run
    from analogsim.errors import BoardError

    code = compile("def _nets(t, x):\n    n0 = inf*x[0]\n    return (n0,)\n", "<analogsim board>", "exec")
    with pytest.raises(BoardError) as info:
        run(code, namespace({}, None, batch=False))
    assert "inf" in info.value.message
