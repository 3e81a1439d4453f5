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
    """Points spread over 2 m × 3 m of the plane ``normal · x = offset``."""
    u = np.cross(normal, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    uv = rng.uniform([-1.0, -1.5], [1.0, 1.5], size=(n, 2))
    p = offset * normal + uv[:, :1] * u + uv[:, 1:] * v
    return p + rng.normal(0.0, noise_m, size=p.shape)


def _tilted_normal():
    n = np.array([np.sin(np.radians(12)) * np.cos(0.4), np.sin(np.radians(12)) * np.sin(0.4),
                  np.cos(np.radians(12))])
    return n / np.linalg.norm(n)


def _angle_deg(a, b):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


def test_fit_floor_noiseless_tilted_plane_with_outliers():
    rng = np.random.default_rng(1)
    normal, offset = _tilted_normal(), -0.35
    p = _plane_points(rng, normal, offset, 300)
    outliers = p[:60] + rng.uniform(0.05, 0.8, size=(60, 1)) * normal  # 20 % above the floor
    n, d = fit_floor(np.vstack([p, outliers]))
    assert _angle_deg(n, normal) < 1e-6
    assert abs(d - offset) < 1e-6


def test_fit_floor_2mm_noise():
    rng = np.random.default_rng(2)
    normal, offset = _tilted_normal(), 0.8
    n, d = fit_floor(_plane_points(rng, normal, offset, 2000, noise_m=0.002))
    assert _angle_deg(n, normal) < 0.1
    assert abs(d - offset) < 0.001


def test_fit_floor_orients_normal_and_ignores_nan():
    rng = np.random.default_rng(3)
    p = _plane_points(rng, np.array([0.0, 0.0, 1.0]), 0.0, 50)
    p[5] = np.nan
    n, _ = fit_floor(p, up=(0.0, 0.0, -1.0))
    assert n[2] == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize("points", [np.zeros((5, 2)), np.full((4, 3), np.nan),
                                    np.outer(np.arange(5.0), [1.0, 2.0, 3.0])])
def test_fit_floor_rejects_bad_points(points):
    with pytest.raises(InvalidInput) as err:
        fit_floor(points)
    assert err.value.field == "points"


def test_floor_from_feet_on_twin(trial):
    n, d = floor_from_feet(trial.motion)
    assert _angle_deg(n, np.array([0.0, 0.0, 1.0])) < 0.01  # measured 1e-4°
    assert abs(d) < 1e-4                                    # measured < 1e-6 m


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
