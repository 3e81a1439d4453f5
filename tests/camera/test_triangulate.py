"""Triangulation against the digital twin's truth (seed 002 §5.4 lab)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.camera import _triangulate_kernels as _k
from gaitscope.camera.triangulate import Triangulation, stereo_triangulation, triangulate
from gaitscope.data import Camera, CameraRig, Keypoints2D, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim import walk
from gaitscope.sim.cameras import project_markers, stereo_rig


@pytest.fixture(scope="module")
def motion() -> Motion:
    """The twin's markers and joints, 4 s of walking at 25 Hz (101 frames × 40 points)."""
    m = walk().motion
    return Motion(m.positions[::4], m.names, 25.0, m.frame)


def rig(n: int) -> CameraRig:
    """Seed 002's lab: cameras 3 m from the walkway, a 0.5 m pair or a 90° arc, each
    camera's intrinsics, lens and pose varied individually."""
    return stereo_rig(n_cameras=n, rng=np.random.default_rng(n))


def view(motion: Motion, cameras: CameraRig, noise_px: float, seed: int = 0) -> Keypoints2D:
    return project_markers(motion, cameras, noise_px=noise_px, occlusion=False,
                           rng=np.random.default_rng(seed)).keypoints


def errors_m(result: Triangulation, motion: Motion) -> np.ndarray:
    return np.linalg.norm(result.motion.positions - motion.positions, axis=-1)


@pytest.mark.parametrize("n", [2, 4])
def test_noiseless_views_give_the_truth(motion, n):
    cams = rig(n)
    result = triangulate(view(motion, cams, 0.0), cams)
    err = errors_m(result, motion)
    seen = np.isfinite(err)
    assert seen.sum() > 0.4 * err.size                      # most points are in view
    assert np.nanmax(err) < 1e-6
    assert np.nanmax(result.reprojection_px) < 1e-6
    assert result.motion.frame == "world" and result.motion.names == motion.names
    assert result.motion.positions.shape == motion.positions.shape
    assert (result.n_cameras[seen] >= 2).all() and (result.n_cameras[~seen] == 0).all()


@pytest.mark.parametrize(("n", "bound_m"), [(2, 0.015), (4, 0.003)])
def test_noise_rmse_stays_within_the_stereo_bound(motion, n, bound_m):
    # 0.3 px, f = 700 px, z = 3 m, baseline b = 0.5 m: the depth error of the pair is
    # z² √2 σ / (f b) = 9 · 0.42 / 350 ≈ 0.011 m (lateral 0.001 m); measured 0.012 m
    # (the markers lie 2.8–3.2 m away).  The 90° four-camera arc constrains depth from
    # the side: measured 0.0023 m.
    cams = rig(n)
    result = triangulate(view(motion, cams, 0.3), cams, noise_px=0.3)
    err = errors_m(result, motion)
    rmse = np.sqrt(np.nanmean(err ** 2))
    assert rmse < bound_m
    predicted = np.sqrt(np.nanmean(np.trace(result.covariance_m2, axis1=2, axis2=3)))
    assert predicted == pytest.approx(rmse, rel=0.1)


@pytest.mark.parametrize(("n", "axis", "views"), [(3, 1, 3), (4, 1, 3), (4, 0, 4)])
def test_outlier_camera_is_rejected(motion, n, axis, views):
    # Camera 1's views are shifted by 50 px.  Vertically (across the horizontal
    # epipolar lines of this rig) every pair that includes it is inconsistent, so points
    # with ≥ 3 views are repaired; a horizontal shift lies along the epipolar lines, and
    # only points seen by all four cameras out-vote it.  Two-view points cannot be.
    cams = rig(n)
    kp = view(motion, cams, 0.3)
    xy = kp.xy.copy()
    xy[1, ..., axis] += 50.0
    bad = Keypoints2D(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names)
    xy[1] = np.nan
    without = Keypoints2D(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names)
    redundant = np.isfinite(kp.xy).all(-1).sum(0) >= views

    def rmse(result):
        return np.sqrt(np.nanmean(errors_m(result, motion)[redundant] ** 2))

    clean = rmse(triangulate(kp, cams))
    result = triangulate(bad, cams, max_reprojection_px=3.0)
    assert rmse(triangulate(bad, cams)) > 10 * clean           # not gated: cm-scale errors
    assert rmse(result) < 1.5 * clean                          # clean level (one view less)
    assert not result.cameras_used[1][redundant].any()         # camera 1 dropped ...
    np.testing.assert_allclose(result.motion.positions[redundant],  # ... and nothing else
                               triangulate(without, cams).motion.positions[redundant],
                               atol=1e-9)
    assert np.nanmax(result.reprojection_px[redundant]) < 3.0


