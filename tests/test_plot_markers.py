# SPDX-License-Identifier: BSD-3-Clause
"""What the one-seed loss-benefit plots show a reader (issue 25): no point hidden under another,
and a y axis in the words of what was measured."""
import itertools

import pytest

from pyctrl.neighborhood import sweep

FILLED = {k: m for k, m in sweep.MARKERS.items() if m.get("facecolors") != "none" and m["marker"] != "+"}


def test_the_reference_is_a_cross_drawn_above_every_other_point():
    assert sweep.MARKERS["Reference"]["marker"] == "+"
    assert sweep.ZORDERS["Reference"] > max(z for k, z in sweep.ZORDERS.items() if k != "Reference")


@pytest.mark.parametrize("a,b", list(itertools.combinations(sorted(FILLED), 2)))
def test_of_two_filled_markers_the_smaller_is_drawn_above(a, b):
    """Two filled markers at one place: the one on top must be the smaller, or it covers the other."""
    top, below = (a, b) if sweep.ZORDERS[a] > sweep.ZORDERS[b] else (b, a)
    assert sweep.ZORDERS[top] != sweep.ZORDERS[below], f"{a} and {b} are drawn at one level"
    assert FILLED[top]["s"] < FILLED[below]["s"], f"{top} is drawn above {below} and is not smaller"


def test_every_strategy_has_its_marker():
    for case in sweep.default_cases():
        assert case.strategy in sweep.MARKERS and case.strategy in sweep.ZORDERS


def _row(curtailed):
    return {"pv_curtailed_kwh": curtailed}


def test_the_y_axis_names_curtailment_only_when_a_run_curtailed():
    assert "curtailment" in sweep.y_axis_title([_row(0.0), _row(3.4)])
    none = sweep.y_axis_title([_row(0.0), _row(0.0), _row(None)])
    assert "curtailment" not in none and "ohmic losses" in none and "no run curtailed PV" in none
