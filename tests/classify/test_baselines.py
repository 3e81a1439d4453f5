"""Ref. [11]'s seven angles on analytic postures; ref. [7]'s step features on the twin."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.classify.baselines import SEVEN_ANGLES, StepSVC, seven_angles, step_features
from gaitscope.data import Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim.cohort import cohort


def _posture(hip_deg: float, knee_deg: float, toe_out_deg: float) -> Motion:
    """A standing posture: thighs hip_deg forward of vertical, shanks a further knee_deg
    back, feet along +x turned toe_out_deg outwards each (walking along +x, left at +y)."""
    h, k, o = np.radians([hip_deg, knee_deg, toe_out_deg])
    pts = {"neck": [0, 0, 1.5], "mid_hip": [0, 0, 1.0]}
    for s, y in (("l", 0.1), ("r", -0.1)):
        hip = np.array([0.0, y, 1.0])
        knee = hip + 0.45 * np.array([np.sin(h), 0, -np.cos(h)])
        ankle = knee + 0.42 * np.array([np.sin(h - k), 0, -np.cos(h - k)])
        turn = o if s == "l" else -o
        heel = ankle + [0, 0, -0.05]
        toe = heel + 0.2 * np.array([np.cos(turn), np.sin(turn), 0])
        pts.update({f"hip_{s}": hip, f"knee_{s}": knee, f"ankle_{s}": ankle,
                    f"heel_{s}": heel, f"toe_{s}": toe})
    names = tuple(pts)
    return Motion(np.array([pts[n] for n in names])[None].repeat(3, 0), names, 100.0)


def test_seven_angles_of_a_known_posture():
    a = seven_angles(_posture(30.0, 45.0, 10.0))
    assert a.names == SEVEN_ANGLES
    expected = {"hip_angle_l": 30.0, "hip_angle_r": 30.0, "knee_angle_l": 45.0,
                "knee_angle_r": 45.0, "feet_angle": 20.0}
    for name, value in expected.items():
        np.testing.assert_allclose(a[name], value, atol=1e-9)
    # ankle: shank (pointing down-forward at −15° from vertical) against a level foot
    shank_dir = np.radians(30.0 - 45.0)
    foot = np.array([np.cos(np.radians(10.0)), np.sin(np.radians(10.0)), 0.0])
    sh = np.array([np.sin(shank_dir), 0.0, -np.cos(shank_dir)])
    np.testing.assert_allclose(a["ankle_angle_l"], np.degrees(np.arccos(sh @ foot)), atol=1e-9)


def test_feet_angle_sign_in_toeing_is_negative():
    assert np.all(seven_angles(_posture(0.0, 0.0, -8.0))["feet_angle"] < -15.9)


def test_seven_angles_need_their_points():
    m = _posture(0, 0, 0)
    with pytest.raises(InvalidInput, match="neck"):
        seven_angles(m.select([n for n in m.names if n != "neck"]))


def test_step_features_match_the_twin_truth():
    item = next(iter(cohort(1, ["normal"], 1, seed=3)))
    t = item.trial
    step, cycle, si = step_features(t, t.events)
    speed, cadence = t.meta["speed_m_s"], t.meta["cadence_steps_min"]
    # the twin's own speed and cadence: cycle time = 120 / cadence, step = speed · 60 / cadence
    assert cycle == pytest.approx(120.0 / cadence, rel=0.03)
    assert step == pytest.approx(speed * 60.0 / cadence, rel=0.05)
    assert abs(si) < 10.0


def test_step_svc_separates_separable_tables():
    rng = np.random.default_rng(0)
    X = np.r_[rng.normal(0.6, 0.02, (20, 3)), rng.normal(0.8, 0.02, (20, 3))]
    X[3, 2] = np.nan  # imputed
    y = np.repeat(["a", "b"], 20)
    model = StepSVC().fit(X, y)
    assert list(model.classes_) == ["a", "b"]
    assert np.mean(model.predict(X) == y) == 1.0