def moved(kp: Keypoints2D, share: float, seed: int) -> tuple[Keypoints2D, np.ndarray]:
    """``share`` of the detected views moved 20–40 px in a random direction (the bench's
    ``outliers`` scene), and which ``(cameras, frames, points)``."""
    g = np.random.default_rng(seed)
    xy = kp.xy.copy()
    hit = np.isfinite(xy[..., 0]) & (g.random(xy.shape[:3]) < share)
    angle = g.uniform(0, 2 * np.pi, hit.sum())
    xy[hit] += g.uniform(20, 40, hit.sum())[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    return Keypoints2D(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names), hit


@pytest.mark.parametrize("seed", [3, 5])
def test_scattered_outlier_views_are_the_ones_rejected(motion, seed):
    # 5 % of the views moved 20–40 px (≈ 550 views).  Where one view of a point seen by
    # three or more is moved, that view, and only it, is left out (recall and precision
    # measured 1.0), and the point is back at the clean level: measured 1.3 × the clean
    # RMSE of the same points (one view fewer), 1.02 × over every point of ≥ 3 views.
    cams = rig(4)
    kp = view(motion, cams, 0.3)
    bad, hit = moved(kp, 0.05, seed)
    result = triangulate(bad, cams, max_reprojection_px=3.0, noise_px=0.3)
    clean = triangulate(kp, cams, noise_px=0.3)
    views = np.isfinite(kp.xy[..., 0]).sum(axis=0)
    dropped = ~result.cameras_used & np.isfinite(kp.xy[..., 0]) & (views >= 2) \
        & ~result.withheld
    repairable = (hit.sum(axis=0) == 1) & (views >= 3)
    assert repairable.sum() > 300
    assert (hit & dropped)[:, repairable].sum() >= 0.98 * hit[:, repairable].sum()  # recall
    assert (hit & dropped).sum() >= 0.98 * dropped.sum()                          # precision
    assert result.noise_sd_px == pytest.approx(np.full(40, 0.3), rel=0.25)

    def rmse(r, where):
        return np.sqrt(np.nanmean(errors_m(r, motion)[where] ** 2))

    assert rmse(result, repairable) < 1.5 * rmse(clean, repairable)
    assert rmse(result, views >= 3) < 1.1 * rmse(clean, views >= 3)
    assert rmse(triangulate(bad, cams), views >= 3) > 5 * rmse(clean, views >= 3)
    w = result.withheld
    assert 0 < w.sum() < 0.03 * (views >= 2).sum()           # measured 36 and 23 of 2369
    assert np.isnan(result.motion.positions[w]).all() and (result.n_cameras[w] == 0).all()
    assert (hit.sum(axis=0)[w] >= 1).all()                   # only points with a moved view


def test_rejection_leaves_clean_views_alone(motion):
    # No view moved: the χ² test at 4 standard deviations re-solves about one clean point
    # in 16 000, and none of these 2369 loses a view; the result is the plain one.
    cams = rig(4)
    kp = view(motion, cams, 0.3)
    result = triangulate(kp, cams, max_reprojection_px=3.0, noise_px=0.3)
    plain = triangulate(kp, cams, noise_px=0.3)
    np.testing.assert_array_equal(result.cameras_used, plain.cameras_used)
    assert not result.withheld.any() and not plain.withheld.any()
    np.testing.assert_allclose(result.motion.positions, plain.motion.positions, atol=1e-12)
    assert np.isnan(plain.noise_sd_px).all()
    assert result.noise_sd_px == pytest.approx(np.full(40, 0.3), rel=0.25)


def test_a_camera_wrong_in_every_frame_does_not_inflate_the_noise(motion):
    # The noise scale is measured on the points whose views all lie within the cap, so a
    # camera moved 50 px everywhere leaves it at the detection noise, not at 20 px.
    cams = rig(4)
    kp = view(motion, cams, 0.3)
    xy = kp.xy.copy()
    xy[1, ..., 1] += 50.0
    bad = Keypoints2D(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names)
    result = triangulate(bad, cams, max_reprojection_px=3.0)
    assert np.median(result.noise_sd_px) == pytest.approx(0.3, rel=0.25)


def test_detections_noisier_than_the_cap_are_measured_not_withheld(motion):
    # 2 px of noise against a 3 px cap: a clean residual often passes the cap, so the
    # noise is measured on all the points (2 px, not the cap-truncated value) and the
    # cap widened to 4 noise scales; almost no clean point is withheld or loses a view.
    cams = rig(4)
    kp = view(motion, cams, 2.0)
    result = triangulate(kp, cams, max_reprojection_px=3.0, noise_px=2.0)
    assert result.noise_sd_px == pytest.approx(np.full(40, 2.0), rel=0.25)
    seen = np.isfinite(kp.xy[..., 0])
    two = seen.sum(axis=0) >= 2
    assert result.withheld.sum() <= 0.005 * two.sum()
    assert (seen & ~result.cameras_used)[:, two].sum() <= 0.005 * seen[:, two].sum()


def test_points_seen_by_one_camera_are_nan(motion):
    cams = rig(2)
    kp = view(motion, cams, 0.0)
    xy = kp.xy.copy()
    xy[1, :, :10] = np.nan
    conf = kp.confidence.copy()
    conf[0, :, 10:15] = 0.0                                  # confidence 0 = not seen
    result = triangulate(Keypoints2D(xy, conf, kp.names, kp.rate_hz, kp.camera_names), cams)
    assert np.isnan(result.motion.positions[:, :15]).all()
    assert (result.n_cameras[:, :15] == 0).all()
    assert np.isnan(result.covariance_m2[:, :15]).all()
    both = np.isfinite(kp.xy).all(-1).all(0)
    both[:, :15] = False
    assert np.isfinite(result.motion.positions[both]).all()
    three = triangulate(view(motion, rig(3), 0.0), rig(3), min_cameras=3)
    assert (np.isfinite(three.motion.positions[..., 0]) == (three.n_cameras == 3)).all()


def test_covariance_matches_the_scatter_of_noisy_trials(motion):
    cams = rig(4)
    truth = motion.positions[40]                                 # one frame, 40 points
    trials = 2000
    rng = np.random.default_rng(7)
    uv = cams.project(truth)                                     # (4, 40, 2)
    xy = uv[:, None] + rng.normal(0, 0.5, (4, trials) + uv.shape[1:])
    conf = np.ones(xy.shape[:3])
    conf[1] = 0.5              # camera 1 twice as noisy, and its confidence says so
    xy[1] = uv[1][None] + (xy[1] - uv[1][None]) * np.sqrt(2)
    kp = Keypoints2D(xy, conf, motion.names, 100.0, cams.names)
    result = triangulate(kp, cams, noise_px=0.5)
    X = result.motion.positions
    ok = np.isfinite(X).all(axis=(0, 2))
    assert ok.sum() > 20
    for p in np.flatnonzero(ok):
        d = X[:, p] - truth[p]
        empirical = d.T @ d / trials
        predicted = result.covariance_m2[0, p]
        assert np.abs(result.covariance_m2[:, p] - predicted).max() < 0.1 * predicted.max()
        vals, vecs = np.linalg.eigh(predicted)
        ratio = np.einsum("ik,ij,jk->k", vecs, empirical, vecs) / vals
        assert ratio == pytest.approx(np.ones(3), abs=0.2)


def _lens_camera() -> Camera:
    """A strong lens (seed 002 Table 5.1's k1, k2 and more) with skew and tangential terms."""
    cam = rig(3)[0]
    K = cam.K.copy()
    K[0, 1] = 0.01 * K[0, 0]                                      # skew
    return Camera("c", cam.size, K, (-0.2, 0.5, 0.001, -0.002, 0.05), cam.R, cam.t)


def test_information_matches_finite_difference_jacobians():
    # Σ_c w_c J_cᵀ J_c with J_c the numerical derivative of Camera.project, pixels per
    # metre: the M₃₃ block of the second DLT pass (rows weighted by the pixel metric of
    # the lens at each detection over the squared depth) agrees to the finite-difference
    # error (relative 1e-6) on exact projections.
    cams = CameraRig((_lens_camera(), rig(3)[1], rig(3)[2]))
    X = np.random.default_rng(0).uniform([1, -0.5, 0.0], [3, 0.5, 1.5], (100, 3))
    w = np.random.default_rng(1).uniform(0.2, 1.0, (3, 100))
    h = 1e-6
    J = np.stack([(cams.project(X + h * e) - cams.project(X - h * e)) / (2 * h)
                  for e in np.eye(3)], axis=-1)                      # (3, 100, 2, 3)
    expected = np.einsum("cn,cnki,cnkj->nij", w, J, J)
    ra = _k.rig_arrays(cams)
    uv = cams.project(X)
    x, y, lens = _k.undistort(ra, uv[..., 0], uv[..., 1])
    metric = _k.pixel_metric(ra, lens)
    Xn, info = _k.solve(ra, x, y, w, metric)
    np.testing.assert_allclose((Xn.T * ra.s + ra.c0), X, atol=1e-9)
    assert np.abs(_k.residuals(ra, Xn, x, y, metric)).max() < 1e-18   # exact projections
    got = np.empty_like(expected)
    for (i, j), row in zip(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)), info / ra.s ** 2,
                           strict=True):
        got[:, i, j] = got[:, j, i] = row
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())


