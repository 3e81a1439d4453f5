"""Subject measurements: which source comes first, zero is missing, what is derived."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data import Motion, Subject, Trial
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.measurements import (
    completed,
    missing_measurement,
    subject_measurements,
    words,
)


def _trial(source: str, **parameters: float) -> Trial:
    m = Motion(np.zeros((2, 1, 3)), ("x",), 100.0)
    return Trial(m, subject=Subject("S", parameters=parameters), meta={"source": source})


def test_given_then_static_then_walk():
    static = _trial("static.c3d", leg_length_l_m=0.90, knee_width_l_m=0.10)
    walk = _trial("walk.c3d", leg_length_l_m=0.95, knee_width_l_m=0.11, ankle_width_l_m=0.07)
    m = subject_measurements({"knee_width_l_m": 0.105},
                             [("static", static), ("walk", walk)])
    assert (m["knee_width_l_m"].value_m, m["knee_width_l_m"].source) == (0.105, "given")
    assert (m["leg_length_l_m"].value_m, m["leg_length_l_m"].source) == (0.90, "static")
    assert m["leg_length_l_m"].file == "static.c3d"
    assert (m["ankle_width_l_m"].value_m, m["ankle_width_l_m"].source) == (0.07, "walk")


def test_zero_is_no_measurement():
    # the C3D reader drops a zero PROCESSING value (NaN here stands for one); a zero
    # given is not taken either
    static = _trial("static.c3d", leg_length_l_m=float("nan"))
    walk = _trial("walk.c3d", leg_length_l_m=0.94)
    m = subject_measurements({"leg_length_l_m": 0.0}, [("static", static), ("walk", walk)])
    assert m["leg_length_l_m"].source == "walk" and m["leg_length_l_m"].value_m == 0.94


def test_completed_other_side_inter_asis_and_regression():
    walk = _trial("walk.c3d", leg_length_r_m=0.94, knee_width_l_m=0.1)
    m = completed(subject_measurements(None, [("walk", walk)]),
                  inter_asis=lambda: (0.227, "walk.c3d"))
    assert m["leg_length_l_m"].source == "other_side" and m["leg_length_l_m"].value_m == 0.94
    assert m["knee_width_r_m"].source == "other_side"
    assert (m["inter_asis_m"].value_m, m["inter_asis_m"].source) == (0.227, "markers")
    # Plug-in Gait's ASIS–trochanter regression: 0.1288 × 940 − 48.56 = 72.512 mm
    assert m["asis_trochanter_l_m"].value_m == pytest.approx(0.072512, abs=1e-9)
    assert m["asis_trochanter_l_m"].source == "regression"
    assert "ankle_width_l_m" not in m                          # no source: not invented


def test_unknown_or_non_numeric_given_is_refused():
    with pytest.raises(InvalidInput) as e:
        subject_measurements({"shoe_size_m": 0.3})
    assert e.value.field == "measurements[shoe_size_m]"
    with pytest.raises(InvalidInput):
        subject_measurements({"leg_length_l_m": "long"})


def test_the_missing_measurement_error_says_how_to_give_it():
    e = missing_measurement("knee_width_r_m", "static.c3d")
    assert e.field == "knee_width_r_m" and e.source == "static.c3d"
    assert "knee width (right)" in str(e) and "knee_width_r=" in str(e)
    assert words("inter_asis_m") == "inter-ASIS distance"
