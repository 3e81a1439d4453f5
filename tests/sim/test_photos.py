"""The twin's real-like calibration photos: blur kernels that move no corner, truth that
matches the rendered board, and clear errors for bad requests."""

import cv2
import numpy as np
import pytest

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput
from gaitscope.sim.photos import (
    PhotoQuality,
    calibration_photos,
    defocus_kernel,
    motion_kernel,
)

K = np.array([[560.0, 0.0, 181.0], [0.0, 560.0, 318.0], [0.0, 0.0, 1.0]])
CAMERA = Camera("cam0", (360, 640), K, np.array([-0.05, 0.0, 0.0, 0.0, 0.0]), np.eye(3),
                np.zeros(3))


def centroid(k: np.ndarray) -> np.ndarray:
    y, x = np.indices(k.shape)
    return np.array([(k * x).sum(), (k * y).sum()]) - (np.array(k.shape[::-1]) - 1) / 2


@pytest.mark.parametrize("kernel", [defocus_kernel(2.7), motion_kernel(6.3, 0.4)])
def test_blur_kernels_sum_to_one_and_are_centred(kernel):
    assert kernel.sum() == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(kernel, kernel[::-1, ::-1], atol=1e-7)     # point-symmetric
    np.testing.assert_allclose(centroid(kernel), 0.0, atol=1e-6)


def test_a_motion_streak_has_its_length_and_a_disc_its_radius():
    # a uniform segment of length L has variance L² / 12 along it, a disc of radius r
    # r² / 4 along each axis; spreading each sample over its four pixels adds f (1 − f)
    # ≤ 1/4 px² (f: the sample's fraction of a pixel)
    def variance_x(k):
        x = np.indices(k.shape)[1] - (k.shape[1] - 1) / 2
        return float((k * x ** 2).sum())
    assert 64 / 12 <= variance_x(motion_kernel(8.0, 0.0)) <= 64 / 12 + 0.25
    assert 9 / 4 <= variance_x(defocus_kernel(3.0)) <= 9 / 4 + 0.25


def test_the_true_corners_are_where_the_board_is_rendered():
    photos = calibration_photos(CAMERA, n_photos=3, soft=1, small=1, oblique=1,
                                quality=PhotoQuality(noise_sd=0.0), rng=np.random.default_rng(4))
    assert [bool(p.soft) for p in photos].count(True) == 1
    assert sorted(p.pose for p in photos) == ["normal", "oblique", "small"]
    for p in photos:
        ok, found = cv2.findChessboardCornersSB(p.image, (4, 7),
                                                flags=cv2.CALIB_CB_ACCURACY)
        assert ok
        found = found.reshape(-1, 2)
        if np.linalg.norm(found[0] - p.corners_px[0]) > np.linalg.norm(
                found[-1] - p.corners_px[0]):
            found = found[::-1]                               # the board's 180° symmetry
        assert np.sqrt(np.mean(np.sum((found - p.corners_px) ** 2, axis=1))) < 0.3
        # the pose's corners are those projected
        j, i = np.mgrid[0:7, 0:4]
        board_m = np.stack([i.ravel(), j.ravel(), np.zeros(28)], axis=-1) * 0.06
        proj = CAMERA.project(board_m @ p.R.T + p.t)
        assert np.abs(proj - p.corners_px).max() < 1e-6


def test_the_same_seed_gives_the_same_photos():
    a, b = (calibration_photos(CAMERA, n_photos=2, soft=1, small=0, oblique=0,
                               rng=np.random.default_rng(9)) for _ in range(2))
    assert all(x.jpeg == y.jpeg for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("options, field", [
    (dict(n_photos=2, soft=3), "soft"),
    (dict(n_photos=2, small=2, oblique=1), "oblique"),
    (dict(n_photos=1.5), "n_photos"),
    (dict(quality="sharp"), "quality"),
])
def test_bad_requests_raise_invalid_input_naming_the_field(options, field):
    with pytest.raises(InvalidInput) as err:
        calibration_photos(CAMERA, rng=np.random.default_rng(0), **options)
    assert err.value.field == field
