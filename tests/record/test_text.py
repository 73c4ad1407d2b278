"""The human text of a reproduced result: within 100 columns, every value shown."""

from __future__ import annotations

from analogsim.record import Reproduction
from analogsim.record.text import overload_summary


def _rows():
    return [
        {"altitude_km": float(h), "omega": w, **{f"column_{k}": 1.0 / (h + k + 1) for k in range(12)},
         "steady": h != 3, "overloads": [{"element": "A8", "net": "-Hi", "time_s": 110.684668, "peak": 1.0107789}] if h == 2 else [],
         "note": "a sentence much longer than any table cell could hold" if h == 4 else ""}
        for h in range(6) for w in (0.1, 0.01)
    ]


def test_wide_rows_are_split_into_tables_that_fit_and_row_notes():
    text = Reproduction("x", "A title " * 20, _rows(), notes=["word " * 60]).to_text()
    lines = text.splitlines()
    assert max(map(len, lines)) <= 100
    headers = [line.split() for line in lines if line.startswith("altitude_km")]
    assert len(headers) >= 2 and all(h[:2] == ["altitude_km", "omega"] for h in headers)  # the two name a row
    shown = [k for h in headers for k in h[2:]]
    assert shown == [*(f"column_{k}" for k in range(12)), "steady"]  # each once, in order
    assert "  altitude_km 2, omega 0.1: overloads: A8 +1.011 at 110.7 s" in lines
    assert "  altitude_km 4, omega 0.01: note: a sentence much longer than any table cell could hold" in lines
    assert not any("altitude_km 3" in line for line in lines)  # an empty note is no note
    assert "0.3333" in text and "0.333333" not in text  # 4 significant digits (the JSON keeps them all)


def test_an_overload_summary_needs_an_overloads_fields():
    assert overload_summary({"element": "A1", "time": 4.605170186, "value": -1.25}) == "A1 -1.25 at 4.605 s"
    assert overload_summary({"element": "A1"}) is None


def test_rows_no_few_columns_tell_apart_are_numbered():
    rows = [{"section": "modes", "unit": "s", "value": float(v)} for v in (1, 1, 2)]
    lines = Reproduction("x", "t", rows).to_text().splitlines()
    assert lines[2].split() == ["row", "section", "unit", "value"] and lines[4].split() == ["2", "modes", "s", "1"]
    single = Reproduction("x", "t", [{"h": 1.0}, {"h": 2.0}]).to_text().splitlines()  # every column names its row
    assert [line.strip() for line in single[2:]] == ["h", "1", "2"]
