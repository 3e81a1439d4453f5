"""The RGB-D pipeline on the twin: a still camera levelled on the floor it sees, a moving
camera localised in the room's map, the canonical frame, and the command line."""

import json

import numpy as np
import pytest

from gaitscope.pipelines.rgbd import run_rgbd
from gaitscope.rgbd import MapBuilder
from gaitscope.sim.scenes import rgbd_robot, write_scene
from tests.cli.test_app import run
from tests.rgbd.test_capture import exact_keypoints as _exact

LOWER = tuple(f"{j}_{s}" for j in ("hip", "knee", "ankle", "heel", "toe") for s in "lr")


def test_still_camera_levelled_on_the_floor():
    seq = rgbd_robot(seed=0, moving=False, image_size=(320, 240)).sensors["rgbd"]
    kp, cam = _exact(seq)
    r = run_rgbd(seq.color, seq.depth_m, kp, cam, analyze=False)
    assert set(r.modes) == {"static"}
    # the world is the camera's frame turned onto the floor it sees: the truth's soles
    # (heel/toe centres, 2–4 cm above the floor) land within 2 cm of their height
    R0, t0 = r.camera.R[0], r.camera.t[0]
    truth = seq.joints.select(LOWER).transform(R0.T, -R0.T @ t0)
    feet = truth.select([f"{p}_{s}" for p in ("heel", "toe") for s in "lr"]).positions
    assert np.nanmin(feet[..., 2]) == pytest.approx(0.0, abs=0.03)
    err = np.linalg.norm(r.raw.select(LOWER).positions - truth.positions, axis=-1)
    # exact 2D joints: lifting errs by ~1 cm where the joint is seen (measured median
    # 7 mm); occluded joints take the occluder's depth (the tail)
    assert np.nanmedian(err) < 0.02
    detected = np.isfinite(kp.xy[0][:, [kp.names.index(n) for n in LOWER], 0])
    assert np.isfinite(err).sum() >= 0.95 * detected.sum() and detected.sum() > 100


@pytest.fixture(scope="module")
def moving():
    sc = rgbd_robot(seed=0, moving=True, n_frames=16, survey_frames=24)
    return sc


def test_moving_camera_localised_in_the_map(moving):
    seq = moving.sensors["rgbd"]
    kp, cam = _exact(seq)
    c, d, R, t = moving.sensors["survey"]
    m = MapBuilder().build(c, d, cam, R=R, t=t).map_
    r = run_rgbd(seq.color, seq.depth_m, kp, cam, keyframe_map=m, analyze=False)
    assert np.mean(r.modes == "lost") < 0.1
    cam_err = np.linalg.norm(r.camera.centers_m - seq.path.centers_m, axis=1)
    assert np.nanmedian(cam_err) < 0.03                  # measured ~6 mm at 640×480
    err = np.linalg.norm(r.raw.select(LOWER).positions
                         - moving.trial.motion.resample(30.0).select(LOWER).positions[:16],
                         axis=-1)
    assert np.nanmedian(err) < 0.05


def test_rgbd_commands(moving, tmp_path, capsys):
    write_scene(moving, tmp_path)
    code, out, err = run(["rgbd-map", "--color", str(tmp_path / "map_frames" / "rgb"),
                          "--depth", str(tmp_path / "map_frames" / "depth"),
                          "--intrinsics", str(tmp_path / "camera.toml"),
                          "--poses", str(tmp_path / "map_frames" / "poses.txt"),
                          "--out", str(tmp_path / "room.npz")], capsys)
    assert code in (0, None), err
    assert "floor normal (0.000, 0.000, 1.000)" in out
    code, out, err = run(["rgbd", "--color", str(tmp_path / "rgb"),
                          "--depth", str(tmp_path / "depth"),
                          "--intrinsics", str(tmp_path / "camera.toml"),
                          "--keypoints", str(tmp_path / "keypoints"),
                          "--map", str(tmp_path / "room.npz"),
                          "--out", str(tmp_path / "out")], capsys)
    assert code in (0, None), err
    summary = json.loads((tmp_path / "out" / "rgbd.json").read_text())
    assert summary["frames"] == 16
    code, _, err = run(["rgbd", "--color", str(tmp_path / "rgb"),
                        "--depth", str(tmp_path / "map_frames" / "depth"),
                        "--intrinsics", str(tmp_path / "camera.toml"),
                        "--keypoints", str(tmp_path / "keypoints"),
                        "--out", str(tmp_path / "bad")], capsys)
    assert code == 2 and "24 depth frames for 16 colour frames" in err
    assert not (tmp_path / "bad").exists()
