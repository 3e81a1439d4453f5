"""The virtual RGB-D camera: exact depth against analytic geometry, the sensor model's
statistics, ORB tracking in the room, and seed 001's robot keeping the subject in view."""

import cv2
import numpy as np
import pytest

from gaitscope.data import Motion, rodrigues_to_matrix
from gaitscope.errors import InvalidInput
from gaitscope.sim import walk
from gaitscope.sim._textures import wall_texture
from gaitscope.sim.rgbd import (
    RGBDCamera,
    look_at,
    make_room,
    render_sequence,
    robot_camera,
    static_camera,
)

SMALL = dict(size=(160, 120), fx=131.25, fy=131.25)   # the 640×480 field of view, 1/4 size


@pytest.fixture(scope="module")
def room():
    return make_room()


@pytest.fixture(scope="module")
def diagonal():
    """Seed 001, §IV.A: a subject walking the diagonal of the 3 m × 2 m area, 30 Hz."""
    m = walk(duration_s=2.5, rate_hz=100).motion
    yaw = np.arctan2(2.0, 3.0)
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    return m.transform(R, np.array([-1.5, -1.0, 0.0]))


def _analytic_plane_depth(cam, R, t, normal, offset_m):
    """Depth at every pixel of the plane normal · X = offset seen from pose (R, t)."""
    w, h = cam.size
    K = cam.K
    v, u = np.mgrid[0:h, 0:w].astype(float)
    ray_c = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones((h, w))], -1)
    centre = -R.T @ t
    return (offset_m - normal @ centre) / (ray_c @ R @ normal)


