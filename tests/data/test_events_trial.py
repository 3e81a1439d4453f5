"""Events, Subject and Trial."""

import math

import numpy as np
import pytest

from gaitscope import Events, Motion, Subject, Trial
from gaitscope.errors import InvalidInput


def test_events_sorted_and_selected():
    ev = Events([1.2, 0.1, 0.6, 0.7], ["R", "L", "L", ""], ["heel_strike", "heel_strike",
                                                          "toe_off", "general"])
    np.testing.assert_allclose(ev.time_s, [0.1, 0.6, 0.7, 1.2])
    assert list(ev.side) == ["L", "L", "", "R"]
    np.testing.assert_allclose(ev.times(side="L", kind="heel_strike"), [0.1])
    assert len(ev.select(kind="heel_strike")) == 2
    np.testing.assert_allclose(ev.shifted(1.0).time_s, [1.1, 1.6, 1.7, 2.2])
    assert len(Events.empty()) == 0


@pytest.mark.parametrize("kwargs,field", [
    (dict(time_s=[0.1, np.nan], side=["L", "R"], kind=["heel_strike"] * 2), "time_s"),
    (dict(time_s=[0.1], side=["X"], kind=["heel_strike"]), "side"),
    (dict(time_s=[0.1], side=["L"], kind=["foot_strike"]), "kind"),
    (dict(time_s=[0.1, 0.2], side=["L"], kind=["heel_strike"] * 2), "side"),
])
def test_events_reject_bad_input(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        Events(**kwargs)
    assert err.value.field == field


def test_subject_parameters_are_checked_and_frozen():
    s = Subject("S01", height_m=1.75, mass_kg=70, sex="F",
                parameters={"leg_length_r_m": 0.9}, bone_lengths_m={"thigh_r": 0.42})
    assert s.parameters["leg_length_r_m"] == 0.9 and math.isnan(Subject("x").height_m)
    with pytest.raises(TypeError):
        s.parameters["leg_length_l_m"] = 1.0  # read-only mapping
    with pytest.raises(InvalidInput, match="unknown parameter"):
        Subject("S01", parameters={"shoe_size": 42})
    with pytest.raises(InvalidInput) as err:
        Subject("S01", mass_kg=-3)
    assert err.value.field == "mass_kg"


def test_trial_checks_member_types():
    m = Motion(np.zeros((3, 1, 3)), ("a",), 100)
    t = Trial(m, label="normal", meta={"source": "x"})
    assert t.replace(label="drop_foot").label == "drop_foot" and t.meta["source"] == "x"
    with pytest.raises(InvalidInput) as err:
        Trial(m, events=[0.1, 0.2])
    assert err.value.field == "events"
    with pytest.raises(InvalidInput):
        Trial(None)
