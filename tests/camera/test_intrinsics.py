"""Intrinsic calibration on the twin's rendered boards recovers the camera that
rendered them, rejects bad views, and reports honest (3 σ) uncertainties."""

import cv2
import numpy as np
import pytest

from gaitscope.camera.intrinsics import (
    PARAMETER_NAMES,
    IntrinsicCalibration,
    calibration_report,
)
from gaitscope.data import Camera
from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.io.video import write_image_sequence, write_video
from gaitscope.sim.targets import charuco_views, checkerboard_views

# a 640 × 480 webcam like seed 002's (fc ≈ 700 px) with mild barrel distortion
K = np.array([[700.0, 0.0, 322.0], [0.0, 702.0, 238.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.15, 0.05, 0.0008, -0.0005, 0.0])
TRUTH = dict(zip(PARAMETER_NAMES, (700.0, 702.0, 322.0, 238.0, *DIST), strict=True))
N_VIEWS = 15


@pytest.fixture(scope="module")
def camera():
    return Camera("webcam", (640, 480), K, DIST, np.eye(3), np.zeros(3))


@pytest.fixture(scope="module")
def views(camera):
    return checkerboard_views(camera, n_views=N_VIEWS, rng=np.random.default_rng(7))


@pytest.fixture(scope="module")
def images(views):
    """The 15 views, then a random image (index 15) and a strongly blurred view (16)."""
    noise = np.random.default_rng(0).integers(0, 256, (480, 640), dtype=np.uint8)
    blurred = cv2.GaussianBlur(views[0].image, (0, 0), 3.0)
    return [v.image for v in views] + [noise, blurred]


@pytest.fixture(scope="module")
def result(images):
    return IntrinsicCalibration().calibrate(images, name="webcam")


def estimate(cal: IntrinsicCalibration) -> dict[str, float]:
    cam = cal.camera_
    values = (cam.K[0, 0], cam.K[1, 1], cam.K[0, 2], cam.K[1, 2], *cam.dist)
    return dict(zip(PARAMETER_NAMES, values, strict=True))


def assert_recovers(cal: IntrinsicCalibration, *, rel: float = 0.005, k1_abs: float = 0.02):
    est = estimate(cal)
    for key in ("fx", "fy", "cx", "cy"):
        assert est[key] == pytest.approx(TRUTH[key], rel=rel), key
    assert est["k1"] == pytest.approx(TRUTH["k1"], abs=k1_abs)


def test_clone_copies_the_parameters_not_the_fit(result):
    cal = IntrinsicCalibration("charuco", (7, 5), 0.03, marker_m=0.02, dictionary="DICT_5X5_50",
                               max_view_error_px=2.0, min_views=4, min_corners=6,
                               soft_edge_ratio=2.0, fix_k3=False, video_views=9)
    assert vars(cal.clone()) == vars(cal)
    twin = result.clone()
    assert not [k for k in vars(twin) if k.endswith("_")]
    # refitted on the views the original kept, the clone finds the same camera
    refit = twin.calibrate_corners(result.corners_px_, size=(640, 480), name="webcam")
    assert refit.rms_px_ == pytest.approx(result.rms_px_, rel=1e-9)
    np.testing.assert_allclose(refit.camera_.K, result.camera_.K, rtol=1e-9)


def test_checkerboard_views_recover_the_camera(result, views):
    assert_recovers(result)                               # fx … cy within 0.5 %, k1 ± 0.02
    assert result.rms_px_ < 0.3
    assert result.camera_.name == "webcam" and result.camera_.size == (640, 480)
    np.testing.assert_array_equal(result.camera_.R, np.eye(3))
    np.testing.assert_array_equal(result.used_views_, np.arange(N_VIEWS))
    assert result.per_view_error_px_.shape == (N_VIEWS,)
    assert (result.per_view_error_px_ < 0.3).all()
    # board poses: distances to the truth within 1 % (corner order may be 180° turned,
    # which moves the origin, so compare the board centre)
    centre_m = np.array([4 * 0.025, 2.5 * 0.025, 0.0])
    for R, t, view in zip(result.board_R_, result.board_t_m_, views, strict=True):
        est = R @ centre_m + t if np.dot(R[:, 2], view.R[:, 2]) > 0 else None
        assert est is not None                                  # same board normal
        np.testing.assert_allclose(np.linalg.norm(est), np.linalg.norm(view.R @ centre_m
                                                                       + view.t), rtol=0.01)


def test_a_random_image_is_rejected_and_a_blurred_view_set_aside_with_reasons(result):
    # 15 sharp views suffice, so the soft one (blurred by 3 px) is not needed
    assert set(result.rejected_views_) == {15, 16}
    assert result.rejected_views_[15] == "no board found"
    assert result.rejected_views_[16].startswith("soft: edges")
    assert result.views_found_ == 16 and result.soft_views_.size == 0
    # its edges (Gaussian σ = 3 px over the rendered σ = 1 px: √10 ≈ 3.2 × as wide)
    assert 2.0 < result.edge_ratio_[16] < 4.0
    assert np.nanmax(result.edge_ratio_[:15]) < 1.5


def test_a_view_with_shuffled_corners_is_rejected_after_a_first_fit(views):
    rng = np.random.default_rng(3)
    corners = [v.corners_px + rng.normal(0.0, 0.05, v.corners_px.shape) for v in views]
    corners[4] = corners[4][rng.permutation(len(corners[4]))]
    corners[9] = None
    cal = IntrinsicCalibration().calibrate_corners(corners, size=(640, 480))
    assert set(cal.rejected_views_) == {4, 9}
    assert cal.rejected_views_[4].startswith("reprojection error")
    assert cal.rejected_views_[9] == "no board found"
    assert_recovers(cal)
    # OpenCV's RMS is of the 2-D error: the added noise's 0.05 √2 px, less the fit's dof
    assert cal.rms_px_ == pytest.approx(0.05 * np.sqrt(2), rel=0.1)


def test_uncertainty_shrinks_with_more_views_and_covers_the_truth(result, images):
    few = IntrinsicCalibration().calibrate(images[:6])
    assert few.used_views_.size == 6
    for cal in (few, result):
        est = estimate(cal)
        for key in PARAMETER_NAMES[:8]:
            assert abs(est[key] - TRUTH[key]) <= cal.uncertainty_[key], key   # within ± 3σ
        assert cal.uncertainty_["k3"] == 0.0                                   # k3 fixed
    for key in PARAMETER_NAMES[:8]:
        assert result.uncertainty_[key] < 0.75 * few.uncertainty_[key], key
    # fx ± like seed 002's toolbox output, but far tighter on a clean rendered board
    assert 0.1 < result.uncertainty_["fx"] < 5.0


def test_charuco_board_calibrates(camera):
    views = charuco_views(camera, n_views=10, rng=np.random.default_rng(8))
    cal = IntrinsicCalibration("charuco", (6, 4), 0.04, marker_m=0.03).calibrate(
        [v.image for v in views])
    found = sum(len(c) for c in cal.corners_px_)
    total = sum(len(v.ids) for v in views)
    assert cal.used_views_.size == 10
    assert found >= 0.9 * total
    assert_recovers(cal)
    assert cal.rms_px_ < 0.3
    # the same views from known corners: every other corner of each view, by id
    ids = [v.ids[::2] for v in views]
    known = IntrinsicCalibration("charuco", (6, 4), 0.04, marker_m=0.03).calibrate_corners(
        [v.corners_px[i] for v, i in zip(views, ids, strict=True)], size=(640, 480), ids=ids)
    assert_recovers(known, rel=1e-4, k1_abs=1e-4)                    # exact corners
    assert known.rms_px_ < 1e-3


def test_video_calibrates_through_view_selection(tmp_path, views):
    # each view held for 3 frames, a blank frame between views: 15 · 4 = 60 frames
    blank = np.full((480, 640), 128, np.uint8)
    frames = np.stack([f for v in views for f in (v.image, v.image, v.image, blank)])
    path = tmp_path / "board.avi"
    write_video(path, frames, 30.0)
    cal = IntrinsicCalibration(video_views=10).calibrate(path)
    view_of = cal.used_views_ // 4
    assert cal.used_views_.size == 10
    assert len(set(view_of.tolist())) == 10                       # no repeated view
    assert (cal.used_views_ % 4 != 3).all()                       # no blank frame
    assert sum(r == "no board found" for r in cal.rejected_views_.values()) == 15
    assert_recovers(cal, rel=0.01)                               # MJPEG: within 1 %
    assert cal.rms_px_ < 0.3
    picked = IntrinsicCalibration().select_views(iter(frames[:16]), n=3)
    assert len(set((picked // 4).tolist())) == 3 and (picked % 4 != 3).all()


def test_report_summarises_the_calibration(result):
    rep = calibration_report(result, grid=(8, 6))
    assert rep["views_used"] == N_VIEWS and rep["rms_px"] == result.rms_px_
    assert list(rep["per_view_error_px"]) == list(range(N_VIEWS))
    assert rep["rejected_views"] == result.rejected_views_
    assert rep["parameters"]["fx"] == pytest.approx(700.0, rel=0.005)
    assert rep["uncertainty"] == result.uncertainty_ and rep["uncertainty_sigmas"] == 3.0
    pts = np.concatenate(result.corners_px_)
    hist, _, _ = np.histogram2d(pts[:, 0], pts[:, 1], bins=(8, 6),
                                range=((-0.5, 639.5), (-0.5, 479.5)))
    assert rep["coverage"] == pytest.approx((hist > 0).mean())
    assert 0.3 < rep["coverage"] <= 1.0


def test_no_board_anywhere_raises_naming_the_source(tmp_path):
    rng = np.random.default_rng(1)
    noise = rng.integers(0, 256, (3, 120, 160), dtype=np.uint8)
    with pytest.raises(CalibrationError, match="images: no checkerboard board .* any of the 3"):
        IntrinsicCalibration().calibrate(noise)
    folder = tmp_path / "frames"
    write_image_sequence(folder, noise)
    with pytest.raises(CalibrationError, match=f"{folder}: no checkerboard"):
        IntrinsicCalibration().calibrate(folder)


def test_too_few_views_still_calibrate_with_a_warning(images):
    cal = IntrinsicCalibration().calibrate(images[:4] + [images[15]], name="webcam")
    assert cal.used_views_.tolist() == [0, 1, 2, 3] and cal.fixed_ == ("k3",)
    assert_recovers(cal)                                  # fx … cy within 0.5 %, k1 ± 0.02
    rep = calibration_report(cal)
    assert rep["views_found"] == 4 and rep["fixed_parameters"] == ["k3"]
    assert len(rep["warnings"]) == 1 and rep["warnings"][0].startswith(
        "webcam: weak calibration set: 4 board views used (6 or more recommended; the "
        "board was found in 4 of 5)")


def test_bad_parameters_and_inputs_raise_invalid_input(images):
    with pytest.raises(InvalidInput, match="board"):
        IntrinsicCalibration(board="circles").calibrate(images)
    with pytest.raises(InvalidInput, match="min_views"):
        IntrinsicCalibration(min_views=2).calibrate(images)
    with pytest.raises(InvalidInput, match="size"):
        IntrinsicCalibration().calibrate(images, size=(320, 240))
    with pytest.raises(InvalidInput, match="uint8"):
        IntrinsicCalibration().calibrate([np.zeros((48, 64), float)])
    with pytest.raises(InvalidInput, match="fitted"):
        calibration_report(IntrinsicCalibration())
