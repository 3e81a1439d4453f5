"""Floor fit, body frame {H} (seed 001, eq. (2)) and canonical transform (eq. (1))."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.frames import (
    body_frame,
    canonical_transform,
    fit_floor,
    floor_from_feet,
    to_body_frame,
)
from gaitscope.sim import walk
from gaitscope.sim.walking import rotations


@pytest.fixture(scope="module")
def trial():
    return walk()


def _plane_points(rng, normal, offset, n, noise_m=0.0):
    """Points spread over 2 m × 3 m of the plane ``normal · x + offset = 0``."""
    u = np.cross(normal, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    uv = rng.uniform([-1.0, -1.5], [1.0, 1.5], size=(n, 2))
    p = -offset * normal + uv[:, :1] * u + uv[:, 1:] * v
    return p + rng.normal(0.0, noise_m, size=p.shape)


def _tilted_normal():
    n = np.array([np.sin(np.radians(12)) * np.cos(0.4), np.sin(np.radians(12)) * np.sin(0.4),
                  np.cos(np.radians(12))])
    return n / np.linalg.norm(n)


def _angle_deg(a, b):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


def test_fit_floor_noiseless_tilted_plane_with_outliers():
    rng = np.random.default_rng(1)
    normal, offset = _tilted_normal(), 0.35           # the origin 0.35 m above the floor
    p = _plane_points(rng, normal, offset, 300)
    outliers = p[:60] + rng.uniform(0.05, 0.8, size=(60, 1)) * normal  # 20 % above the floor
    plane = fit_floor(np.vstack([p, outliers]))
    assert _angle_deg(plane.normal, normal) < 1e-6
    assert abs(plane.offset_m - offset) < 1e-9
    assert plane.n_inliers == 300
    # n · x + d is the height above the floor: exact for the outliers
    np.testing.assert_allclose(outliers @ plane.normal + plane.offset_m,
                               (outliers - p[:60]) @ normal, atol=1e-9)


def test_fit_floor_2mm_noise_with_outliers_and_either_up_convention():
    rng = np.random.default_rng(2)
    normal, offset = _tilted_normal(), -0.8
    p = _plane_points(rng, normal, offset, 2000, noise_m=0.002)
    junk = rng.uniform(-1.5, 1.5, size=(500, 3)) + 0.5 * normal   # 20 % clutter above
    plane = fit_floor(np.vstack([p, junk]))
    assert _angle_deg(plane.normal, normal) < 0.1       # measured 0.01°
    assert abs(plane.offset_m - offset) < 0.001         # measured 0.1 mm
    flipped = fit_floor(np.vstack([p, junk]), up=-normal, max_tilt_deg=None)
    np.testing.assert_allclose(flipped.normal, -plane.normal, atol=1e-12)
    assert flipped.offset_m == pytest.approx(-plane.offset_m, abs=1e-12)


def test_fit_floor_is_the_lowest_large_plane():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-2, 2, (3000, 2))
    floor = np.column_stack([xy[:1500], 0.004 * rng.standard_normal(1500)])
    ceiling = np.column_stack([xy[1500:], 2.6 + 0.004 * rng.standard_normal(1500)])
    table = np.column_stack([rng.uniform(0, 1, (400, 2)), np.full(400, 0.75)])
    wall = np.column_stack([np.full(800, 2.0), rng.uniform(-2, 2, 800),
                            rng.uniform(0, 2.6, 800)])
    plane = fit_floor(np.vstack([ceiling, table, floor, wall]))
    assert _angle_deg(plane.normal, np.array([0.0, 0.0, 1.0])) < 0.5   # truth (0, 0, 1)
    assert abs(plane.offset_m) < 0.003                                 # truth z = 0
    assert 1400 <= plane.n_inliers <= 1520
    # seen from an upright camera 1.2 m above the floor (y down): offset = the height
    R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # world → camera
    cam = (np.vstack([ceiling, table, floor, wall]) - [0.0, 0.0, 1.2]) @ R.T
    seen = fit_floor(cam, up=(0.0, -1.0, 0.0))
    assert _angle_deg(seen.normal, np.array([0.0, -1.0, 0.0])) < 0.5
    assert seen.offset_m == pytest.approx(1.2, abs=0.003)


def test_fit_floor_finds_no_floor_as_nan_and_ignores_nan_rows():
    rng = np.random.default_rng(3)
    p = _plane_points(rng, np.array([0.0, 0.0, 1.0]), 0.0, 60)
    p[5] = np.nan
    plane = fit_floor(p, up=(0.0, 0.0, -1.0))
    assert plane.normal[2] == pytest.approx(-1.0, abs=1e-12) and plane.n_inliers == 59
    wall = np.column_stack([np.full(800, 2.0), rng.uniform(-2, 2, (800, 2))])
    for points in (wall, p[:40], np.full((100, 3), np.nan),
                   np.outer(np.arange(60.0), [1.0, 2.0, 3.0])):     # tilted, few, none, a line
        none = fit_floor(points)
        assert np.isnan(none.normal).all() and np.isnan(none.offset_m) and none.n_inliers == 0


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"points": np.zeros((5, 2))}, "points"), ({"threshold_m": 0.0}, "threshold_m"),
    ({"min_inliers": 2}, "min_inliers"), ({"large_fraction": 0.0}, "large_fraction"),
    ({"up": (0.0, 0.0, 0.0)}, "up"), ({"n_iterations": 0}, "n_iterations")])
def test_fit_floor_rejects_bad_arguments(kwargs, field):
    args = {"points": np.zeros((60, 3))} | kwargs
    with pytest.raises(InvalidInput) as err:
        fit_floor(args.pop("points"), **args)
    assert err.value.field == field


def test_floor_from_feet_on_twin(trial):
    plane = floor_from_feet(trial.motion)
    assert _angle_deg(plane.normal, np.array([0.0, 0.0, 1.0])) < 0.01  # measured 1e-4°
    assert abs(plane.offset_m) < 1e-4                                   # measured < 1e-6 m
    lifted = trial.motion.transform(np.eye(3), np.array([0.0, 0.0, 0.25]))
    assert floor_from_feet(lifted).offset_m == pytest.approx(-0.25, abs=1e-4)


def test_body_frame_orthonormal_and_along_hips(trial):
    m = trial.motion
    for normal in (None, (0.0, 0.0, 1.0)):
        R, origin = body_frame(m, floor_normal=normal)
        assert np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max() < 1e-9
        assert np.abs(np.linalg.det(R) - 1.0).max() < 1e-9
        hip_axis = m["hip_r"] - m["hip_l"]
        hip_axis /= np.linalg.norm(hip_axis, axis=1, keepdims=True)
        assert np.abs(R[:, :, 0] - hip_axis).max() < 1e-12
        assert np.abs(origin - 0.5 * (m["hip_l"] + m["hip_r"])).max() < 1e-12
        assert (R[:, 0, 2] > 0.9).all()  # z_h forward: the twin walks along +x


def test_level_body_frame_matches_twin_pelvis(trial):
    """Level walk: −ŷ_h is the floor normal up to the pelvis' obliquity, ẑ_h's yaw is
    minus the pelvis rotation (PiG left side), and x̂_h's rise is minus the obliquity."""
    R, _ = body_frame(trial.motion, floor_normal=(0.0, 0.0, 1.0))
    x, y, z = R[:, :, 0], R[:, :, 1], R[:, :, 2]
    obliquity = trial.angles["pelvis_obliquity_l"]
    assert np.abs(z[:, 2]).max() < 1e-9
    tilt_of_y = np.degrees(np.arccos(np.clip(-y[:, 2], -1, 1)))
    assert np.abs(tilt_of_y - np.abs(obliquity)).max() < 1e-6
    yaw = np.degrees(np.arctan2(z[:, 1], z[:, 0]))
    assert np.abs(yaw + trial.angles["pelvis_rotation_l"]).max() < 1e-9
    assert np.abs(np.degrees(np.arcsin(x[:, 2])) + obliquity).max() < 1e-9


