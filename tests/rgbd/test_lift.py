"""Lifting 2D keypoints with depth (seed 001 §II.A): robust sample, back-projection."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from gaitscope.data import Camera, Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.rgbd.depth import filter_depth
from gaitscope.rgbd.lift import SURFACE_OFFSET_M, DepthLifter, back_project, sample_depth

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "rgbd" / \
    "uva_person_turning" / "data"
K = np.array([[525.0, 0.0, 159.5], [0.0, 525.0, 119.5], [0.0, 0.0, 1.0]])


def _camera(dist=(0.0, 0.0, 0.0, 0.0, 0.0)) -> Camera:
    return Camera("rgbd", (320, 240), K, np.array(dist), np.eye(3), np.zeros(3))


# -- analytic ------------------------------------------------------------------------
def test_back_project_inverts_projection_with_distortion():
    cam = _camera((0.1, -0.05, 0.001, -0.002, 0.0))
    rng = np.random.default_rng(0)
    P = np.c_[rng.uniform(-0.5, 0.5, (50, 2)), rng.uniform(1.0, 4.0, 50)]
    np.testing.assert_allclose(back_project(cam.project(P), P[:, 2], cam), P, atol=1e-6)


def test_sample_prefers_the_near_cluster_over_the_background():
    d = np.full((60, 60), 3.0)
    d[:, :30] = 1.0 + 0.002 * np.arange(30)            # body: a slanted surface
    xy = np.array([[28.0, 30.0], [31.0, 30.0], [45.0, 30.0]])
    z = sample_depth(d, xy, window_px=7, quantile=0.1, band_m=0.08)
    # 7×7 at x = 28: body columns 25..29 → median column 27; at x = 31 body columns
    # 28, 29 are 2/7 of the window and still win; x = 45 is all background
    np.testing.assert_allclose(z, [1.054, 1.057, 3.0], atol=1e-9)
    plain = np.median(d[27:34, 28:35])
    assert plain == 3.0                                 # what a plain median would give


def test_sample_mask_min_valid_window_sizes_and_outside():
    d = np.full((40, 40), 2.0)
    d[:, 20:] = 1.0
    mask = np.zeros((40, 40), bool)
    mask[:, :20] = True
    xy = np.array([[20.0, 20.0], [-3.0, 5.0], [np.nan, 1.0], [10.0, 10.0]])
    z = sample_depth(d, xy, window_px=np.array([7, 7, 7, 1]), body_mask=mask)
    assert z[0] == 2.0                                  # the nearer 1 m is masked out
    assert np.isnan(z[1]) and np.isnan(z[2])            # outside the image, NaN keypoint
    assert np.isnan(z[3])                               # 1 pixel < min_valid = 3
    z1 = sample_depth(d, xy[3:], window_px=1, min_valid=1)
    assert z1[0] == 2.0
    d[:10, :10] = np.nan
    d[4, 4] = 1.5
    assert np.isnan(sample_depth(d, np.array([[4.0, 4.0]]), min_valid=2)[0])
    with pytest.raises(InvalidInput):
        sample_depth(d, xy, window_px=4)
    with pytest.raises(InvalidInput):
        sample_depth(d, xy[:, :1])


def test_lift_frame_threshold_and_surface_offset():
    cam = _camera()
    d = np.full((240, 320), 2.0)
    xy = np.array([[100.0, 60.0], [159.5, 119.5], [200.0, 200.0]])
    conf = np.array([0.9, 0.2, 0.19])                   # Table II: ε ≥ 0.2 is tracked
    lifter = DepthLifter(surface_offset_m=0.0)
    p, c, z = lifter.lift_frame(xy, conf, d, cam)
    np.testing.assert_allclose(p[0], [(100 - 159.5) * 2 / 525, (60 - 119.5) * 2 / 525, 2.0])
    np.testing.assert_allclose(p[1], [0.0, 0.0, 2.0], atol=1e-12)
    assert np.isnan(p[2]).all() and np.isnan(c[2]) and np.isnan(z[2])
    assert c[0] == 0.9
    q, *_ = DepthLifter().lift_frame(xy, conf, d, cam, offsets_m=0.1)
    np.testing.assert_allclose(np.linalg.norm(q[:2], axis=1),
                               np.linalg.norm(p[:2], axis=1) + 0.1, atol=1e-12)
    np.testing.assert_allclose(np.cross(q[0], p[0]), 0.0, atol=1e-12)   # same ray
    # a joint 2 m behind the others (its window saw only the wall) is dropped
    d4 = d.copy()
    d4[190:210, 190:210] = 4.0
    xy4 = np.array([[100.0, 60.0], [159.5, 119.5], [120.0, 100.0], [200.0, 200.0]])
    p4, c4, _ = lifter.lift_frame(xy4, np.full(4, 0.9), d4, cam)
    assert np.isfinite(p4[:3]).all() and np.isnan(p4[3]).all() and np.isnan(c4[3])
    assert DepthLifter().offsets(("knee_r", "nose")).tolist() == [SURFACE_OFFSET_M["knee_r"],
                                                                  0.0]


def test_window_scaled_with_depth():
    cam = _camera()
    d = np.full((240, 320), 4.0)
    d[:, :150] = 1.0
    # window_m 0.05 m → 26 px at 1 m (capped at 15), 7 px at 4 m
    lifter = DepthLifter(window_m=0.05, max_window_px=15, surface_offset_m=0.0)
    p, *_ = lifter.lift_frame(np.array([[156.0, 100.0], [140.0, 100.0]]),
                              np.array([0.9, 0.9]), d, cam)
    assert p[0, 2] == 4.0                               # 7-px window at x=156 sees no body
    assert p[1, 2] == 1.0


# -- real data: a person in front of a wall ------------------------------------------
def _real() -> tuple[np.ndarray, np.ndarray]:
    from gaitscope.io.depth import read_depth_png

    stem = DATA / "0000000000"
    if not (DATA / "0000000000_depth.png").exists():
        pytest.skip("shared/data/rgbd/uva_person_turning is absent")
    return (read_depth_png(f"{stem}_depth.png", scale=1000.0),
            cv2.imread(f"{stem}_mask.jpg", cv2.IMREAD_GRAYSCALE) > 127)


def _windows(d: np.ndarray, ys: np.ndarray, xs: np.ndarray, half: int = 3) -> np.ndarray:
    r = np.arange(-half, half + 1)
    rows = np.clip(ys[:, None, None] + r[:, None], 0, d.shape[0] - 1)
    cols = np.clip(xs[:, None, None] + r[None, :], 0, d.shape[1] - 1)
    return d[rows, cols].reshape(len(ys), -1)


def test_real_sample_inside_the_body_is_the_window_median():
    d, mask = _real()
    inner = cv2.erode(mask.astype(np.uint8), np.ones((31, 31), np.uint8)).astype(bool)
    ys, xs = np.nonzero(inner & np.isfinite(d))
    pick = np.random.default_rng(0).choice(len(ys), 200, replace=False)
    ys, xs = ys[pick], xs[pick]
    z = sample_depth(d, np.c_[xs, ys].astype(float), window_px=7)
    expected = np.nanmedian(_windows(d, ys, xs), axis=1)
    np.testing.assert_allclose(z, expected, atol=0.005)          # 5 mm
    assert np.all((z > 0.7) & (z < 1.1))                        # the person at ≈ 0.87 m


def test_real_sample_beside_the_body_picks_the_body_not_the_wall():
    d, mask = _real()
    ring = cv2.dilate(mask.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool) & ~mask
    ys, xs = np.nonzero(ring)
    w = _windows(d, ys, xs)
    n_body = (w < 1.5).sum(axis=1)
    minority = (n_body >= 6) & (n_body < 0.5 * np.isfinite(w).sum(axis=1))
    assert minority.sum() > 50                                   # 154 in this frame
    z = sample_depth(d, np.c_[xs, ys][minority].astype(float), window_px=7)
    body = np.where(w[minority] < 1.5, w[minority], np.nan)
    assert np.all(z < 1.5)                                       # never the wall (2.6 m)
    np.testing.assert_allclose(z, np.nanmedian(body, axis=1), atol=0.01)
    assert np.all(np.nanmedian(w[minority], axis=1) > 2.0)      # a plain median fails


# -- the twin: lifted joints against the simulator's joint centres -------------------
@pytest.fixture(scope="module")
def twin():
    from gaitscope.sim.detector import detect_keypoints
    from gaitscope.sim.scenes import rgbd_robot

    seq = rgbd_robot(seed=1, moving=True, n_frames=30, image_size=(320, 240)).sensors["rgbd"]
    cam = seq.camera.camera((np.eye(3), np.zeros(3)))            # joints are camera-frame
    exact, _ = detect_keypoints(seq.joints, cam, model="coco17", rng=np.random.default_rng(0),
                                noise_frac=0.0, dropout_fraction=0.0, swap_fraction=0.0)
    noisy, _ = detect_keypoints(seq.joints, cam, model="coco17", rng=np.random.default_rng(0))
    return seq, cam, exact, noisy, filter_depth(seq.depth_m)


def _errors_mm(lifter: DepthLifter, kp: Keypoints2D, depth, seq, cam, mask=None):
    lifter.lift(kp, depth, cam, body_mask=mask)
    truth = seq.joints.select(kp.names).positions
    assert lifter.motion_.frame == "camera" and lifter.motion_.names == kp.names
    return np.linalg.norm(lifter.motion_.positions - truth, axis=-1) * 1e3, lifter


def test_twin_exact_keypoints_lift_to_the_joint_centres(twin):
    seq, cam, exact, _, depth = twin
    e, lifter = _errors_mm(DepthLifter(), exact, depth, seq, cam)
    assert np.isfinite(e).sum() > 200
    # measured: median 13.6 mm, 95th percentile 57 mm (seed 1, 30 frames, 230 joints)
    assert np.nanmedian(e) < 20.0
    assert np.nanpercentile(e, 95) < 75.0
    assert np.isnan(lifter.motion_.positions[np.isnan(lifter.confidence_)]).all()


def test_twin_surface_offset_removes_the_skin_bias(twin):
    seq, cam, exact, _, depth = twin
    truth = seq.joints.select(exact.names).positions
    names = ("hip_l", "hip_r", "knee_l", "knee_r")
    idx = [exact.index(n) for n in names]
    bias = {}
    for off in (0.0, SURFACE_OFFSET_M):
        m = DepthLifter(surface_offset_m=off).lift(exact, depth, cam).motion_.positions
        bias[off is SURFACE_OFFSET_M] = np.nanmedian(
            np.linalg.norm(m[:, idx], axis=-1) - np.linalg.norm(truth[:, idx], axis=-1))
    assert bias[False] < -0.06                    # skin ≈ capsule radius (7.5–10 cm) nearer
    assert abs(bias[True]) < 0.015


def test_twin_noisy_detector_with_body_mask(twin):
    seq, cam, _, noisy, depth = twin
    e, _ = _errors_mm(DepthLifter(), noisy, depth, seq, cam, seq.body_mask)
    # measured: median 42 mm, p95 213 mm (keypoint noise of 1.5 % of the body height in
    # pixels slides windows off thin shanks onto the other leg or the floor)
    assert np.nanmedian(e) < 60.0
    assert np.nanpercentile(e, 95) < 300.0


def test_twin_depth_spread_check_drops_background_windows(twin):
    seq, cam, _, noisy, depth = twin
    e, _ = _errors_mm(DepthLifter(), noisy, depth, seq, cam)
    e_all, _ = _errors_mm(DepthLifter(max_spread_m=None), noisy, depth, seq, cam)
    # measured without a mask: p95 281 mm with the 0.8 m check, 1805 mm without it
    # (windows beside a thin arm see only the wall behind)
    assert np.nanpercentile(e, 95) < 400.0
    assert np.nanpercentile(e_all, 95) > 1000.0


def test_lift_rejects_bad_inputs(twin):
    seq, cam, exact, _, depth = twin
    with pytest.raises(InvalidInput):
        DepthLifter().lift(exact, depth[:-1], cam)
    with pytest.raises(InvalidInput):
        DepthLifter().lift(exact, depth, cam, body_mask=seq.body_mask[:, :10])
