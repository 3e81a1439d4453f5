"""Tests of the offline keyframe map (seed 001, §II.B) against analytic and twin truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.io.tum import TUM_FR1_CAMERA, read_tum_sequence
from gaitscope.rgbd.localize import ate_rmse, backproject
from gaitscope.rgbd.mapping import (
    KeyframeMap,
    MapBuilder,
    load_map,
    save_map,
)
from gaitscope.sim.rgbd import RGBDCamera, look_at, make_room

TUM = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "rgbd" / "tum_fr1_rpy"
K = np.array([[262.5, 0.0, 159.5], [0.0, 262.5, 119.5], [0.0, 0.0, 1.0]])


def _centers(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    return -np.einsum("fji,fj->fi", R, t)


@pytest.fixture(scope="module")
def twin_pan():
    """Eight 320×240 views of the empty twin room, panning 6° per frame at 1 m height."""
    cam = RGBDCamera(size=(320, 240), fx=262.5, fy=262.5,
                     room=make_room(center_m=(1.5, 1.0), seed=0))
    poses = [look_at((1.5, 1.0, 1.0), (1.5 + np.cos(a), 1.0 + np.sin(a), 0.7))
             for a in np.deg2rad(np.arange(8) * 6.0)]
    rng = np.random.default_rng(3)
    frames = [cam.render(None, 0, p, rng=rng) for p in poses]
    return (cam, np.stack([f.color for f in frames]), np.stack([f.depth_m for f in frames]),
            np.stack([p[0] for p in poses]), np.stack([p[1] for p in poses]))


def test_backproject_plane_edges_and_holes():
    depth = np.full((240, 320), 2.0)
    depth[:, 200:] = 3.0                          # a depth step at column 200
    depth[50, 50] = np.nan                        # a hole
    uv = np.array([[100.0, 120.0], [199.0, 120.0], [51.0, 50.0], [250.0, 30.0]])
    p = backproject(uv, depth, K, depth_range_m=(0.3, 2.5))
    # analytic: x = (u − cx) z / fx, exact to 1e-12 m
    np.testing.assert_allclose(p[0], [(100 - 159.5) * 2 / 262.5, (120 - 119.5) * 2 / 262.5, 2.0],
                               atol=1e-12)
    assert np.isnan(p[1:]).all()                  # edge, hole neighbour, out of range


def test_map_with_known_poses_matches_room(twin_pan):
    cam, color, depth, R, t = twin_pan
    b = MapBuilder(keyframe_rotation_deg=10.0).build(color, depth, cam.camera((R[0], t[0])),
                                                     R=R, t=t)
    m = b.map_
    assert list(b.keyframes_) == [0, 2, 4, 6]                  # every 12° > 10°
    room = cam.scene
    # every map point lies inside the room (depth noise σ ≈ 1.5e-3 z²: < 5 cm at 4.6 m)
    assert (m.points_m > room.lo_m - 0.05).all() and (m.points_m < room.hi_m + 0.05).all()
    assert len(m) > 300
    n = m.floor_normal
    assert np.rad2deg(np.arccos(n[2])) < 1.0                   # floor z = 0: within 1°
    assert abs(m.floor_offset_m) < 0.01                        # and 1 cm


def test_chained_poses_follow_truth(twin_pan):
    cam, color, depth, R, t = twin_pan
    b = MapBuilder().build(color, depth, cam.camera((R[0], t[0])))
    # chained poses are in the first camera's frame: compare relative to frame 0
    rel_true = R @ R[0].T
    ang = np.rad2deg(np.arccos(np.clip((np.trace(b.R_ @ rel_true.transpose(0, 2, 1),
                                                 axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert ang.max() < 0.5                                     # rotation within 0.5°
    c_true = (_centers(R, t) - _centers(R, t)[0]) @ R[0].T     # in camera-0 axes
    assert np.linalg.norm(_centers(b.R_, b.t_) - c_true, axis=1).max() < 0.02   # 2 cm
    assert (b.inliers_[1:] >= 20).all()


def test_save_load_roundtrip_and_errors(twin_pan, tmp_path):
    cam, color, depth, R, t = twin_pan
    m = MapBuilder().build(color[:2], depth[:2], cam.camera((R[0], t[0])), R=R[:2], t=t[:2]).map_
    path = save_map(m, tmp_path / "room.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room.npz"]     # no temp file left
    back = load_map(path)
    for name in ("points_m", "descriptors", "keyframe", "keyframe_rotation", "K", "floor_normal"):
        np.testing.assert_array_equal(getattr(back, name), getattr(m, name))
    assert back.image_size == (320, 240) and back.floor_offset_m == m.floor_offset_m
    with pytest.raises(InvalidInput, match="folder does not exist"):
        save_map(m, tmp_path / "nowhere" / "room.npz")
    with pytest.raises(InvalidInput, match="not found"):
        load_map(tmp_path / "missing.npz")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(InvalidInput, match="bad.npz"):
        load_map(tmp_path / "bad.npz")
    fields = {k: np.asarray(getattr(m, k)) for k in ("points_m", "descriptors", "keyframe")}
    np.savez(tmp_path / "part.npz", format=1, **fields)
    with pytest.raises(InvalidInput) as err:
        load_map(tmp_path / "part.npz")
    assert err.value.field == "keyframe_rotation" and "part.npz" in str(err.value)
    arrays = {k: np.asarray(getattr(m, k)) for k in KeyframeMap.__dataclass_fields__}
    arrays["descriptors"] = arrays["descriptors"][:, :16]
    np.savez(tmp_path / "shape.npz", format=1, **arrays)
    with pytest.raises(InvalidInput) as err:
        load_map(tmp_path / "shape.npz")
    assert err.value.field == "descriptors"


@pytest.fixture(scope="module")
def tum():
    if not TUM.is_dir():
        pytest.skip("TUM fr1_rpy data absent")
    return read_tum_sequence(TUM)


def test_read_tum_sequence(tum):
    assert tum.color.shape == (50, 480, 640, 3) and tum.depth_m.shape == (50, 480, 640)
    assert tum.gt_dt_s.max() < 0.01                # mocap at 100 Hz: nearest within 5 ms
    # first colour frame 1305031233.693779 → groundtruth.txt row 1305031233.6931, whose
    # position is 1.2759 0.6109 1.5190 (the camera centre, exact to 1e-9 m)
    np.testing.assert_allclose(_centers(tum.R, tum.t)[0], [1.2759, 0.6109, 1.5190], atol=1e-9)
    np.testing.assert_allclose(tum.R @ tum.R.transpose(0, 2, 1), np.tile(np.eye(3), (50, 1, 1)),
                               atol=1e-9)


def test_tum_chained_map_without_ground_truth(tum):
    b = MapBuilder().build(tum.color, tum.depth_m, TUM_FR1_CAMERA)
    assert np.isfinite(b.R_).all()                 # every frame chained
    # ATE after rigid alignment against motion capture: measured 0.026 m; bound 0.05 m
    assert ate_rmse(_centers(b.R_, b.t_), _centers(tum.R, tum.t)) < 0.05
    assert 3 <= len(b.keyframes_) <= 15