def test_velocity_body_frame_follows_pelvis_travel(trial):
    m = trial.motion
    R, origin = body_frame(m)
    d = np.diff(origin, axis=0)
    v2 = np.vstack([d[:1], d])  # backward difference; frame 0 reuses the first one
    v2 /= np.linalg.norm(v2, axis=1, keepdims=True)
    x = R[:, :, 0]
    assert np.abs(np.einsum("fj,fj->f", R[:, :, 1], v2)).max() < 1e-12  # ŷ_h ⊥ V2
    perp = v2 - np.einsum("fj,fj->f", v2, x)[:, None] * x  # ẑ_h = V2 made ⊥ x̂_h
    perp /= np.linalg.norm(perp, axis=1, keepdims=True)
    assert np.abs(R[:, :, 2] - perp).max() < 1e-9


def test_to_body_frame_is_view_invariant(trial):
    m = trial.motion
    Q = (rotations("z", np.array([2.1])) @ rotations("x", np.array([-0.4])))[0]
    moved = m.transform(Q, np.array([3.0, -1.0, 0.7]), frame="camera")
    a, b = to_body_frame(m), to_body_frame(moved)
    assert a.frame == "body"
    assert np.abs(a.positions - b.positions).max() < 1e-9
    half = 0.5 * np.linalg.norm(m["hip_r"] - m["hip_l"], axis=1)
    assert np.abs(a["hip_r"] - half[:, None] * [1.0, 0.0, 0.0]).max() < 1e-12
    assert (a["knee_r"][:, 1] > 0.3).all()  # knees below the pelvis: ŷ_h down


