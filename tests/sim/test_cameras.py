"""Virtual cameras: every rendering agrees with its own truth and with OpenCV."""

import cv2
import numpy as np
import pytest

from gaitscope.data import CameraRig, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.sim import walk
from gaitscope.sim.cameras import (
    GRAVITY_M_S2,
    dropped_object,
    look_at,
    marker_names,
    project_markers,
    render_marker_images,
    render_trial,
    rod_views,
    stereo_rig,
)


@pytest.fixture(scope="module")
def trial():
    return walk(duration_s=2.0, rate_hz=100.0)


@pytest.fixture(scope="module")
def rig():
    return stereo_rig(rng=np.random.default_rng(3))


def _grid_motion(n_frames=1, n=12, x0=1.5, y=0.0, z0=0.3, step=0.1, rate_hz=50.0):
    """Points on a vertical plane in front of the rig; no body joints (no occlusion)."""
    gx, gz = np.meshgrid(x0 + step * np.arange(n) + 0.0137, z0 + step * np.arange(n) + 0.0071)
    pts = np.stack([gx.ravel(), np.full(gx.size, y), gz.ravel()], axis=1)
    return Motion(np.broadcast_to(pts, (n_frames, *pts.shape)),
                  tuple(f"m{i}" for i in range(len(pts))), rate_hz)


def test_rig_matches_seed_002_setup():
    rig = stereo_rig(rng=np.random.default_rng(0))
    c0, c1 = (c.center for c in rig)
    assert np.linalg.norm(c1 - c0) == pytest.approx(0.5, abs=0.05)
    for cam in rig:
        assert cam.center[1] == pytest.approx(-3.0, abs=0.05)
        assert 0.5 < cam.center[2] < 0.9
        assert cam.R[2] @ [0, 1, 0] > np.cos(np.deg2rad(5))       # looks across the walkway
        assert cam.K[0, 1] == 0 and cam.size == (640, 480)
    arc = stereo_rig(n_cameras=5, rng=np.random.default_rng(1))
    focus = np.array([2.0, 0.0, 0.7])
    for cam in arc:
        assert np.linalg.norm(cam.center - focus) == pytest.approx(3.0, abs=0.05)
        axis_miss = np.linalg.norm(np.cross(cam.R[2], focus - cam.center))
        assert axis_miss < 0.1                                       # looks at the walkway
    assert stereo_rig().cameras[0].K[0, 0] == 700.0                  # no rng: nominal


def test_projection_equals_cv2_project_points(trial, rig):
    view = project_markers(trial.motion, rig, noise_px=0.0, occlusion=False,
                           rng=np.random.default_rng(0))
    pts = trial.motion.positions.reshape(-1, 3)
    for c, cam in enumerate(rig):
        ref, _ = cv2.projectPoints(pts, cam.rvec, cam.t, cam.K, cam.dist)
        truth = view.truth_xy[c].reshape(-1, 2)
        np.testing.assert_allclose(truth, ref.reshape(-1, 2), atol=1e-6)
        seen = view.visible[c].reshape(-1)
        assert 0.3 < seen.mean() < 1.0
        np.testing.assert_allclose(view.keypoints.xy[c].reshape(-1, 2)[seen], truth[seen],
                                   atol=1e-12)
        # NaN exactly where the point is off the image
        uv = ref.reshape(-1, 2)
        off = (uv < -0.5).any(1) | (uv[:, 0] >= 639.5) | (uv[:, 1] >= 479.5)
        assert not (off & seen).any()


def test_point_behind_trunk_is_hidden_from_the_side_not_from_the_front():
    pos = np.array([[[0, 0, 0.9], [0, 0, 1.45], [0, 0.35, 1.2]]], dtype=float)
    motion = Motion(pos, ("mid_hip", "mid_shoulder", "probe"), 50.0)
    side = look_at("side", (0, -3, 1.2), (0, 0, 1.2))
    front = look_at("front", (3, 0.35, 1.2), (0, 0.35, 1.2))
    view = project_markers(motion, CameraRig((side, front)), noise_px=0.0,
                           rng=np.random.default_rng(0))
    probe = motion.index("probe")
    assert view.occluded[:, 0, probe].tolist() == [True, False]
    assert np.isnan(view.keypoints.xy[0, 0, probe]).all()
    np.testing.assert_allclose(view.keypoints.xy[1, 0, probe], front.project(pos[0, probe]),
                               atol=1e-12)
    assert view.keypoints.confidence[1, 0, probe] == 1.0
    # joint centres on the trunk's axis are not hidden by the trunk itself
    assert not view.occluded[0, 0, :2].any()


