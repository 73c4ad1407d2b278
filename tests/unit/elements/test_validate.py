"""Each kind's own findings on its settings (its rule's ``validate`` hook), word
for word, and the same findings as the check reports them."""

from __future__ import annotations

import pytest

import analogsim
from analogsim.check import SettingResolver, check_board, resolve_params
from analogsim.elements import ELEMENTS
from analogsim.errors import AnalogsimError
from analogsim.machine.effects import NonIdeal
from analogsim.machine.profiles import IDEAL, REAC

from tests.support import board_text


def findings(line, designator, profile=REAC, *context):
    board = analogsim.loads(board_text("R1 ref one", *context, line))
    resolver = SettingResolver(board, resolve_params(board), set(board.drivers()))
    el = board.element(designator)
    return ELEMENTS[el.kind].validate(el, resolver, profile)


@pytest.mark.parametrize("k, expected", [
    ("2.5", [("error", "pot P1 setting k=2.5 is above 1: pots only attenuate; set k=0.25 and feed a gain-10 input")]),
    ("-0.2", [("error", "pot P1 setting k=-0.2 is below 0: expected 0 ≤ k ≤ 1 (use an inverter for a sign)")]),
    ("0.12346", [("warning", "pot P1 setting 0.12346 is finer than the reac dial (0.0001); it will be set to 0.1235")]),
    ("0.1235", []),
])
def test_a_pots_setting(k, expected):
    assert findings(f"P1 pot p one k={k}", "P1") == expected


def test_a_fine_pot_setting_is_no_finding_where_the_dial_is_exact_or_not_rounded():
    assert findings("P1 pot p one k=0.12346", "P1", IDEAL) == []
    assert findings("P1 pot p one k=0.12346", "P1", REAC.with_(nonideal=NonIdeal(dial=False))) == []
    assert findings("P1 pot p one k=0.12346", "P1", None) == []


def test_an_integrators_ic_beyond_one_machine_unit_is_a_warning():
    assert findings("A1 int v one ic=1.01", "A1") == [(
        "warning",
        "IC of A1 is 1.01, beyond one machine unit: it starts overloaded (a pot from the reference cannot set it; rescale)",
    )]
    assert findings("A1 int v one ic=-1", "A1") == []
    assert findings("A1 int v one ic=p", "A1", REAC, "P1 pot p one k=0.5") == []  # an IC from a net


def test_a_reference_is_plus_or_minus_one():
    assert findings("R2 ref two value=0.5", "R2") == [
        ("error", "reference R2 value=0.5: expected +1 or -1 (use a pot for other constants)")
    ]
    assert findings("R2 ref two value=-1", "R2") == []


def test_a_setting_that_does_not_evaluate_is_raised_for_the_check_to_report():
    with pytest.raises(AnalogsimError):
        findings("P1 pot p one k=nope", "P1")


def test_the_check_reports_the_hooks_findings_in_board_order():
    board = analogsim.loads(board_text(
        "profile reac",
        "R1 ref one",
        "R2 ref two value=2",
        "P1 pot p one k=1.5",
        "A1 int v p*10 two ic=1.5",
        "channel v v",
    ))
    out = [(d.severity, d.message) for d in check_board(board)]
    assert out == [
        ("error", "reference R2 value=2: expected +1 or -1 (use a pot for other constants)"),
        ("error", "pot P1 setting k=1.5 is above 1: pots only attenuate; set k=0.15 and feed a gain-10 input"),
        ("warning", "IC of A1 is 1.5, beyond one machine unit: it starts overloaded (a pot from the reference cannot set it; rescale)"),
    ]


def test_only_pots_have_a_dial():
    assert {kind for kind, rule in ELEMENTS.items() if rule.dial_param} == {"pot"}
    assert ELEMENTS["pot"].dial_param == "k"
