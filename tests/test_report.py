"""The sentences and verdicts the notebooks print (report.py, claims.py): each rule is checked
on small hand-made tables whose right answer is known, so a wording or threshold change that
breaks the rule fails here, not in a report nobody reads."""
import math

import numpy as np
import pandas as pd
import pytest

from suspension_helpers import report
from suspension_helpers.inputs import check_parameters
from suspension_helpers.objectives import QuarterCarCB


# --------------------------------------------------------------------------
# report.py
# --------------------------------------------------------------------------

def test_metric_labels_spell_out_corners_and_give_angles_in_degrees():
    assert report.metric_label("peak_travel_rl") == ("peak suspension travel, rear left", "m", 1.0)
    label, unit, factor = report.metric_label("peak_pitch")
    assert unit == "deg" and factor == pytest.approx(180 / math.pi)


def test_readable_table_converts_angles_and_puts_designs_in_columns():
    table = pd.DataFrame({"peak_pitch": [math.pi / 180, 0.0], "peak_travel": [0.05, 0.02]},
                         index=["passive", "active"])
    shown = report.readable(table)
    assert list(shown.columns) == ["passive", "active"]
    assert shown.loc["peak pitch [deg]", "passive"] == pytest.approx(1.0)
    assert shown.loc["peak suspension travel [m]", "active"] == pytest.approx(0.02)


def test_parameters_table_marks_only_the_changed_values():
    inputs = check_parameters({"output_dir": ".", "road_speed": 5.0, "road_height": 0.10},
                              "quarter")
    table = report.parameters_table(inputs)
    assert table.loc["road_speed", "changed"] == "yes"
    assert table.loc["road_speed", "default"] == "2.5"
    assert table.loc["road_height", "changed"] == "no"
    assert "output_dir" not in table.index


def test_worse_than_passive_names_each_worse_metric_with_its_factor():
    table = pd.DataFrame({"stable": [True, True], "peak_travel": [0.05, 0.10],
                          "peak_sprung_acc": [2.0, 1.0], "peak_force": [0.0, 500.0]},
                         index=["passive", "GA-CB"])
    [sentence] = report.worse_than_passive(table, "passive", "GA-CB")
    assert "worse than passive on 1 reported metric:" in sentence
    assert "peak suspension travel: 0.1 m against 0.05 m passive (2.00 times)" in sentence
    assert "acceleration" not in sentence and "actuator" not in sentence


def test_worse_than_passive_says_so_when_nothing_is_worse():
    table = pd.DataFrame({"peak_travel": [0.05, 0.0502]}, index=["passive", "GA-CB"])
    assert report.worse_than_passive(table, "passive", "GA-CB") == [
        "GA-CB is no worse than passive on any reported metric."]


def test_on_bounds_explains_a_pid_at_its_floor_and_ceiling():
    objective = QuarterCarCB()
    lower, upper = objective.bounds()
    x = (lower + upper) / 2
    assert report.on_bounds(objective, x, "the design") == [
        "No variable of the design lies on a bound of the search box."]
    names = list(objective.variables)
    x_spring = x.copy()
    x_spring[names.index("kd")] = lower[names.index("kd")]
    x_spring[names.index("kp")] = upper[names.index("kp")]
    text = " ".join(report.on_bounds(objective, x_spring, "the design"))
    assert text.startswith("The design has 2 variables on a bound of the search box (at the lower bound kd = 1; at the upper bound kp = 150000)")
    assert "acts as an added spring" in text
    x_passive = x.copy()
    for gain in ("kp", "ki", "kd"):
        x_passive[names.index(gain)] = lower[names.index(gain)]
    assert "in effect a passive suspension" in " ".join(
        report.on_bounds(objective, x_passive, "the design"))


def test_study_designs_rejects_an_unknown_source_and_a_missing_run(tmp_path):
    with pytest.raises(ValueError, match="'designs_from' must be one of"):
        report.study_designs("latest", tmp_path)
    with pytest.raises(ValueError, match="run that notebook first"):
        report.study_designs("study", tmp_path / "07_designs_compared")
    designs = report.study_designs("references", tmp_path)
    assert set(designs) == set(report.STUDY_NOTEBOOKS)
