"""Depth filtering (seed 001 §II.A): hole filling, bilateral, gated moving average."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.rgbd.depth import DepthFilter, bilateral_depth, fill_holes, filter_depth

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "rgbd" / \
    "uva_person_turning" / "data"


def _step(h: int = 40, w: int = 60, near: float = 1.0, far: float = 3.0) -> np.ndarray:
    """Body (near) on the left half, background (far) on the right, float32 metres."""
    d = np.full((h, w), far, np.float32)
    d[:, : w // 2] = near
    return d


# -- hole filling --------------------------------------------------------------------
def test_fill_small_holes_only_and_keep_valid_pixels():
    d = np.full((60, 80), 2.0, np.float32)
    d[10:13, 10:13] = np.nan                     # 3×3: small
    d[30:50, 40:70] = np.nan                     # 20×30: large
    out = fill_holes(d, max_hole_px=5)
    assert np.array_equal(out[10:13, 10:13], np.full((3, 3), 2.0, np.float32))
    # closing leaves a large rectangular hole exactly as it is
    assert np.isnan(out[30:50, 40:70]).all()
    assert np.isnan(out).sum() == 20 * 30
    valid = ~np.isnan(d)
    assert np.array_equal(out[valid], d[valid])


def test_fill_far_takes_the_background_at_a_silhouette():
    d = _step()
    d[18:21, 29:31] = np.nan                     # hole straddling the body edge
    out = fill_holes(d, max_hole_px=5, method="far")
    assert np.array_equal(out[18:21, 29:31], np.full((3, 2), 3.0, np.float32))


def test_fill_inpaint_fills_inside_a_plane():
    d = np.full((40, 40), 1.5, np.float32)
    d[20:23, 20:22] = np.nan
    out = fill_holes(d, max_hole_px=5, method="inpaint")
    np.testing.assert_allclose(out[20:23, 20:22], 1.5, atol=1e-5)


def test_fill_rejects_bad_input():
    with pytest.raises(InvalidInput):
        fill_holes(np.zeros((2, 3, 4)))
    with pytest.raises(InvalidInput):
        fill_holes(np.ones((4, 4)), method="nearest")
    with pytest.raises(InvalidInput):
        fill_holes(np.ones((4, 4)), max_hole_px=0)


# -- bilateral -----------------------------------------------------------------------
def test_bilateral_holes_do_not_bleed_and_stay_nan():
    d = np.full((50, 50), 2.0, np.float32)
    rng = np.random.default_rng(0)
    d[rng.random(d.shape) < 0.2] = np.nan
    out = bilateral_depth(d)
    valid = ~np.isnan(d)
    assert np.array_equal(np.isnan(out), ~valid)
    np.testing.assert_allclose(out[valid], 2.0, atol=1e-5)   # no zeros mixed in


def test_bilateral_preserves_a_depth_step_and_reduces_noise():
    rng = np.random.default_rng(1)
    d = _step(80, 80) + (0.01 * rng.standard_normal((80, 80))).astype(np.float32)
    out = bilateral_depth(d, diameter_px=5, sigma_color_m=0.03, sigma_space_px=2.0)
    # the 2 m step is kept: no pixel moves by more than 5 σ of the noise
    assert np.max(np.abs(out - d)) < 0.05
    inner = (slice(5, 75), slice(5, 35))
    ratio = np.std(out[inner]) / np.std(d[inner])
    # a 5×5 Gaussian (σ_s = 2 px) average of iid noise: ratio ≈ 0.25; range weights raise it
    assert ratio < 0.45


# -- temporal moving average --------------------------------------------------------
def test_moving_average_of_static_noise_divides_std_by_sqrt_k():
    rng = np.random.default_rng(2)
    f = DepthFilter(max_hole_px=1, diameter_px=None, window_frames=5, max_step_m=0.05)
    for _ in range(5):
        out = f.apply(2.0 + 0.01 * rng.standard_normal((100, 100)))
    # σ / √5 = 4.47 mm; the 5 cm gate (5 σ) drops almost nothing; 3 % tolerance
    assert np.std(out) == pytest.approx(0.01 / np.sqrt(5), rel=0.03)


def test_gate_follows_a_step_while_the_plain_average_smears_it():
    gated = DepthFilter(max_hole_px=1, diameter_px=None, window_frames=4, max_step_m=0.05)
    plain = DepthFilter(max_hole_px=1, diameter_px=None, window_frames=4, max_step_m=None)
    for z in (1.0, 1.0, 1.0, 2.0):
        g, p = gated.apply(np.full((5, 5), z)), plain.apply(np.full((5, 5), z))
    np.testing.assert_allclose(g, 2.0, atol=1e-6)
    np.testing.assert_allclose(p, 1.25, atol=1e-6)   # (1 + 1 + 1 + 2) / 4


def test_moving_average_ignores_invalid_samples():
    f = DepthFilter(max_hole_px=1, diameter_px=None, window_frames=3, max_step_m=None)
    frames = [np.full((4, 4), v) for v in (1.0, np.nan, 1.03)]
    for fr in frames:
        out = f.apply(fr)
    np.testing.assert_allclose(out, 1.015, atol=1e-6)
    assert np.isnan(f.apply(np.full((4, 4), np.nan))).all()  # invalid now → NaN


def test_roi_leaves_the_rest_raw_and_batch_equals_stream():
    rng = np.random.default_rng(3)
    frames = (2.0 + 0.01 * rng.standard_normal((4, 60, 80))).astype(np.float32)
    f = DepthFilter().reset()
    out = f.apply(frames[0], roi=(30, 20, 50, 40))
    m = 5 + 5                                                # hole + bilateral reach
    assert np.array_equal(out[: 20 - m], frames[0][: 20 - m])
    assert not np.array_equal(out[25:35, 35:45], frames[0][25:35, 35:45])
    batch = filter_depth(frames)
    f = DepthFilter().reset()
    stream = np.stack([f.apply(fr) for fr in frames])
    np.testing.assert_array_equal(batch, stream)
    with pytest.raises(InvalidInput):
        f.apply(np.ones((10, 10)))                           # size changed
    with pytest.raises(InvalidInput):
        filter_depth(np.ones((10, 10)))


# -- real data -----------------------------------------------------------------------
def _real(index: int = 0) -> tuple[np.ndarray, np.ndarray]:
    from gaitscope.io.depth import read_depth_png

    stem = DATA / f"{index:010d}"
    if not (stem.parent / f"{stem.name}_depth.png").exists():
        pytest.skip("shared/data/rgbd/uva_person_turning is absent")
    depth = read_depth_png(f"{stem}_depth.png", scale=1000.0)
    mask = cv2.imread(f"{stem}_mask.jpg", cv2.IMREAD_GRAYSCALE) > 127
    return depth, mask


def test_real_hole_filling_keeps_body_depths_and_the_large_band():
    depth, mask = _real()
    out = fill_holes(depth, max_hole_px=5)
    valid = np.isfinite(depth)
    body = mask & valid
    np.testing.assert_array_equal(out[body], depth[body].astype(np.float32))
    # the unregistered left band (≥ 40 px wide) is a large hole: stays NaN
    assert np.isnan(out[:, :20]).all()
    assert np.isnan(out).sum() < np.isnan(depth).sum()       # some small holes filled


def test_real_bilateral_reduces_noise_on_the_back_wall():
    depth, _ = _real()
    patch = (slice(40, 80), slice(480, 520))                # flat wall at ≈ 2.68 m
    out = bilateral_depth(depth, diameter_px=5, sigma_color_m=0.03, sigma_space_px=2.0)

    def residual_std(z: np.ndarray) -> float:
        v, u = np.mgrid[: z.shape[0], : z.shape[1]]
        ok = np.isfinite(z)
        A = np.c_[u[ok], v[ok], np.ones(ok.sum())]
        coef, *_ = np.linalg.lstsq(A, z[ok], rcond=None)
        return float(np.std(z[ok] - A @ coef))

    before, after = residual_std(depth[patch]), residual_std(out[patch])
    # Kinect v1 disparity steps of ≈ 2 cm at 2.7 m: residual 8.9 mm; the 5×5 filter
    # measured 6.6 mm (ratio 0.74), the steps being partly wider than its window
    assert before > 0.005
    assert after < 0.85 * before