def test_floor_seen_from_above_has_the_camera_height_as_depth(room):
    cam = RGBDCamera(room=room, **SMALL)
    R, t = look_at((0.5, 0.3, 1.5), (0.5, 0.3, 0.0), up=(1.0, 0.0, 0.0))
    frame = cam.render(None, 0, (R, t), noise=False)
    assert np.isfinite(frame.depth_m).all()
    np.testing.assert_allclose(frame.depth_m, 1.5, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(frame.depth_m, frame.truth.depth_m)


def test_oblique_wall_depth_equals_the_ray_plane_solution(room):
    cam = RGBDCamera(room=room, **SMALL)
    R, t = look_at((1.8, 0.2, 1.3), (3.0, 0.6, 1.1))          # the x_max wall, at ~20°
    R = rodrigues_to_matrix([0.0, 0.0, 0.1]) @ R              # and a roll
    depth = cam.render(None, 0, (R, t), noise=False).depth_m
    expected = _analytic_plane_depth(cam, R, t, np.array([1.0, 0.0, 0.0]), room.hi_m[0])
    assert np.isfinite(depth).all()
    np.testing.assert_allclose(depth, expected, rtol=0, atol=1e-9)


def test_box_top_depth(room):
    lo, hi = room.boxes_m[1]
    top = (lo + hi) / 2
    top[2] = hi[2]
    cam = RGBDCamera(room=room, size=(160, 120), fx=600.0, fy=600.0)  # footprint 0.2 m
    R, t = look_at(top + [0, 0, 0.8], top, up=(1.0, 0.0, 0.0))
    depth = cam.render(None, 0, (R, t), noise=False).depth_m
    np.testing.assert_allclose(depth, 0.8, rtol=0, atol=1e-9)


def test_capsule_depth_at_centre_pixel_and_width(room):
    # one vertical shank capsule (radius 0.05 m at 1.75 m), axis 2 m ahead of the camera
    motion = Motion(np.array([[[2.0, 0.0, 1.2], [2.0, 0.0, 0.8]]]), ("knee_r", "ankle_r"),
                    rate_hz=30.0)
    cam = RGBDCamera(room=room, size=(161, 121), fx=131.25, fy=131.25, cx=80.0, cy=60.0)
    R, t = look_at((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
    frame = cam.render(motion, 0, (R, t), noise=False, height_m=1.75)
    assert frame.truth.body_mask[60, 80]
    assert frame.depth_m[60, 80] == pytest.approx(2.0 - 0.05, abs=1e-9)
    # its silhouette on the centre row: |u − cx| ≤ f tan(asin(r / D)) = 3.28 px
    assert frame.truth.body_mask[60].sum() == 7
    np.testing.assert_allclose(frame.truth.joints_m, [[0.0, -0.2, 2.0], [0.0, 0.2, 2.0]],
                               atol=1e-12)


def test_depth_noise_grows_with_z_squared(room):
    cam = RGBDCamera(room=room, **SMALL)
    R, t = look_at((0.0, 0.0, 1.3), (3.0, 0.0, 1.3))          # x_max wall, 3 m, head-on
    frame = cam.render(None, 0, (R, t), rng=np.random.default_rng(3))
    wall = np.abs(frame.truth.depth_m - 3.0) < 1e-9
    z = frame.depth_m[wall & np.isfinite(frame.depth_m)]
    assert wall.sum() > 10_000 and z.size > 0.95 * wall.sum()
    assert np.std(z) == pytest.approx(1.5e-3 * 3.0**2, rel=0.2)
    assert np.mean(z) == pytest.approx(3.0, abs=1e-3)
    np.testing.assert_allclose(z * 1000, np.round(z * 1000), atol=1e-6)   # whole mm


def test_holes_plausible_with_noise_and_absent_without(room, diagonal):
    cam = RGBDCamera(room=room, **SMALL)
    path = robot_camera(diagonal, room=room)
    m30 = diagonal.resample(30)
    noisy = cam.render(m30, 40, path.pose(40), rng=np.random.default_rng(0))
    clean = cam.render(m30, 40, path.pose(40), noise=False)
    holes = np.isnan(noisy.depth_m)
    assert 0.003 < holes.mean() < 0.15
    assert not np.isnan(clean.depth_m).any()
    # the silhouette's edge pixels drop out at about the set rate (0.5)
    mask = noisy.truth.body_mask
    edge = mask ^ cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert 0.3 < holes[edge].mean() < 0.8


def test_orb_tracks_the_room_and_pnp_recovers_the_pose(room):
    cam = RGBDCamera(room=room)                                # 640×480 (seed 001, §IV.A)
    K = cam.K
    R1, t1 = look_at((-2.0, -0.5, 1.0), (1.0, 0.3, 0.9))
    R2 = rodrigues_to_matrix(np.deg2rad([0.8, -1.5, 0.5])) @ R1
    c2 = -R1.T @ t1 + [0.04, -0.03, 0.01]
    t2 = -R2 @ c2
    f1 = cam.render(None, 0, (R1, t1), rng=1)
    f2 = cam.render(None, 0, (R2, t2), rng=2)
    orb = cv2.ORB_create(nfeatures=2000, scaleFactor=1.2, nlevels=4)   # seed 001, Table II
    k1, d1 = orb.detectAndCompute(cv2.cvtColor(f1.color, cv2.COLOR_BGR2GRAY), None)
    k2, d2 = orb.detectAndCompute(cv2.cvtColor(f2.color, cv2.COLOR_BGR2GRAY), None)
    assert min(len(k1), len(k2)) >= 300
    matches = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True).match(d1, d2)
    uv1 = np.array([k1[m.queryIdx].pt for m in matches])
    uv2 = np.array([k2[m.trainIdx].pt for m in matches])
    ij = np.round(uv1).astype(int)
    z = f1.depth_m[ij[:, 1], ij[:, 0]]
    ok = np.isfinite(z)
    ray = np.column_stack([(uv1[:, 0] - K[0, 2]) / K[0, 0], (uv1[:, 1] - K[1, 2]) / K[1, 1],
                           np.ones(len(z))])
    world = (ray[ok] * z[ok, None] - t1) @ R1
    found, rvec, tvec, inliers = cv2.solvePnPRansac(world, uv2[ok], K, None,
                                                    reprojectionError=2.0)
    assert found and len(inliers) > 100
    R_est = rodrigues_to_matrix(rvec.ravel())
    angle_deg = np.degrees(np.arccos(np.clip((np.trace(R_est @ R2.T) - 1) / 2, -1, 1)))
    assert np.linalg.norm(-R_est.T @ tvec.ravel() - c2) < 0.02
    assert angle_deg < 1.0


@pytest.mark.parametrize("side", ["front", "behind"])
def test_robot_keeps_the_subject_in_view_at_1_to_3_m(room, diagonal, side):
    cam = RGBDCamera(room=room)
    path = robot_camera(diagonal, side=side, room=room, rng=np.random.default_rng(4))
    hip = diagonal.resample(30)["mid_hip"]
    assert len(path) == len(hip)
    w, h = cam.size
    for i in range(len(path)):
        uv = cam.camera(path.pose(i)).project(hip[i])
        assert 0 <= uv[0] < w and 0 <= uv[1] < h
    dist = np.linalg.norm(hip - path.centers_m, axis=1)
    assert dist.min() >= 1.0 and dist.max() <= 3.0
    assert np.all((path.centers_m[:, :2] > room.lo_m[:2]) & (path.centers_m[:, :2] < room.hi_m[:2]))
    speed = np.linalg.norm(np.diff(path.centers_m, axis=0), axis=1) * 30
    assert speed.max() < 2.5                                   # smooth: no jumps
    assert abs(np.median(path.centers_m[:, 2]) - 1.0) < 0.01   # camera at ~1 m


def test_same_seed_same_frames(room, diagonal):
    cam = RGBDCamera(room=room, **SMALL)
    m30 = diagonal.resample(30)
    path = robot_camera(diagonal, room=room, rng=np.random.default_rng(9))
    again = robot_camera(diagonal, room=room, rng=np.random.default_rng(9))
    np.testing.assert_array_equal(path.R, again.R)
    a = cam.render(m30, 20, path.pose(20), rng=np.random.default_rng(5))
    b = cam.render(m30, 20, path.pose(20), rng=np.random.default_rng(5))
    c = cam.render(m30, 20, path.pose(20), rng=np.random.default_rng(6))
    np.testing.assert_array_equal(a.color, b.color)
    np.testing.assert_array_equal(a.depth_m, b.depth_m)
    assert not np.array_equal(a.depth_m, c.depth_m, equal_nan=True)
    # textures are drawn from the seed alone
    tex = [wall_texture(np.random.default_rng(s), 200, 100, 100.0, (200, 210, 220))
           for s in (1, 1, 2)]
    np.testing.assert_array_equal(tex[0], tex[1])
    assert np.abs(tex[0].astype(int) - tex[2]).mean() > 5


def test_sequence_truth_is_consistent(room, diagonal):
    cam = RGBDCamera(room=room, **SMALL)
    path = robot_camera(diagonal, room=room)
    seq = render_sequence(diagonal, path, camera=cam, rng=np.random.default_rng(1),
                          frames=slice(0, None, 25))
    m30 = diagonal.resample(30)
    assert len(seq) == 4 and seq.color.shape == (4, 120, 160, 3)
    assert seq.rate_hz == pytest.approx(30 / 25) and seq.joints.frame == "camera"
    hip = seq.joints["mid_hip"]
    expected = np.einsum("fij,fj->fi", path.R[::25], m30["mid_hip"][::25]) + path.t[::25]
    np.testing.assert_allclose(hip, expected, atol=1e-12)
    # the hip centre lies inside the pelvis capsule: its pixel sees the body, in front of it
    for k in range(len(seq)):
        u, v, _ = cam.K @ (hip[k] / hip[k, 2])
        i, j = int(round(v)), int(round(u))
        assert seq.body_mask[k, i, j]
        assert 0 < hip[k, 2] - seq.depth_true_m[k, i, j] < 0.15


def test_static_camera_and_invalid_input(room, diagonal):
    path = static_camera(diagonal, rate_hz=30)
    assert len(path) == diagonal.resample(30).n_frames
    np.testing.assert_allclose(path.centers_m, np.tile([-2.7, 0.0, 1.0], (len(path), 1)),
                               atol=1e-12)
    cam = RGBDCamera(room=room, **SMALL)
    with pytest.raises(InvalidInput, match="rng"):
        cam.render(None, 0, path.pose(0))
    with pytest.raises(InvalidInput, match="outside the room"):
        cam.render(None, 0, look_at((5.0, 0.0, 1.0), (0.0, 0.0, 1.0)), noise=False)
    with pytest.raises(InvalidInput, match="poses"):
        render_sequence(diagonal, static_camera(3), camera=cam, noise=False)
    with pytest.raises(InvalidInput):
        RGBDCamera(range_m=(2.0, 1.0))
