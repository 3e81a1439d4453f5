"""A static trial must be a standing trial of the walk's subject (real files and the
twin)."""

from __future__ import annotations

import pytest

from gaitscope import io
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.static_check import check_static
from gaitscope.pipelines.analyze import measurements_from
from gaitscope.pipelines.setup import Option
from gaitscope.sim import make_body, simulate_walk, static_trial
from tests.conftest import shared_file


def test_real_statics_of_their_subjects_pass():
    static = io.read_trial(shared_file("c3d", "btk", "PiG_Calibration-FlatFoot-Hole.c3d"))
    for walk in ("PiG_Motion-FlatFoot-Hole.c3d", "PiG_Motion-FlatFoot-One.c3d"):
        check_static(static, io.read_trial(shared_file("c3d", "btk", walk)))
    check_static(io.read_trial(shared_file("c3d", "biomechzoo", "HC002D02.c3d")),
                 io.read_trial(shared_file("c3d", "biomechzoo", "HC002D06.c3d")))


def test_a_walk_given_as_static_is_refused_naming_it():
    walk = shared_file("c3d", "btk", "PiG_Motion-FlatFoot-Hole.c3d")
    with pytest.raises(InvalidInput, match="not a standing trial: the subject moves 1.7") as e:
        check_static(io.read_trial(walk), io.read_trial(shared_file(
            "c3d", "btk", "PiG_Motion-FlatFoot-One.c3d")))
    assert e.value.source.endswith("PiG_Motion-FlatFoot-Hole.c3d")


def test_another_subjects_static_is_refused():
    """The BTK subject's pelvis is 227 mm between the ASIS, test_small's 276 mm."""
    with pytest.raises(InvalidInput, match="another subject's: its inter-ASIS distance is 227"):
        check_static(io.read_trial(shared_file("c3d", "btk",
                                               "PiG_Calibration-FlatFoot-Hole.c3d")),
                     io.read_trial(shared_file("c3d", "gaitalytics", "test_small.c3d")))


def test_the_twins_static_passes_and_a_taller_twin_does_not():
    body = make_body(1.75, 70.0)
    walk = simulate_walk(body, duration_s=2.0)
    check_static(static_trial(body), walk)
    with pytest.raises(InvalidInput, match="another subject's"):
        check_static(static_trial(make_body(1.30, 30.0)), walk)


def test_options_and_measurements_outside_what_a_lab_means_are_refused():
    cutoff = Option("cutoff_hz", "", None, bounds=(0.0, 500.0))
    assert cutoff.check(6, "analyze") == 6.0
    for bad in (0, -3, 1e9, float("nan")):
        with pytest.raises(InvalidInput, match="above 0 and at most 500"):
            cutoff.check(bad, "analyze")
    assert measurements_from(["leg_length_l=940"]) == {"leg_length_l_m": 0.94}
    with pytest.raises(InvalidInput, match="a left leg length is 300–1400 mm"):
        measurements_from(["leg_length_l=1e12"])