def test_canonical_transform_eq1(trial):
    m = trial.motion
    Q = rotations("y", np.array([0.5]))[0]
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = Q, [0.1, 0.2, 0.3]
    out = canonical_transform(m, T)
    assert out.frame == "world"
    assert np.abs(out.positions - (m.positions @ Q.T + [0.1, 0.2, 0.3])).max() < 1e-12
    with pytest.raises(InvalidInput) as err:
        canonical_transform(m, 2 * T)
    assert err.value.field == "T"


def test_body_frame_errors():
    m = Motion(np.zeros((1, 2, 3)), ("hip_l", "hip_r"), 100.0)
    with pytest.raises(InvalidInput) as err:
        body_frame(m)
    assert err.value.field == "positions"
    with pytest.raises(InvalidInput) as err:
        body_frame(m, floor_normal=(0.0, 0.0, 0.0))
    assert err.value.field == "floor_normal"
    with pytest.raises(InvalidInput) as err:
        body_frame(m, pelvis_points=("hip_l", "knee_l"))
    assert err.value.field == "names"


def test_rotation_onto_z_is_the_smallest_turn():
    from gaitscope.kinematics.frames import rotation_onto_z

    up = np.array([0.3, -0.2, 0.9])
    R, angle = rotation_onto_z(up)
    np.testing.assert_allclose(R @ (up / np.linalg.norm(up)), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert angle == pytest.approx(np.arccos(0.9 / np.linalg.norm(up)), abs=1e-12)
    axis = np.cross(up, [0, 0, 1.0])
    np.testing.assert_allclose(R @ axis, axis, atol=1e-12)      # turns about up × z
    np.testing.assert_allclose(rotation_onto_z([0, 0, 2.0])[0], np.eye(3))
    R_down, a_down = rotation_onto_z([0, 0, -1.0])
    np.testing.assert_allclose(R_down @ [0, 0, -1.0], [0, 0, 1], atol=1e-12)
    assert a_down == pytest.approx(np.pi)
