"""Rendered calibration targets: OpenCV finds their corners where the truth says, and
calibrating on them recovers the camera that rendered them."""

import cv2
import numpy as np
import pytest

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput
from gaitscope.sim.targets import (
    ViewSettings,
    charuco_target,
    charuco_views,
    checkerboard_target,
    checkerboard_views,
    sample_board_pose,
)

PATTERN = (9, 6)
SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-5)
# a webcam like seed 002's left camera (Table 5.1), at 640 × 480, with barrel distortion
K = np.array([[702.1, 0.0, 334.5], [0.0, 703.4, 246.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.20, 0.10, 0.001, -0.0005, 0.0])


@pytest.fixture(scope="module")
def camera():
    return Camera("webcam", (640, 480), K, DIST, np.eye(3), np.zeros(3))


@pytest.fixture(scope="module")
def views(camera):
    return checkerboard_views(camera, inner_corners=PATTERN, square_m=0.025, n_views=15,
                              rng=np.random.default_rng(11), settings=ViewSettings(noise_sd=1.0))


def refined_corners(image: np.ndarray) -> np.ndarray:
    found, corners = cv2.findChessboardCorners(image, PATTERN)
    assert found
    return cv2.cornerSubPix(image, corners, (5, 5), (-1, -1), SUBPIX).reshape(-1, 2)


def match(found_px: np.ndarray, true_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the nearest true corner of each found one, and the distance to it."""
    d = np.linalg.norm(found_px[:, None] - true_px[None], axis=-1)
    return d.argmin(axis=1), d.min(axis=1)


def test_views_hold_valid_poses_and_their_projected_corners(camera, views):
    target = checkerboard_target(PATTERN, 0.025)
    assert len(views) == 15
    for image, corners_px, R, t in views:
        assert image.shape == (480, 640) and image.dtype == np.uint8
        tilt_deg = np.degrees(np.arccos(R[2, 2]))                  # normal vs optical axis
        assert tilt_deg <= 45.0 + 1e-9
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(corners_px, camera.project(target.corners_m @ R.T + t),
                                   atol=1e-12)
        outline = camera.project(target.outline_m() @ R.T + t)
        assert (outline >= 7.5).all() and (outline <= [631.5, 471.5]).all()  # 8 px margin


def test_subpixel_corners_are_within_a_tenth_of_a_pixel(views):
    worst = 0.0
    for view in views:
        idx, err = match(refined_corners(view.image), view.corners_px)
        assert len(set(idx.tolist())) == view.corners_px.shape[0]     # every corner, once
        worst = max(worst, err.max())
    assert worst < 0.1


def test_calibration_recovers_the_rendering_camera(views):
    target = checkerboard_target(PATTERN, 0.025)
    obj, img = [], []
    for view in views:
        found = refined_corners(view.image)
        idx, _ = match(found, view.corners_px)
        obj.append(target.corners_m[idx].astype(np.float32))
        img.append(found.astype(np.float32))
    rms, K_est, dist_est, _, _ = cv2.calibrateCamera(obj, img, (640, 480), None, None)
    assert rms < 0.1
    for est, true in ((K_est[0, 0], K[0, 0]), (K_est[1, 1], K[1, 1]), (K_est[0, 2], K[0, 2]),
                      (K_est[1, 2], K[1, 2])):
        assert est == pytest.approx(true, rel=0.01)
    assert dist_est.ravel()[0] == pytest.approx(DIST[0], abs=0.02)


def test_charuco_corners_are_found_with_their_ids(camera):
    target = charuco_target((7, 5), 0.04, 0.03)
    detector = cv2.aruco.CharucoDetector(target.board)
    found_ok, total, wrong = 0, 0, 0
    for image, corners_px, ids, _, _ in charuco_views(
            camera, n_views=6, rng=np.random.default_rng(12),
            settings=ViewSettings(fill=(0.5, 0.8), max_tilt_deg=40.0, noise_sd=1.0)):
        np.testing.assert_array_equal(ids, np.arange(24))
        total += ids.size
        c, i, _, _ = detector.detectBoard(image)
        if i is None:
            continue
        err = np.linalg.norm(c.reshape(-1, 2) - corners_px[i.ravel()], axis=1)
        found_ok += int((err < 0.2).sum())
        wrong += int((err > 2.0).sum())                            # a wrong id lands a square off
    assert wrong == 0
    assert found_ok / total >= 0.9


def test_skewed_tangential_camera_is_rendered_through_its_full_model():
    # OpenCV's own projection ignores skew; the renderer must not
    K_skew = np.array([[650.0, 650.0 * 0.02, 310.0], [0.0, 640.0, 250.0], [0.0, 0.0, 1.0]])
    cam = Camera("skewed", (640, 480), K_skew, [0.1, -0.05, 0.004, -0.003, 0.0], np.eye(3),
                 np.zeros(3))
    for view in checkerboard_views(cam, n_views=2, rng=np.random.default_rng(13),
                                   settings=ViewSettings(noise_sd=1.0)):
        _, err = match(refined_corners(view.image), view.corners_px)
        assert err.max() < 0.1


def test_same_seed_same_views(camera):
    settings = ViewSettings(supersample=2)
    a = checkerboard_views(camera, n_views=2, rng=np.random.default_rng(14), settings=settings)
    b = checkerboard_views(camera, n_views=2, rng=np.random.default_rng(14), settings=settings)
    c = checkerboard_views(camera, n_views=1, rng=np.random.default_rng(15), settings=settings)
    for va, vb in zip(a, b, strict=True):
        for x, y in zip(va, vb, strict=True):
            np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0].image, c[0].image)


def test_impossible_or_bad_requests_raise_invalid_input(camera):
    huge = checkerboard_target((9, 6), 0.5)                         # a 5 m board
    with pytest.raises(InvalidInput):
        sample_board_pose(camera, huge, rng=np.random.default_rng(0),
                          settings=ViewSettings(fill=(3.0, 3.0)), max_tries=20)
    with pytest.raises(InvalidInput):
        checkerboard_views(camera, n_views=1, rng=0)
    with pytest.raises(InvalidInput):
        checkerboard_views(camera, inner_corners=(1, 6), n_views=1, rng=np.random.default_rng(0))
    with pytest.raises(InvalidInput):
        charuco_views(camera, dictionary="DICT_NOPE", n_views=1, rng=np.random.default_rng(0))
    with pytest.raises(InvalidInput):
        checkerboard_views(camera, n_views=1, rng=np.random.default_rng(0),
                           settings=ViewSettings(supersample=0))
