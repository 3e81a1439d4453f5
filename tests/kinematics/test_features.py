"""The 30 joint-angle features of seed 001, Table I."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.features import feature_names, segment_angles
from gaitscope.sim import simulate_walk, walk
from gaitscope.sim.walking import rotations


@pytest.fixture(scope="module")
def trial():
    return walk()


def _pose(n_frames: int = 3) -> Motion:
    """Lab x forward, y left, z up; pelvis moving along +x at 1.2 m/s, level hips.

    Both thighs vertical; shanks tilted 30° back (knee flexed 30°); feet level, the
    right one turned 10° out (external), the left one 5° in (internal).
    """
    t = np.arange(n_frames) / 100.0
    pts = {}
    for s, side_y, turn in (("r", -0.1, -10.0), ("l", 0.1, -5.0)):
        hip = np.column_stack([1.2 * t, np.full_like(t, side_y), np.full_like(t, 0.9)])
        knee = hip + [0.0, 0.0, -0.45]
        ankle = knee + 0.4 * np.array([-np.sin(np.radians(30)), 0.0, -np.cos(np.radians(30))])
        a = np.radians(turn)  # yaw of the foot, positive towards +y (left)
        heel = ankle + [-0.05, 0.0, -0.07]
        toe = heel + 0.2 * np.array([np.cos(a), np.sin(a), 0.0])
        pts.update({f"hip_{s}": hip, f"knee_{s}": knee, f"ankle_{s}": ankle,
                    f"heel_{s}": heel, f"toe_{s}": toe})
    names = tuple(pts)
    return Motion(np.stack([pts[k] for k in names], axis=1), names, 100.0)


def test_feature_names_table_i():
    names = feature_names()
    assert len(names) == 30 == len(set(names))
    assert names[:6] == ("thigh_phix_l", "thigh_phix_r", "shank_phix_l", "shank_phix_r",
                         "foot_phix_l", "foot_phix_r")
    assert names[-6:] == ("knee_angle_l", "knee_angle_r", "ankle_angle_l", "ankle_angle_r",
                          "foot_progression_l", "foot_progression_r")


def test_analytic_pose():
    """Hand-computed: {H} is x̂_h = −y (right), ŷ_h = −z (down), ẑ_h = +x (forward)."""
    f = segment_angles(_pose(), floor_normal=(0.0, 0.0, 1.0))
    ankle_r = np.degrees(np.arccos(-np.sin(np.radians(30)) * np.cos(np.radians(10))))
    ankle_l = np.degrees(np.arccos(-np.sin(np.radians(30)) * np.cos(np.radians(5))))
    expected = {
        # vertical thigh: ⊥ x̂_h and ẑ_h, along ŷ_h, against the floor normal
        "thigh_phix_r": 90.0, "thigh_phiy_r": 0.0, "thigh_phiz_r": 90.0, "thigh_phif_r": 180.0,
        # shank (−sin 30°, 0, −cos 30°)
        "shank_phix_l": 90.0, "shank_phiy_l": 30.0, "shank_phiz_l": 120.0,
        "shank_phif_l": 150.0,
        # right foot (cos 10°, −sin 10°, 0): 10° from forward, towards x̂_h (right)
        "foot_phix_r": 80.0, "foot_phiy_r": 90.0, "foot_phiz_r": 10.0, "foot_phif_r": 90.0,
        # left foot (cos 5°, −sin 5°, 0): 5° towards the right, i.e. medial
        "foot_phix_l": 85.0, "foot_phiz_l": 5.0,
        "knee_angle_l": 30.0, "knee_angle_r": 30.0,
        "ankle_angle_r": ankle_r, "ankle_angle_l": ankle_l,
        "foot_progression_r": -10.0, "foot_progression_l": 5.0,
    }
    for name, value in expected.items():
        assert np.abs(f[name] - value).max() < 1e-9, name


def test_view_and_heading_invariance(trial):
    """The twin moved rigidly (a diagonal heading seen from a tilted camera) gives the
    same 30 features, with the floor fitted again in the new frame."""
    m = trial.motion
    Q = (rotations("z", np.array([np.radians(35)])) @ rotations("x", np.array([0.3])))[0]
    moved = m.transform(Q, np.array([1.0, -2.0, 0.5]), frame="camera")
    for level in (False, True):
        a = segment_angles(m, level_frame=level)
        b = segment_angles(moved, level_frame=level)
        assert np.abs(a.deg - b.deg).max() < 1e-6


def test_simulated_diagonal_walk_matches_straight(trial):
    """The twin walking at 40° heading (simulated, not rotated afterwards)."""
    diagonal = simulate_walk(heading_rad=np.radians(40), duration_s=4.0, start_xy=(1.0, 2.0))
    a, b = segment_angles(trial.motion), segment_angles(diagonal.motion)
    assert np.abs(a.deg - b.deg).max() < 1e-3  # measured 3e-5° (floor refit, closure)


def test_knee_angle_vs_twin_truth(trial):
    """The 3D thigh–shank angle is acos(cos flexion · cos knee adduction) on the twin's
    chain; with the twin's knee adduction (−2…5°) it stays within 0.2° of flexion."""
    f = segment_angles(trial.motion)
    for s in "lr":
        err = f[f"knee_angle_{s}"] - trial.angles[f"knee_flexion_{s}"]
        assert np.abs(err).max() < 0.3


def test_foot_progression_vs_twin(trial):
    """{H} turns with the pelvis: on a flat foot (|pitch| < 1°) the feature equals the
    foot's true progression (from the walking direction, +x) minus the pelvis' rotation
    (PiG, per side).  The residual, < 0.05°, is {H}'s transverse plane tilted by the
    pelvis' obliquity."""
    m = trial.motion
    f = segment_angles(m, level_frame=True)
    for s, sigma in (("l", -1.0), ("r", 1.0)):
        v = m[f"toe_{s}"] - m[f"heel_{s}"]
        true_fp = np.degrees(sigma * np.arctan2(v[:, 1], v[:, 0]))
        flat = np.abs(np.degrees(np.arcsin(v[:, 2] / np.linalg.norm(v, axis=1)))) < 1.0
        assert flat.sum() > 40
        err = f[f"foot_progression_{s}"] - (true_fp - trial.angles[f"pelvis_rotation_{s}"])
        assert np.abs(err[flat]).max() < 0.1


def test_missing_point_gives_nan_only_where_used():
    m = _pose(4)
    pos = m.positions.copy()
    pos[2, m.index("knee_r")] = np.nan
    f = segment_angles(Motion(pos, m.names, m.rate_hz), floor_normal=(0.0, 0.0, 1.0))
    assert np.isnan(f["thigh_phiy_r"][2]) and np.isnan(f["knee_angle_r"][2])
    assert np.isfinite(f["foot_phiz_r"]).all() and np.isfinite(f["thigh_phiy_r"][[0, 1, 3]]).all()


def test_bad_floor_normal():
    with pytest.raises(InvalidInput) as err:
        segment_angles(_pose(), floor_normal=(0.0, 1.0))
    assert err.value.field == "floor_normal"
