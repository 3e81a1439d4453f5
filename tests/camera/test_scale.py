"""Metric scale and floor frame from the marked rod, against the twin's truth (seed 002 §5.1.3)."""

import cv2
import numpy as np
import pytest

from gaitscope.camera.scale import RodScale, scale_rig, transform_rig, world_from_rod
from gaitscope.data import CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.sim.cameras import rod_views, stereo_rig

SPACING_M = (0.0, 0.25, 0.5, 0.75, 1.0)
K_UNITS_PER_M = 3.7          # the "unknown" factor of the arbitrary-unit rig


@pytest.fixture(scope="module")
def rig():
    return stereo_rig(rng=np.random.default_rng(5))


def _arbitrary_rig(rig, k):
    """The same cameras with every translation multiplied by ``k`` (world in units)."""
    return CameraRig(tuple(c.with_pose(c.R, c.t * k) for c in rig))


def _triangulate(rig_units, xy):
    """OpenCV's linear triangulation of ``xy (2, markers, 2)`` through cameras 0 and 1."""
    c0, c1 = rig_units.cameras[:2]
    n0, n1 = c0.undistort_points(xy[0]), c1.undistort_points(xy[1])
    P0, P1 = (np.hstack([c.R, c.t[:, None]]) for c in (c0, c1))
    X = cv2.triangulatePoints(P0, P1, n0.T.astype(float), n1.T.astype(float))
    return (X[:3] / X[3]).T


def _placements(rig, n, noise_px, pose="lying", seed=0):
    rng = np.random.default_rng(seed)
    return [rod_views(rig, marker_spacing_m=SPACING_M, pose=pose, noise_px=noise_px, rng=rng)
            for _ in range(n)]


def test_scale_recovered_from_triangulated_rod(rig):
    units = _arbitrary_rig(rig, K_UNITS_PER_M)
    views = _placements(rig, 3, noise_px=0.0)
    pts = np.stack([_triangulate(units, v.xy) for v in views])
    fit = RodScale(marker_spacing_m=SPACING_M).fit(pts)
    assert fit.scale_ * K_UNITS_PER_M == pytest.approx(1.0, rel=1e-3)   # stated: 0.1 %
    assert fit.scale_ * K_UNITS_PER_M == pytest.approx(1.0, abs=1e-7)   # measured ~1e-9
    assert fit.rms_m_ < 1e-6
    truth_dir = np.stack([v.points_m[-1] - v.points_m[0] for v in views])
    np.testing.assert_allclose(fit.direction_, truth_dir, atol=1e-7)
    # a single view (markers, 3) works too
    one = RodScale(marker_spacing_m=SPACING_M).fit(pts[0])
    assert one.scale_ == pytest.approx(fit.scale_, rel=1e-7)


def test_scale_with_pixel_noise(rig):
    units = _arbitrary_rig(rig, K_UNITS_PER_M)
    views = _placements(rig, 12, noise_px=0.3, seed=1)
    pts = np.stack([_triangulate(units, v.xy) for v in views])
    fit = RodScale(marker_spacing_m=SPACING_M).fit(pts)
    # 0.3 px noise at 3 m with a 0.5 m baseline: 0.09 % RMS over 30 seeds with 12
    # placements (max 0.21 %); the bound is 3.4 × that RMS
    assert fit.scale_ * K_UNITS_PER_M == pytest.approx(1.0, rel=3e-3)
    assert 2e-3 < fit.rms_m_ < 2e-2    # depth scatter Z² σ / (f B) ≈ 9 · 0.3 / 350 ≈ 8 mm
    assert fit.residuals_m_.shape == (12, 5)


def test_missing_markers_are_left_out(rig):
    units = _arbitrary_rig(rig, K_UNITS_PER_M)
    pts = np.stack([_triangulate(units, v.xy) for v in _placements(rig, 2, 0.0, seed=2)])
    pts[0, 2] = np.nan
    fit = RodScale(marker_spacing_m=SPACING_M).fit(pts)
    assert fit.scale_ * K_UNITS_PER_M == pytest.approx(1.0, abs=1e-7)
    assert np.isnan(fit.residuals_m_[0, 2]) and np.isfinite(fit.residuals_m_[1]).all()