def test_lens_inversion_matches_opencv():
    # Newton's method against OpenCV's fixed-point iteration (tolerance 1e-14) over the
    # whole image of a strong lens with skew: the same normalised points to 1e-12.
    cam = _lens_camera()
    g = np.random.default_rng(0)
    uv = np.stack([g.uniform(0, 640, 5000), g.uniform(0, 480, 5000)], axis=-1)
    uv[::50] = np.nan
    x, y, _ = _k.undistort(_k.rig_arrays(CameraRig((cam,))), uv[None, :, 0], uv[None, :, 1])
    ref = cam.undistort_points(uv)
    np.testing.assert_allclose(np.stack([x[0], y[0]], -1), ref, atol=1e-12)
    assert np.array_equal(np.isnan(x[0]), np.isnan(ref[:, 0]))


def test_uncertainty_grows_with_distance_and_shrinks_with_baseline():
    point = np.array([[[2.0, 0.0, 0.7]]])
    motion = Motion(point, ("p",), 1.0)

    def depth_sd(**kw):
        cams = stereo_rig(**kw)
        cov = triangulate(view(motion, cams, 0.0), cams).covariance_m2[0, 0]
        return np.sqrt(cov[1, 1])

    base = depth_sd()
    assert depth_sd(distance_m=6.0) / base == pytest.approx(4.0, rel=0.05)   # ∝ z²
    assert depth_sd(baseline_m=1.0) / base == pytest.approx(0.5, rel=0.05)   # ∝ 1 / b


