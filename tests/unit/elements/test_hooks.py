"""The hooks each kind fills in for the compiler: ops, timing, corners, per-member settings."""

from __future__ import annotations

import pytest

import analogsim
from analogsim.elements import ELEMENTS, TimeClass

from tests.support import board_text

CONST, AFFINE, OTHER = TimeClass.CONST, TimeClass.AFFINE, TimeClass.OTHER

BOARD = analogsim.loads(board_text(
    "table f",
    "-1 0",
    "-0.5 0.2",
    "0.25 0.4",
    "1 1",
    "end",
    "R1 ref r value=+1",
    "P1 pot p r k=0.5",
    "A1 int h p ic=0",
    "A2 sum s h*10 p r",
    "A3 inv i s",
    "A4 int z",
    "M1 mul m h s",
    "F1 fgen g h table=f",
    "C1 cmp c h r",
    "A5 lim l h*2 lo=-0.5 hi=0.5",
    "N1 noise n q=0.0001 dt=0.01",
), "hooks.board")


def rule_of(designator: str):
    el = BOARD.element(designator)
    return ELEMENTS[el.kind], el


@pytest.mark.parametrize("designator, ops", [
    ("R1", 0),  # a literal
    ("P1", 1),  # k*in
    ("A1", 1),  # -(in)
    ("A2", 4),  # -(10*h + p + r): two additions, one product, the sign
    ("A3", 1),  # -(in)
    ("A4", 1),  # no inputs: the derivative 0.0 counts as the integrator's one operation
    ("M1", 1),
    ("F1", 1),
    ("C1", 1),
    ("A5", 1),
    ("N1", 1),
])
def test_ops_counts_the_array_operations_of_each_kind(designator, ops):
    rule, el = rule_of(designator)
    assert rule.ops(el) == ops


def test_an_integrator_is_affine_in_time_only_on_constant_inputs():
    rule, el = rule_of("A1")
    assert rule.timing(el, [CONST]) == AFFINE
    assert rule.timing(el, [AFFINE]) == OTHER
    assert rule.timing(el, [CONST, OTHER]) == OTHER
    rule, el = rule_of("A4")
    assert rule.timing(el, []) == AFFINE  # it holds its IC: a constant rate of 0


def test_linear_elements_pass_on_the_widest_class_of_their_inputs():
    for designator in ("P1", "A3"):
        rule, el = rule_of(designator)
        assert rule.timing(el, [CONST]) == CONST
        assert rule.timing(el, [AFFINE]) == AFFINE
    rule, el = rule_of("A2")
    assert rule.timing(el, [AFFINE, CONST, CONST]) == AFFINE
    assert rule.timing(el, [CONST, OTHER, AFFINE]) == OTHER
    rule, el = rule_of("R1")
    assert rule.timing(el, []) == CONST


def test_a_product_is_affine_only_with_one_constant_factor():
    rule, el = rule_of("M1")
    assert rule.timing(el, [AFFINE, CONST]) == AFFINE
    assert rule.timing(el, [CONST, CONST]) == CONST
    assert rule.timing(el, [AFFINE, AFFINE]) == OTHER
    assert rule.timing(el, [CONST, OTHER]) == OTHER


def test_a_function_of_time_is_not_affine_but_has_corners():
    rule, el = rule_of("F1")
    assert rule.timing(el, [CONST]) == CONST
    assert rule.timing(el, [AFFINE]) == OTHER
    assert rule.corners(el, BOARD) == [(0, (-1.0, -0.5, 0.25, 1.0))]


def test_switching_and_random_kinds_have_no_timing_and_no_corners():
    for designator in ("C1", "A5", "N1"):
        rule, _ = rule_of(designator)
        assert rule.timing is None and rule.corners is None


def test_only_pot_settings_and_integrator_ics_vary_per_member():
    varying = {(rule.kind, spec.name) for rule in ELEMENTS.values() for spec in rule.params if spec.per_member}
    assert varying == {("pot", "k"), ("int", "ic")}