def test_floor_frame_puts_rod_on_z0_and_rig_follows(rig):
    units = _arbitrary_rig(rig, K_UNITS_PER_M)
    views = _placements(rig, 3, noise_px=0.0, seed=3)
    pts = np.stack([_triangulate(units, v.xy) for v in views])
    scale = RodScale(marker_spacing_m=SPACING_M).fit(pts).scale_
    metric = scale_rig(units, scale)
    pts_m = pts * scale
    R, t = world_from_rod(pts_m[0], floor_points=pts_m[1:].reshape(-1, 3),
                          above=metric.cameras[0].center)
    world = pts_m @ R.T + t
    np.testing.assert_allclose(world[..., 2], 0.0, atol=1e-6)       # every rod on z = 0
    np.testing.assert_allclose(world[0, 0], 0.0, atol=1e-9)         # origin: first marker
    np.testing.assert_allclose(world[0, :, 0], SPACING_M, atol=1e-6)  # x along the rod
    np.testing.assert_allclose(world[0, :, 1], 0.0, atol=1e-6)
    np.testing.assert_allclose(R @ [0, 0, 1], [0, 0, 1], atol=1e-6)  # the lab's up
    assert np.linalg.det(R) == pytest.approx(1.0)
    # the transformed, metric rig sees the world points at the original pixels
    moved = transform_rig(metric, R, t)
    for c, cam in enumerate(moved):
        np.testing.assert_allclose(cam.project(world[0]), views[0].truth_xy[c], atol=1e-6)
    assert moved.cameras[0].center[2] == pytest.approx(rig.cameras[0].center[2] - 0.02,
                                                       abs=1e-6)     # rod centres 2 cm up


def test_floor_frame_from_one_rod_and_the_vertical(rig):
    units = _arbitrary_rig(rig, K_UNITS_PER_M)
    lying = _triangulate(units, _placements(rig, 1, 0.0, seed=4)[0].xy)
    standing = _triangulate(units, _placements(rig, 1, 0.0, pose="standing", seed=4)[0].xy)
    R, t = world_from_rod(lying, up=standing[-1] - standing[0])
    world = lying @ R.T + t
    np.testing.assert_allclose(world[:, 2], 0.0, atol=1e-6)
    np.testing.assert_allclose(R @ [0, 0, 1], [0, 0, 1], atol=1e-6)


def test_scale_rig_and_transform_rig_conventions(rig):
    X = np.array([[1.5, 0.2, 0.9], [2.4, -0.3, 0.1]])
    k = 2.5
    scaled = scale_rig(rig, k)
    np.testing.assert_allclose(scaled.project(X * k), rig.project(X), atol=1e-9)
    np.testing.assert_allclose(scaled.cameras[1].center, rig.cameras[1].center * k, atol=1e-12)
    ang = np.deg2rad(30)
    R = np.array([[np.cos(ang), -np.sin(ang), 0], [np.sin(ang), np.cos(ang), 0], [0, 0, 1]])
    t = np.array([0.3, -1.0, 0.5])
    moved = transform_rig(rig, R, t)
    np.testing.assert_allclose(moved.project(X @ R.T + t), rig.project(X), atol=1e-9)


def test_bad_inputs(rig):
    with pytest.raises(InvalidInput, match="expected 5 markers"):
        RodScale(marker_spacing_m=SPACING_M).fit(np.zeros((2, 4, 3)))
    with pytest.raises(InvalidInput, match="marker_spacing_m"):
        RodScale(marker_spacing_m=(0.3,)).fit(np.zeros((1, 3)))
    with pytest.raises(InvalidInput, match="view 0"):
        RodScale(marker_spacing_m=SPACING_M).fit(np.full((5, 3), np.nan))
    rod = np.outer(SPACING_M, [1.0, 0.0, 0.0])
    with pytest.raises(InvalidInput, match="floor is undetermined"):
        world_from_rod(rod)
    with pytest.raises(InvalidInput, match="floor is undetermined"):
        world_from_rod(rod, floor_points=rod + 1e-4)             # still (nearly) on the line
    with pytest.raises(InvalidInput, match="parallel"):
        world_from_rod(rod, up=[2.0, 0.0, 0.0])
    with pytest.raises(InvalidInput, match="up from down"):
        world_from_rod(rod, floor_points=[[0.0, 1.0, 0.0]])      # origin on the floor
    with pytest.raises(InvalidInput, match="scale"):
        scale_rig(rig, -1.0)
    with pytest.raises(InvalidInput, match="rotation"):
        transform_rig(rig, np.eye(3) * 2, np.zeros(3))
