"""Physiological bounds and consistency checks: impossible numbers are withheld, real and
pathological walks keep theirs."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope import io
from gaitscope.gait.validity import (
    BOUNDS,
    SEGMENT_BOUNDS,
    check_parameters,
    check_segments,
    parameter_label,
)
from gaitscope.pipelines.analyze import analyze_trial
from gaitscope.sim import PATTERNS, walk
from tests.conftest import shared_file

_NORMAL = {"speed_m_s": 1.30, "cadence_steps_min": 110.0,
           **{f"{k}_{s}_mean": v for s in "LR" for k, v in (
               ("stride_time_s", 1.09), ("step_time_s", 0.545), ("stride_length_m", 1.42),
               ("step_length_m", 0.71), ("step_width_m", 0.10), ("stance_pct", 60.0),
               ("swing_pct", 40.0), ("double_support_pct", 20.0), ("speed_m_s", 1.30),
               ("cadence_steps_min", 110.0))}}


def test_normal_values_pass_and_every_bound_has_a_source():
    assert check_parameters(_NORMAL, height_m=1.75) == {}
    for b in (*BOUNDS.values(), *SEGMENT_BOUNDS.values()):
        assert b.low < b.high and len(b.source) > 10


def test_impossible_values_are_withheld():
    """The figures gaitscope once printed with exit code 0."""
    bad = {**_NORMAL, "cadence_steps_min_L_mean": 3459.0, "double_support_pct_R_mean": -40.8,
           "stance_pct_R_mean": 25.6, "step_width_m_L_mean": 0.75}
    w = check_parameters(bad)
    for key in ("cadence_steps_min_L_mean", "double_support_pct_R_mean", "stance_pct_R_mean",
                "step_width_m_L_mean"):
        assert "outside the plausible" in w[key]
    assert "speed_m_s" not in w


def test_inconsistent_values_are_withheld():
    # one foot's strides twice as long as the other's: an event was missed
    w = check_parameters({**_NORMAL, "stride_time_s_R_mean": 0.645})
    assert {"stride_time_s_L_mean", "stride_time_s_R_mean", "speed_m_s"} <= set(w)
    # a speed that is not stride length / stride time (the one-side capture once printed
    # 0.80 m/s with strides of 1.4 m in 1.1 s)
    w = check_parameters({**_NORMAL, "speed_m_s": 0.80})
    assert "stride length / stride time" in w["speed_m_s"]
    w = check_parameters({**_NORMAL, "cadence_steps_min": 150.0})
    assert "step times" in w["cadence_steps_min"]
    w = check_parameters({**_NORMAL, "double_support_pct_L_mean": 40.0})
    assert "two stances" in w["double_support_pct_L_mean"]
    w = check_parameters({**_NORMAL, "step_length_m_R_mean": -0.002})
    assert "do not make" in w["step_length_m_R_mean"]


def test_pathology_is_not_hidden():
    """Asymmetric steps and stances (hemiparesis), a slow wide-based gait (ataxia), long
    double support: all kept — only what cannot be is withheld."""
    hemi = {**_NORMAL, "step_length_m_L_mean": 0.45, "step_length_m_R_mean": 0.97,
            "stance_pct_L_mean": 55.0, "stance_pct_R_mean": 75.0,
            "double_support_pct_L_mean": 30.0, "double_support_pct_R_mean": 30.0,
            "step_time_s_L_mean": 0.45, "step_time_s_R_mean": 0.64}
    assert check_parameters(hemi) == {}
    slow = {k: v for k, v in _NORMAL.items()}
    slow.update({"speed_m_s": 0.25, "cadence_steps_min": 60.0,
                 **{f"{k}_{s}_mean": v for s in "LR" for k, v in (
                     ("stride_time_s", 2.0), ("step_time_s", 1.0), ("stride_length_m", 0.5),
                     ("step_length_m", 0.25), ("step_width_m", 0.28), ("stance_pct", 75.0),
                     ("swing_pct", 25.0), ("double_support_pct", 50.0),
                     ("speed_m_s", 0.25), ("cadence_steps_min", 60.0))}})
    assert check_parameters(slow) == {}


def test_segments_against_height():
    ok = {"thigh_l": 0.43, "thigh_r": 0.43, "shank_l": 0.43, "shank_r": 0.43,
          "hip_width": 0.18, "foot": 0.14, "shoulder_width": 0.36}
    assert check_segments(ok, height_m=1.75) == {}
    assert check_segments(ok) == {}
    # the walkway with the camera's side wrong: a hip 0.86 m wide, a foot 1.25 m long
    w = check_segments({**ok, "hip_width": 0.863, "foot": 1.251})
    assert set(w) == {"hip_width", "foot"}
    w = check_segments({**ok, "thigh_r": 0.52})
    assert "left and right differ" in w["thigh_l"] == w["thigh_r"]


def test_labels_in_words():
    assert parameter_label("stance_pct_L_mean") == "stance (left)"
    assert parameter_label("cadence_steps_min") == "cadence"
    assert parameter_label("bone_lengths_m.thigh_r") == "thigh length (right)"


@pytest.mark.parametrize("pattern", PATTERNS)
def test_the_six_patterns_keep_all_their_parameters(pattern):
    a = analyze_trial(walk(pattern=pattern, duration_s=5.0))
    assert a.gait.mode == "overground"
    assert a.withheld == {}
    for key, value in a.parameters.as_dict().items():
        if key.endswith("_mean") or key in ("speed_m_s", "cadence_steps_min"):
            assert np.isfinite(value), key


def _vicon_analysis(path) -> dict[tuple[str, str], float]:
    """The file's own ANALYSIS values, ``(name, context) → value``."""
    ezc3d = pytest.importorskip("ezc3d")
    a = ezc3d.c3d(str(path))["parameters"]["ANALYSIS"]
    return {(n, c): float(v) for n, c, v in zip(a["NAMES"]["value"], a["CONTEXTS"]["value"],
                                                 a["VALUES"]["value"], strict=True)}