def test_stereo_triangulation_round_trips_seed_002_calibration():
    # seed 002 §5.2.2, Tables 5.1–5.2; X_R = rodrigues(om) X_L + T, T in mm
    om = np.array([0.00333, 0.08814, -0.00716])
    T = np.array([470.68302, 1.62464, 66.34908])
    fc_l, cc_l = np.array([702.09311, 703.44209]), np.array([354.47879, 265.99827])
    kc_l = np.array([-0.19545, 0.52156, 0.00098, 0.00045, 0.0])
    fc_r, cc_r = np.array([711.62122, 700.62694]), np.array([263.47144, 238.14992])
    kc_r = np.array([0.03456, -0.18577, 0.00441, -0.02036, 0.0])
    alpha_l, alpha_r = 0.0, 0.002                   # a little skew on the right
    K = [np.array([[f[0], a * f[0], c[0]], [0, f[1], c[1]], [0, 0, 1]])
         for f, c, a in ((fc_l, cc_l, alpha_l), (fc_r, cc_r, alpha_r))]
    left = Camera.from_rvec("L", (640, 480), K[0], kc_l, np.zeros(3), np.zeros(3))
    right = Camera.from_rvec("R", (640, 480), K[1], kc_r, om, T / 1000.0)
    g = np.random.default_rng(3)
    XL_true = np.column_stack([g.uniform(-0.3, 0.8, 50), g.uniform(-0.5, 0.5, 50),
                               g.uniform(2.5, 4.0, 50)])                      # metres
    XL, XR = stereo_triangulation(left.project(XL_true).T, right.project(XL_true).T,
                                  om, T, fc_l, cc_l, kc_l, alpha_l, fc_r, cc_r, kc_r, alpha_r)
    assert XL.shape == XR.shape == (3, 50)
    np.testing.assert_allclose(XL.T / 1000.0, XL_true, atol=1e-6)
    np.testing.assert_allclose(XR.T / 1000.0, right.to_camera(XL_true), atol=1e-6)


