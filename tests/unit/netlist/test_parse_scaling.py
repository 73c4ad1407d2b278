"""Reading a board is linear in its statements: the checks that a name is not given twice
look it up, they do not scan the board (4,990 statements took 4.4 s when they did)."""

from __future__ import annotations

import sys

from analogsim.netlist import parse_board


def _board(n: int) -> str:
    lines = ["R1 ref one value=1", "table t", "0 0", "1 1", "end"]
    lines += [f"param k{i} = 0.5" for i in range(n // 4)]
    lines += [f"channel c{i} n{i + 2}" for i in range(n // 4)]
    lines += [f"A{i} inv n{i} {'one' if i == 2 else f'n{i - 1}'}" for i in range(2, n)]
    return "\n".join(lines) + "\n"


def _events(text: str) -> int:
    """Python-level calls (generator steps included) made while reading ``text``: a measure of
    the work that does not depend on the computer's speed."""
    count = 0

    def profile(frame, event, arg):
        nonlocal count
        if event == "call":
            count += 1

    sys.setprofile(profile)
    try:
        parse_board(text)
    finally:
        sys.setprofile(None)
    return count


def test_reading_four_times_the_statements_is_four_times_the_work():
    small, large = _events(_board(300)), _events(_board(1200))
    assert large < 4.6 * small  # four times the statements: four times the work (quadratic: sixteen)