def test_far_leg_markers_hidden_near_leg_markers_seen(trial, rig):
    view = project_markers(trial.motion, rig, noise_px=0.0, rng=np.random.default_rng(0))
    names = trial.motion.names
    inside = view.in_image[0]
    for marker, hidden_share in (("knee_lat_r", 0.0), ("ankle_lat_r", 0.0),
                                 ("knee_lat_l", 1.0), ("ankle_lat_l", 1.0)):
        i = names.index(marker)
        assert view.occluded[0, inside[:, i], i].mean() == pytest.approx(hidden_share, abs=0.05)


def test_occlusion_is_skipped_without_body_joints():
    view = project_markers(_grid_motion(), stereo_rig(), noise_px=0.0,
                           rng=np.random.default_rng(0))
    assert not view.occluded.any() and view.visible.mean() > 0.9


def test_pixel_noise_has_the_requested_sd():
    motion = _grid_motion(n_frames=100)
    view = project_markers(motion, stereo_rig(), noise_px=0.5, rng=np.random.default_rng(1))
    err = (view.keypoints.xy - view.truth_xy)[view.visible]
    assert err.size > 20_000
    assert err.std() == pytest.approx(0.5, rel=0.10)
    assert abs(err.mean()) < 0.02


def test_drop_rate_and_dropped_frames_are_all_nan():
    motion = _grid_motion(n_frames=500, n=3)
    view = project_markers(motion, stereo_rig(), drop_rate=0.2, rng=np.random.default_rng(2))
    assert view.dropped.mean() == pytest.approx(0.2, abs=0.04)       # 1000 frames, ~3 SD
    assert np.isnan(view.keypoints.xy[view.dropped]).all()
    assert np.isfinite(view.keypoints.xy[~view.dropped]).all()


@pytest.mark.parametrize("noise_dn", [0.0, 2.0])
def test_rendered_disc_centroids_match_truth(noise_dn):
    cam = stereo_rig(rng=np.random.default_rng(4))[0]
    motion = _grid_motion(n_frames=2, n=8, x0=1.35, z0=0.35, step=0.07)
    images, truth = render_marker_images(motion, cam, [0, 1], noise_dn=noise_dn,
                                         rng=np.random.default_rng(5))
    assert images.shape == (2, 480, 640) and images.dtype == np.uint8
    bg, half = 20.0, 4
    errors, areas = [], []
    for f, p in zip(*np.nonzero(np.isfinite(truth[..., 0])), strict=True):
        cx, cy = np.rint(truth[f, p]).astype(int)
        patch = images[f, cy - half:cy + half + 1, cx - half:cx + half + 1].astype(float) - bg
        w = np.where(patch > 3 * noise_dn, patch, 0.0)
        ys, xs = np.mgrid[cy - half:cy + half + 1, cx - half:cx + half + 1]
        errors.append(np.hypot((w * xs).sum() / w.sum() - truth[f, p, 0],
                               (w * ys).sum() / w.sum() - truth[f, p, 1]))
        depth = cam.to_camera(motion.positions[0, p])[2]
        r_px = cam.K[0, 0] * 0.007 / depth
        areas.append(patch.sum() / (230 - bg) / (np.pi * r_px ** 2))
    assert len(errors) == 128
    assert max(errors) < 0.1
    assert np.mean(areas) == pytest.approx(1.0, abs=0.1)              # r_px = f r / z


def test_body_images_show_suit_and_hide_far_markers(trial, rig):
    images, truth = render_marker_images(trial.motion, rig[0], [100],
                                         rng=np.random.default_rng(0))
    names = [n for n in trial.motion.names if n.endswith("_lat_l")]
    cols = [marker_names(trial.motion).index(n) for n in names]
    assert np.isnan(truth[0, cols]).all()                             # far side: hidden
    assert (images[0] > 30).mean() > 0.02                             # the suit is drawn