@pytest.mark.parametrize("name", ["btk/PiG_Motion-FlatFoot-Hole.c3d", "gaitalytics/test_small.c3d"])
def test_with_the_files_events_the_parameters_are_vicons(name):
    """Vicon Nexus stores its own spatiotemporal values in the C3D's ANALYSIS group, measured
    on one cycle of each side; on the same events ours agree (the definitions
    are the same)."""
    path = shared_file("c3d", *name.split("/"))
    vicon = _vicon_analysis(path)
    a = analyze_trial(io.read_trial(path), events="file")
    assert a.withheld == {}
    p = a.parameters.as_dict()

    def one_of(s, key, expected, **tol):
        """Vicon reports one cycle per side: the nearest of ours is it."""
        ours = a.parameters.values[s][key]
        nearest = float(ours[np.nanargmin(np.abs(ours - expected))])
        assert nearest == pytest.approx(expected, **tol), (s, key, ours)

    for s, side in (("L", "Left"), ("R", "Right")):
        one_of(s, "stride_time_s", vicon["Stride Time", side], abs=0.011)
        one_of(s, "cadence_steps_min", vicon["Cadence", side], rel=0.01)
        one_of(s, "stance_pct", vicon["Foot Off", side], abs=0.6)
        one_of(s, "stride_length_m", vicon["Stride Length", side], rel=0.01)
        one_of(s, "speed_m_s", vicon["Walking Speed", side], rel=0.01)
        assert p[f"step_length_m_{s}_mean"] == pytest.approx(vicon["Step Length", side],
                                                             rel=0.03)


@pytest.mark.parametrize("name", ["biomechzoo/HC002D06.c3d", "biomechzoo/HC002D25.c3d",
                                  "btk/PiG_Motion-FlatFoot-Hole.c3d",
                                  "btk/PiG_Motion-FlatFoot-One.c3d", "gaitalytics/test_small.c3d"])
