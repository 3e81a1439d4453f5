"""Calibration from real-like photos (the twin's photo lab, :mod:`gaitscope.sim.photos`):
a portrait camera, six JPEG photos of a 4 × 7 board, three of them soft, one board small
and one strongly tilted.  Every camera whose board is found calibrates, within 1 % of
the true focal length, with its uncertainty and a warning."""

import numpy as np
import pytest

from gaitscope.camera.intrinsics import IntrinsicCalibration, calibration_report
from gaitscope.data import Camera
from gaitscope.sim.photos import PhotoQuality, calibration_photos

# portrait, a third of HD (360 × 640); the softness scaled down with it
F_PX, FY_PX = 560.0, 560.5
K = np.array([[F_PX, 0.0, 182.0], [0.0, FY_PX, 318.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.08, 0.03, 0.0005, -0.0003, 0.0])
QUALITY = PhotoQuality(defocus_px=(1.5, 3.0), motion_px=(3.0, 6.0))
BOARD = dict(board="checkerboard", inner_corners=(4, 7), square_m=0.06)


@pytest.fixture(scope="module")
def photos():
    camera = Camera("cam0", (360, 640), K, DIST, np.eye(3), np.zeros(3))
    return calibration_photos(camera, n_photos=6, soft=3, quality=QUALITY,
                              rng=np.random.default_rng(1))


@pytest.fixture(scope="module")
def noise():
    """A photo without the board: a grey wall with sensor noise."""
    wall = 128 + 2.5 * np.random.default_rng(0).standard_normal((640, 360))
    return np.clip(np.rint(wall), 0, 255).astype(np.uint8)


def focal_error(cal: IntrinsicCalibration) -> float:
    """Largest of ``|fx / fx_true − 1|`` and ``|fy / fy_true − 1|``."""
    return max(abs(cal.camera_.K[0, 0] / F_PX - 1), abs(cal.camera_.K[1, 1] / FY_PX - 1))


def test_the_scene_has_the_soft_small_and_oblique_photos_asked_for(photos):
    assert sorted(p.soft for p in photos) == ["", "", "", "defocus", "motion", "motion"]
    assert sorted(p.pose for p in photos) == ["normal"] * 4 + ["oblique", "small"]
    assert all(p.image.shape == (640, 360) and p.jpeg[:2] == b"\xff\xd8" for p in photos)


def test_soft_photos_are_used_and_the_focal_length_is_within_one_percent(photos):
    cal = IntrinsicCalibration(**BOARD).calibrate([p.image for p in photos], name="cam0")
    soft = [i for i, p in enumerate(photos) if p.soft]
    assert cal.used_views_.tolist() == list(range(6)) and not cal.rejected_views_
    assert cal.soft_views_.tolist() == soft                  # judged against the sharpest
    assert np.all(cal.edge_ratio_[soft] > 1.5) and np.all(
        np.delete(cal.edge_ratio_, soft) < 1.5)
    assert focal_error(cal) < 0.01
    rep = calibration_report(cal)
    # the true focal length lies within the reported ± 3 σ (> 0: a fitted value)
    assert 0 < abs(cal.camera_.K[0, 0] - F_PX) < rep["uncertainty"]["fx"]
    assert rep["views_used"] == rep["views_found"] == 6 and rep["views_soft"] == soft
    assert len(rep["warnings"]) == 1
    assert rep["warnings"][0].startswith("cam0: weak calibration set: 3 of the 6 views soft")


@pytest.mark.parametrize("views, fixed", [([2, 3, 5], ["k3"]),
                                          ([0, 1], ["k3", "p1", "p2", "cx", "cy"])])
def test_a_camera_with_few_boards_found_is_calibrated_not_refused(photos, noise, views,
                                                                  fixed):
    # three soft photos only, or two sharp ones, and a photo without the board
    cal = IntrinsicCalibration(**BOARD).calibrate([photos[i].image for i in views]
                                                  + [noise], name="cam0")
    assert cal.used_views_.tolist() == list(range(len(views)))
    assert cal.rejected_views_ == {len(views): "no board found"}
    assert focal_error(cal) < 0.01
    rep = calibration_report(cal)
    assert rep["fixed_parameters"] == fixed
    assert rep["warnings"][0].startswith(
        f"cam0: weak calibration set: {len(views)} board views used (6 or more "
        f"recommended; the board was found in {len(views)} of {len(views) + 1})")


def test_one_board_view_calibrates_with_square_pixels_and_an_uncertainty(photos):
    cal = IntrinsicCalibration(**BOARD).calibrate([photos[0].image], name="cam0")
    assert cal.camera_.K[0, 0] == cal.camera_.K[1, 1]
    assert cal.camera_.K[0, 2] == 179.5 and cal.camera_.K[1, 2] == 319.5   # image centre
    assert focal_error(cal) < 0.01
    rep = calibration_report(cal)
    # fy is tied to fx: both carry the focal length's ± (OpenCV reports it for fy alone)
    assert rep["uncertainty"]["fx"] == rep["uncertainty"]["fy"] > 0
    assert "square pixels" in rep["warnings"][0]