def test_rod_spacing_triangulates_exactly(rig):
    rod = rod_views(rig, rng=np.random.default_rng(6), images=True)
    assert np.isfinite(rod.xy).all()
    c0, c1 = rig
    norm = [cam.undistort_points(rod.xy[i]) for i, cam in enumerate(rig)]
    P = [np.hstack([cam.R, cam.t[:, None]]) for cam in (c0, c1)]
    X = cv2.triangulatePoints(P[0], P[1], norm[0].T, norm[1].T)
    X = (X[:3] / X[3]).T
    np.testing.assert_allclose(X, rod.points_m, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(X - X[0], axis=1), rod.spacing_m, atol=1e-6)
    assert rod.points_m[:, 2] == pytest.approx(0.02)                  # lying on the floor
    assert all(img.shape == (480, 640) and img.max() > 150 for img in rod.images)
    standing = rod_views(rig, pose="standing", rng=np.random.default_rng(6))
    np.testing.assert_allclose(np.ptp(standing.points_m[:, 2]), 1.0, atol=1e-12)


def test_dropped_object_release_frame_and_free_fall(rig):
    drop = dropped_object(rig, release_s=0.4, duration_s=3.0, noise_px=0.0,
                          rng=np.random.default_rng(7))
    assert (np.abs(drop.offsets_s) <= 0.5).all() and drop.offsets_s[0] != drop.offsets_s[1]
    v = drop.keypoints.xy[:, :, 0, 1]
    for c in range(len(rig)):
        assert np.isfinite(v[c]).all()
        moved = np.flatnonzero(v[c] > v[c, 0] + 1e-6)[0]
        expected = (drop.release_s - drop.offsets_s[c]) * 50.0
        assert abs(moved - expected) <= 1.0
        assert drop.release_frame()[c] == pytest.approx(expected)
    # z = z0 − g τ²/2 until the impact, then resting on the floor at the end
    tau = drop.times_s - drop.release_s
    falling = (tau > 0) & (drop.times_s < drop.impact_s)
    z = drop.position_m[..., 2]
    np.testing.assert_allclose(z[falling], 1.2 - GRAVITY_M_S2 * tau[falling] ** 2 / 2,
                               atol=1e-12)
    assert drop.impact_s - drop.release_s == pytest.approx(np.sqrt(2 * 1.17 / GRAVITY_M_S2))
    np.testing.assert_allclose(z[:, -5:], 0.03)
    assert (z >= 0.03 - 1e-12).all()


def test_render_trial_puts_each_camera_on_its_own_clock(trial, rig):
    offsets = (0.12, -0.3)
    view = render_trial(trial, rig, start_offsets_s=offsets, noise_px=0.0, duration_s=1.0,
                        rng=np.random.default_rng(8))
    assert view.keypoints.xy.shape[:2] == (2, 51) and view.keypoints.t0_s == 0.0
    np.testing.assert_allclose(view.times_s[:, 0], offsets, atol=1e-12)
    m = trial.motion
    for c, cam in enumerate(rig):
        k = np.arange(51)
        t = offsets[c] + k / 50.0
        inside = t >= 0                                      # before the trial: NaN
        assert np.isnan(view.truth_xy[c, ~inside]).all()
        j = np.rint(t[inside] * 100).astype(int)             # motion sample at that time
        np.testing.assert_allclose(view.truth_xy[c, inside], cam.project(m.positions[j]),
                                   atol=1e-9)


def test_same_seed_same_output(trial, rig):
    def run(seed):
        return render_trial(trial, rig, drop_rate=0.1, rng=np.random.default_rng(seed))

    a, b, c = run(11), run(11), run(12)
    np.testing.assert_array_equal(a.keypoints.xy, b.keypoints.xy)
    np.testing.assert_array_equal(a.offsets_s, b.offsets_s)
    assert not np.array_equal(a.offsets_s, c.offsets_s)
    r1 = rod_views(rig, noise_px=0.3, rng=np.random.default_rng(3))
    r2 = rod_views(rig, noise_px=0.3, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(r1.xy, r2.xy)


@pytest.mark.parametrize("call", [
    lambda m, r: project_markers(m, r, drop_rate=1.0, rng=np.random.default_rng(0)),
    lambda m, r: project_markers(m, r, noise_px=-1, rng=np.random.default_rng(0)),
    lambda m, r: project_markers(m, r, rng=0),
    lambda m, r: stereo_rig(n_cameras=0),
    lambda m, r: rod_views(r, pose="floating", rng=np.random.default_rng(0)),
    lambda m, r: dropped_object(r, release_s=0.0, duration_s=1.0, restitution=1.0,
                                rng=np.random.default_rng(0)),
    lambda m, r: render_trial(Trial(m), r, start_offsets_s=[0.0], rng=np.random.default_rng(0)),
])
def test_bad_input_raises_invalid_input(call):
    with pytest.raises(InvalidInput):
        call(_grid_motion(), stereo_rig())