def test_real_walks_keep_their_numbers(name):
    a = analyze_trial(io.read_trial(shared_file("c3d", *name.split("/"))))
    assert a.gait.mode == "overground"
    assert a.withheld == {}
    assert 0.9 < a.parameters.speed_m_s < 1.5
    assert 90 < a.parameters.cadence_steps_min < 140


def test_a_static_trial_is_no_gait():
    a = analyze_trial(io.read_trial(shared_file("c3d", "btk",
                                                "PiG_Calibration-FlatFoot-Hole.c3d")))
    assert a.gait.mode == "none" and a.gait.reason
    assert np.isnan(a.parameters.speed_m_s) and not a.cycles.get("L", (np.zeros(0),))[0].size


def test_opencap_walk_is_measured_on_its_video_keypoints():
    """OpenCap exports video keypoints and augmented markers; the markers drive the
    model, the keypoints the events, which keep walking's order (both feet down between
    one foot's toe off and the other's heel strike): every step and stride is measured."""
    a = analyze_trial(io.read_trial(shared_file("opencap", "walk.trc")))
    assert "plug-in-gait" in a.model and a.gait.mode == "overground"
    assert a.withheld == {}
    p = a.parameters.as_dict()
    assert 100 < p["cadence_steps_min"] < 125
    assert p["speed_m_s"] == pytest.approx(1.37, abs=0.07)     # 1.55 m stride / 1.1 s
    for s in "LR":
        assert 52 < p[f"stance_pct_{s}_mean"] < 68
        assert 8 < p[f"double_support_pct_{s}_mean"] < 25


def test_a_heel_misplaced_at_one_strike_costs_that_stride_its_length_only():
    """A detector's swap puts the left heel 0.3 m ahead for a few frames around one heel
    strike: that stride's heel travel no longer matches the pelvis' (same phase at both
    ends), so its length is not used and a note says so; the others keep theirs."""
    from gaitscope.data import Motion
    from gaitscope.gait.parameters import spatiotemporal

    trial = walk(duration_s=6.0)
    truth = spatiotemporal(trial)
    hs = trial.events.times(side="L", kind="heel_strike")
    m = trial.motion
    pos = np.array(m.positions)
    frames = np.abs(m.times_s - hs[2]) < 0.03
    pos[frames, m.index("heel_l"), 0] += 0.3
    bad = trial.replace(motion=Motion(pos, m.names, m.rate_hz, t0_s=m.t0_s, frame=m.frame))
    p = spatiotemporal(bad)
    lengths = p.values["L"]["stride_length_m"]
    assert np.isnan(lengths).sum() == 2              # the strides ending and starting there
    assert sum("left stride" in n for n in p.notes) == 2
    np.testing.assert_allclose(lengths[np.isfinite(lengths)],
                               truth.values["L"]["stride_length_m"][np.isfinite(lengths)],
                               atol=1e-9)
    assert p.per_side["L"]["stride_length_m"][0] == pytest.approx(
        truth.per_side["L"]["stride_length_m"][0], rel=0.01)


def test_a_speed_of_two_centimetres_a_step_is_withheld():
    """Stepping at 109 steps/min at 0.04 m/s: the walker did not progress in the frame
    it was measured in (a camera moving with the walker); the speed is withheld."""
    out = check_parameters({**_NORMAL, "speed_m_s": 0.04, "cadence_steps_min": 109.0,
                            **{f"stride_length_m_{s}_mean": np.nan for s in "LR"}})
    assert "2 cm a step" in out["speed_m_s"]
    assert "speed_m_s" not in check_parameters(
        {**_NORMAL, "speed_m_s": 0.30, "cadence_steps_min": 80.0,
         **{f"stride_length_m_{s}_mean": np.nan for s in "LR"}})   # 22 cm: a slow walker
