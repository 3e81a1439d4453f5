"""Sagittal angles from joint centres: seed 002, Table 6.1, and clinical definitions."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.sagittal import clinical_sagittal_angles, sagittal_angles_seed002
from gaitscope.sim import walk
from gaitscope.sim.walking import rotations

UP = (0.0, 0.0, 1.0)


@pytest.fixture(scope="module")
def trial():
    return walk()


def _rms(e):
    return float(np.sqrt(np.mean(e ** 2)))


def _pose(thigh_deg=20.0, shank_deg=-10.0, foot_deg=15.0, lean_deg=5.0) -> Motion:
    """Lab x forward, y left, z up, walking along +x.  Segment inclinations are signed
    in the sagittal plane: thigh and shank from straight down (distal end ahead
    positive), foot from level (toe up positive), trunk from straight up (forward)."""
    t = np.arange(3) / 100.0
    pts = {}

    def down(deg):
        return np.array([np.sin(np.radians(deg)), 0.0, -np.cos(np.radians(deg))])

    for s, side_y in (("r", -0.1), ("l", 0.1)):
        hip = np.column_stack([1.2 * t, np.full_like(t, side_y), np.full_like(t, 0.9)])
        knee = hip + 0.45 * down(thigh_deg)
        ankle = knee + 0.42 * down(shank_deg)
        heel = ankle + [-0.05, 0.0, -0.07]
        toe = heel + 0.2 * np.array([np.cos(np.radians(foot_deg)), 0.0,
                                     np.sin(np.radians(foot_deg))])
        pts.update({f"hip_{s}": hip, f"knee_{s}": knee, f"ankle_{s}": ankle,
                    f"heel_{s}": heel, f"toe_{s}": toe})
    pts["mid_hip"] = 0.5 * (pts["hip_l"] + pts["hip_r"])
    pts["mid_shoulder"] = pts["mid_hip"] + 0.5 * np.array(
        [np.sin(np.radians(lean_deg)), 0.0, np.cos(np.radians(lean_deg))])
    names = tuple(pts)
    return Motion(np.stack([pts[k] for k in names], axis=1), names, 100.0)


def test_seed002_analytic():
    a = sagittal_angles_seed002(_pose(), floor_normal=UP)
    for s in "lr":
        assert np.abs(a[f"hip_seed002_{s}"] - 20.0).max() < 1e-9
        assert np.abs(a[f"knee_seed002_{s}"] + 10.0).max() < 1e-9
        assert np.abs(a[f"ankle_seed002_{s}"] - 100.0).max() < 1e-9


def test_clinical_analytic():
    m = _pose()
    c = clinical_sagittal_angles(m, floor_normal=UP)
    trunk = clinical_sagittal_angles(m, floor_normal=UP, hip_reference="trunk")
    tilt = clinical_sagittal_angles(m, floor_normal=UP, pelvis_tilt_deg=12.0)
    for s in "lr":
        assert np.abs(c[f"hip_flexion_{s}"] - 20.0).max() < 1e-9
        assert np.abs(c[f"knee_flexion_{s}"] - 30.0).max() < 1e-9        # 20 − (−10)
        assert np.abs(c[f"ankle_dorsiflexion_{s}"] - 25.0).max() < 1e-9  # 15 − (−10)
        assert np.abs(trunk[f"hip_flexion_{s}"] - 25.0).max() < 1e-9     # + 5° lean
        assert np.abs(tilt[f"hip_flexion_{s}"] - 32.0).max() < 1e-9


def test_knee_flexion_vs_twin(trial):
    """Exact but for out-of-plane motion: the thigh's own sagittal plane differs from
    {H}'s by the hip adduction/rotation, and knee adduction (−2…5°) takes the shank out
    of it.  Measured on the twin: max 0.12°, RMS 0.05°."""
    c = clinical_sagittal_angles(trial.motion)
    for s in "lr":
        err = c[f"knee_flexion_{s}"] - trial.angles[f"knee_flexion_{s}"]
        assert np.abs(err).max() < 0.2
        assert _rms(err) < 0.1


def test_hip_flexion_vs_twin(trial):
    """{H}'s sagittal plane is the pelvis' x–z plane (normal: the hip axis) and its
    vertical sits at −tilt from the pelvis' z in that plane, whatever the obliquity and
    rotation; hip adduction only shortens the projected thigh.  So the thigh's
    inclination plus the true pelvis tilt is the true hip flexion (measured 1e-5°, the
    fitted floor's 1e-4° tilt), and without the tilt (joint centres alone) the angle is
    short by the tilt (10.6–12.4°)."""
    truth, tilt = trial.angles, trial.angles["pelvis_tilt_l"]
    with_tilt = clinical_sagittal_angles(trial.motion, pelvis_tilt_deg=tilt)
    vertical = clinical_sagittal_angles(trial.motion)
    for s in "lr":
        assert np.abs(with_tilt[f"hip_flexion_{s}"] - truth[f"hip_flexion_{s}"]).max() < 1e-3
        err = vertical[f"hip_flexion_{s}"] - (truth[f"hip_flexion_{s}"] - tilt)
        assert np.abs(err).max() < 1e-3


def test_ankle_dorsiflexion_vs_twin(trial):
    """Foot = heel → toe, parallel to the twin's foot axis, so the neutral is exact;
    errors come from the foot's rotation about the shank (progression, ψ) and
    out-of-plane shank motion.  Measured: max 0.95°, RMS 0.41°."""
    c = clinical_sagittal_angles(trial.motion)
    for s in "lr":
        err = c[f"ankle_dorsiflexion_{s}"] - trial.angles[f"ankle_dorsiflexion_{s}"]
        assert np.abs(err).max() < 1.2
        assert _rms(err) < 0.5


def test_seed002_relations_and_view_invariance(trial):
    m = trial.motion
    a, c = sagittal_angles_seed002(m), clinical_sagittal_angles(m)
    for s in "lr":
        assert np.abs(a[f"hip_seed002_{s}"] - c[f"hip_flexion_{s}"]).max() < 1e-9
        knee = a[f"hip_seed002_{s}"] - a[f"knee_seed002_{s}"]
        assert np.abs(knee - c[f"knee_flexion_{s}"]).max() < 1e-9
        assert np.abs(a[f"ankle_seed002_{s}"] + a[f"knee_seed002_{s}"] - 90.0).max() < 1e-9
    Q = (rotations("z", np.array([0.9])) @ rotations("y", np.array([0.2])))[0]
    moved = m.transform(Q, np.array([0.5, 0.5, 2.0]))
    assert np.abs(sagittal_angles_seed002(moved).deg - a.deg).max() < 1e-6
    assert np.abs(clinical_sagittal_angles(moved).deg - c.deg).max() < 1e-6


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"hip_reference": "pelvis"}, "hip_reference"),
    ({"hip_reference": "trunk", "pelvis_tilt_deg": 3.0}, "pelvis_tilt_deg"),
    ({"pelvis_tilt_deg": np.zeros(2)}, "pelvis_tilt_deg"),
    ({"floor_normal": (1.0, 0.0)}, "floor_normal"),
])
def test_invalid_options(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        clinical_sagittal_angles(_pose(), **{"floor_normal": UP, **kwargs})
    assert err.value.field == field
