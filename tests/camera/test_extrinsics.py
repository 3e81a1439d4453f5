"""Extrinsic calibration recovers the twin rig's relative camera poses from board views
projected into its cameras, chains cameras through shared views, and refuses a camera
that shares none."""

import numpy as np
import pytest

from gaitscope.camera.extrinsics import ExtrinsicCalibration
from gaitscope.data.camera import rodrigues_to_matrix
from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.sim.cameras import stereo_rig

INNER = (9, 6)
SQUARE_M = 0.06
NOISE_PX = 0.1
N_VIEWS = 16
# board frame → world when the board faces cameras looking along +y: x → +x, y → −z, z → +y
FACING = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def _board_points():
    j, i = np.mgrid[0:INNER[1], 0:INNER[0]]
    return np.stack([i.ravel() * SQUARE_M, j.ravel() * SQUARE_M, np.zeros(i.size)], axis=-1)


def _views(rig, centre, rng, n_views=N_VIEWS):
    """Board corners seen by every camera, ``[camera][view] -> (54, 2) | None``."""
    obj = _board_points()
    mid = obj.mean(axis=0)
    corners = [[] for _ in rig]
    for _ in range(n_views):
        axis = rng.normal(size=3)
        tilt = rodrigues_to_matrix(axis / np.linalg.norm(axis) * np.deg2rad(rng.uniform(5, 30)))
        R_w = tilt @ FACING
        p = np.asarray(centre) + rng.uniform(-1, 1, 3) * [0.3, 0.3, 0.2]
        X = obj @ R_w.T + (p - R_w @ mid)
        for c, cam in enumerate(rig):
            uv = cam.project(X)
            w, h = cam.size
            inside = np.isfinite(uv).all() and (uv >= 0).all() and (uv[:, 0] < w).all() \
                and (uv[:, 1] < h).all()
            corners[c].append(uv + rng.normal(0, NOISE_PX, uv.shape) if inside else None)
    return corners


def _relative_errors(truth, fitted):
    """Rotation (degrees) and translation (metres) error of each camera relative to cam 0."""
    R0, t0 = truth[0].R, truth[0].t
    out = []
    for cam, fit in zip(truth, fitted, strict=True):
        R_rel = cam.R @ R0.T
        t_rel = cam.t - R_rel @ t0
        dR = fit.R @ R_rel.T
        angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
        out.append((angle, np.linalg.norm(fit.t - t_rel)))
    return np.array(out)


@pytest.fixture(scope="module")
def pair():
    rig = stereo_rig(n_cameras=2, rng=np.random.default_rng(3))
    return rig, _views(rig, (2.0, -1.0, 0.7), np.random.default_rng(11))


@pytest.fixture(scope="module")
def triple():
    """Three cameras on a 20° arc of radius 3 m: neighbours ≈ 0.5 m apart."""
    rig = stereo_rig(n_cameras=3, arc_deg=20.0, rng=np.random.default_rng(5))
    return rig, _views(rig, (2.0, -1.2, 0.7), np.random.default_rng(12))


def test_pair_recovers_relative_pose(pair):
    rig, corners = pair
    assert all(c is not None for c in corners[1])
    cal = ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, rig)
    assert np.allclose(cal.rig_[0].R, np.eye(3)) and np.allclose(cal.rig_[0].t, 0)
    assert cal.rig_.names == rig.names
    np.testing.assert_array_equal(cal.rig_[1].K, rig[1].K)
    err = _relative_errors(rig, cal.rig_)
    assert err[1, 0] < 0.05 and err[1, 1] < 1e-3
    # baseline ≈ 0.5 m
    assert abs(np.linalg.norm(cal.rig_[1].center) - np.linalg.norm(rig[1].center - rig[0].center)) \
        < 1e-3
    # RMS of 2-D error with σ = 0.1 px per axis ≈ 0.141 px
    assert 0.11 < cal.rms_px_ < 0.16
    assert cal.per_view_error_px_.shape == (2, N_VIEWS)
    assert cal.initial_rms_px_ > cal.rms_px_