def test_equals_opencv_for_two_cameras_without_distortion(motion):
    import cv2

    cams = CameraRig(tuple(Camera(c.name, c.size, c.K, np.zeros(5), c.R, c.t)
                           for c in stereo_rig(rng=np.random.default_rng(5))))
    kp = view(motion, cams, 0.0)
    ours = triangulate(kp, cams).motion.positions.reshape(-1, 3)
    flat = kp.xy.reshape(2, -1, 2)
    ok = np.isfinite(flat).all(axis=(0, 2))
    h = cv2.triangulatePoints(cams[0].P, cams[1].P, flat[0, ok].T, flat[1, ok].T)
    np.testing.assert_allclose(ours[ok], (h[:3] / h[3]).T, atol=1e-9)
    # with 0.3 px noise the two linear solutions differ far below the noise error (1 cm)
    kp = view(motion, cams, 0.3)
    ours = triangulate(kp, cams).motion.positions.reshape(-1, 3)
    flat = kp.xy.reshape(2, -1, 2)
    h = cv2.triangulatePoints(cams[0].P, cams[1].P, flat[0, ok].T, flat[1, ok].T)
    assert np.abs(ours[ok] - (h[:3] / h[3]).T).max() < 1e-3


def test_confidence_weighting_can_be_switched_off(motion):
    cams = rig(4)
    kp = view(motion, cams, 0.3)
    conf = np.where(np.isfinite(kp.confidence), 0.5, np.nan)
    conf[2] = np.where(np.isfinite(conf[2]), 1.0, np.nan)
    low = Keypoints2D(kp.xy, conf, kp.names, kp.rate_hz, kp.camera_names)
    plain = triangulate(kp, cams).motion.positions
    np.testing.assert_allclose(triangulate(low, cams, confidence_weighting=False)
                               .motion.positions, plain, atol=1e-12)
    weighted = triangulate(low, cams).motion.positions
    assert np.nanmax(np.abs(weighted - plain)) > 1e-4


def test_invalid_inputs_name_the_field(motion):
    cams = rig(2)
    kp = view(motion, cams, 0.0)
    cases = [((kp, rig(3)), {}, "cameras"),
             ((kp.xy, cams), {}, "keypoints"),
             ((kp, list(cams)), {}, "rig"),
             ((kp, CameraRig((cams[0].with_pose(cams[0].R, cams[0].t), ))), {}, "cameras"),
             ((kp, cams), {"min_cameras": 1}, "min_cameras"),
             ((kp, cams), {"max_reprojection_px": -1.0}, "max_reprojection_px"),
             ((kp, cams), {"consistency_sd": 0.0}, "consistency_sd"),
             ((kp, cams), {"noise_px": 0.0}, "noise_px")]
    for args, kw, field in cases:
        with pytest.raises(InvalidInput) as exc:
            triangulate(*args, **kw)
        assert exc.value.field == field
    renamed = Keypoints2D(kp.xy, kp.confidence, kp.names, kp.rate_hz, ("a", "b"))
    with pytest.raises(InvalidInput) as exc:
        triangulate(renamed, cams)
    assert exc.value.field == "camera_names"
    swapped = Keypoints2D(kp.xy[::-1], kp.confidence[::-1], kp.names, kp.rate_hz,
                          kp.camera_names[::-1])
    np.testing.assert_allclose(triangulate(swapped, cams).motion.positions,
                               triangulate(kp, cams).motion.positions, atol=1e-9)