def test_bundle_adjustment_beats_chained_pnp(pair):
    rig, corners = pair
    init = ExtrinsicCalibration(INNER, SQUARE_M, refine=False).calibrate(corners, rig)
    ba = ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, rig)
    assert ba.rms_px_ < init.rms_px_
    assert init.rms_px_ == pytest.approx(ba.initial_rms_px_)
    e_init, e_ba = _relative_errors(rig, init.rig_)[1], _relative_errors(rig, ba.rig_)[1]
    # chained PnP is already sub-millimetre here; BA mostly sharpens the rotation
    assert e_ba[0] < e_init[0] and e_ba[1] < 1e-3


def test_triple_chained_through_middle_camera(triple):
    """cam0 and cam2 never see the same view: cam2 is placed through cam1."""
    rig, corners = triple
    corners = [list(v) for v in corners]
    half = N_VIEWS // 2
    for v in range(N_VIEWS):
        if v < half:
            corners[2][v] = None
        else:
            corners[0][v] = None
    seen = np.array([[c is not None for c in views] for views in corners])
    assert not (seen[0] & seen[2]).any() and (seen[0] & seen[1]).sum() >= 4 \
        and (seen[1] & seen[2]).sum() >= 4
    cal = ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, rig)
    err = _relative_errors(rig, cal.rig_)
    assert (err[1:, 0] < 0.05).all() and (err[1:, 1] < 1e-3).all()
    assert 0.11 < cal.rms_px_ < 0.16 < cal.initial_rms_px_
    assert np.isnan(cal.per_view_error_px_[2, :half]).all()
    assert np.isfinite(cal.board_t_m_).all()


def test_triple_all_views(triple):
    rig, corners = triple
    cal = ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, list(rig))
    err = _relative_errors(rig, cal.rig_)
    assert (err[1:, 0] < 0.05).all() and (err[1:, 1] < 1e-3).all()


def test_robust_loss_resists_outliers(pair):
    rig, corners = pair
    corners = [[None if c is None else c.copy() for c in views] for views in corners]
    rng = np.random.default_rng(0)
    for v in range(0, N_VIEWS, 3):
        corners[1][v][rng.integers(0, 54, 3)] += 15.0
    plain = ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, rig)
    robust = ExtrinsicCalibration(INNER, SQUARE_M, loss="soft_l1", f_scale_px=0.5)
    err = _relative_errors(rig, robust.calibrate(corners, rig).rig_)
    assert err[1, 0] < 0.05 and err[1, 1] < 1e-3
    assert err[1, 0] < _relative_errors(rig, plain.rig_)[1, 0]


def test_camera_sharing_no_view_is_refused(triple):
    rig, corners = triple
    corners = [list(v) for v in corners]
    for v in range(N_VIEWS):
        if v < N_VIEWS // 2:
            corners[2][v] = None
        else:
            corners[0][v] = corners[1][v] = None
    with pytest.raises(CalibrationError, match="cam2"):
        ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, rig)
    no_board = [list(corners[0]), list(corners[1]), [None] * N_VIEWS]
    with pytest.raises(CalibrationError, match="cam2"):
        ExtrinsicCalibration(INNER, SQUARE_M).calibrate(no_board, rig)


def test_invalid_input(pair):
    rig, corners = pair
    with pytest.raises(InvalidInput):
        ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners[:1], rig)
    with pytest.raises(InvalidInput):
        ExtrinsicCalibration(INNER, SQUARE_M).calibrate([corners[0], corners[1][:-1]], rig)
    with pytest.raises(InvalidInput):
        ExtrinsicCalibration((8, 6), SQUARE_M).calibrate(corners, rig)


def test_missing_corners_are_skipped(pair):
    """NaN rows are corners not found; a view with under 4 corners counts as unseen."""
    rig, corners = pair
    corners = [[None if c is None else c.copy() for c in views] for views in corners]
    for v in range(N_VIEWS):
        corners[v % 2][v][v::7] = np.nan
    corners[1][0][3:] = np.nan
    cal = ExtrinsicCalibration(INNER, SQUARE_M).calibrate(corners, rig)
    err = _relative_errors(rig, cal.rig_)
    assert err[1, 0] < 0.05 and err[1, 1] < 1e-3
    assert np.isnan(cal.per_view_error_px_[1, 0]) and np.isfinite(cal.per_view_error_px_[0]).all()
