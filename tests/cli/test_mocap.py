"""The capture commands end to end on the twin: simulate → calibrate → mocap, and their
one-line errors."""

import json

import numpy as np
import pytest

from gaitscope import io
from tests.cli.test_app import run


@pytest.fixture(scope="module")
def scene_dir(tmp_path_factory):
    from gaitscope.sim.scenes import stereo_lab, write_scene

    out = tmp_path_factory.mktemp("lab")
    write_scene(stereo_lab(seed=2, duration_s=3.0, calibration_views=8, extrinsic_views=8),
                out)
    return out


def test_calibrate_then_mocap(scene_dir, tmp_path, capsys):
    toml = tmp_path / "rig.toml"
    code, out, err = run(["calibrate", str(scene_dir / "calibration"), "--out", str(toml)],
                         capsys)
    assert code in (0, None), err
    report = json.loads((tmp_path / "rig_report.json").read_text())
    truth = io.read(scene_dir / "calibration.toml")
    for cam in truth:
        fx = report["cameras"][cam.name]["parameters"]["fx"]
        assert fx == pytest.approx(cam.K[0, 0], rel=0.005)
    assert report["extrinsic"]["rms_px"] < 0.3
    code, out, err = run(["mocap", "--calibration", str(toml),
                          "--tracks", str(scene_dir / "markers.npz"),
                          "--drop", str(scene_dir / "drop.npz"),
                          "--subject", str(scene_dir / "truth.c3d"),
                          "--out", str(tmp_path / "mocap")], capsys)
    assert code in (0, None), err
    assert "g = 9.8" in out
    back = io.read(tmp_path / "mocap" / "trial.c3d")
    assert back.motion.n_points == 40
    quality = json.loads((tmp_path / "mocap" / "reconstruction.json").read_text())
    offsets = np.load(scene_dir / "markers.npz")["offsets_s"]
    np.testing.assert_allclose(np.array(quality["offsets_ms"]) / 1000,
                               offsets - offsets[0], atol=2e-3)
    assert (tmp_path / "mocap" / "angles.mot").exists()
    # the calibration's own checks travel with the capture, into its report
    cal = quality["calibration"]
    assert cal["report"] == "rig_report.json"
    assert cal["extrinsic_rms_px"] == pytest.approx(report["extrinsic"]["rms_px"])
    assert set(cal["intrinsic_rms_px"]) == set(report["cameras"])
    from gaitscope.report.sections import quality_facts
    from gaitscope.results import load_result

    facts = dict(quality_facts(load_result(tmp_path / "mocap")))
    assert facts["extrinsic reprojection RMS (px)"] == f"{report['extrinsic']['rms_px']:.3f}"


def test_calibrate_errors_are_one_line(scene_dir, tmp_path, capsys):
    import shutil

    broken = tmp_path / "calib"
    shutil.copytree(scene_dir / "calibration" / "intrinsic", broken / "intrinsic")
    code, _, err = run(["calibrate", str(broken), "--out", str(tmp_path / "x.toml")], capsys)
    assert code == 2 and "no extrinsic/ folder" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.toml").exists()
    empty = tmp_path / "blank" / "intrinsic" / "cam0"
    empty.mkdir(parents=True)
    import cv2

    for k in range(3):
        cv2.imwrite(str(empty / f"{k}.png"), np.full((120, 160), 128, np.uint8))
    code, _, err = run(["calibrate", str(tmp_path / "blank")], capsys)
    assert code == 2 and "no checkerboard" in err


def test_mocap_errors_are_one_line(scene_dir, tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    code, _, err = run(["mocap", "--calibration", str(scene_dir / "calibration.toml"),
                        "--tracks", str(bad)], capsys)
    assert code == 2 and "bad.npz" in err
    missing = tmp_path / "missing.npz"
    np.savez(missing, xy=np.zeros((2, 3, 1, 2)), names=np.array(["a"]))
    code, _, err = run(["mocap", "--calibration", str(scene_dir / "calibration.toml"),
                        "--tracks", str(missing)], capsys)
    assert code == 2 and "rate_hz" in err and "missing" in err
    code, _, err = run(["mocap", "--calibration", str(scene_dir / "markers.npz"),
                        "--tracks", str(scene_dir / "markers.npz")], capsys)
    assert code == 2 and "not a camera calibration" in err


def test_mocap_people_from_openpose_folders(tmp_path, capsys):
    from gaitscope.camera.associate import merge_detections
    from gaitscope.data import CameraRig
    from tests.camera.test_associate import RATE_HZ, make_scene

    rig, motions, kps = make_scene(4, 4)
    dets, _ = merge_detections(kps, rng=np.random.default_rng(0))
    folders = []
    for c, cam in enumerate(rig):
        folder = tmp_path / cam.name
        folder.mkdir()
        for f, people in enumerate(dets[c]):
            doc = {"version": 1.3, "people": [
                {"person_id": [-1], "pose_keypoints_2d":
                 np.nan_to_num(p, nan=0.0).ravel().tolist()} for p in people]}
            (folder / f"walk_{f:012d}_keypoints.json").write_text(json.dumps(doc))
        folders += ["--keypoints", str(folder)]
    io.write(tmp_path / "rig.toml", CameraRig(tuple(rig)))
    code, out, err = run(["mocap", "--calibration", str(tmp_path / "rig.toml"), *folders,
                          "--rate-hz", str(RATE_HZ), "--people", "--out",
                          str(tmp_path / "out")], capsys)
    assert code in (0, None), err
    assert "3 people found" in out
    for k in (1, 2, 3):
        back = io.read(tmp_path / "out" / f"person_{k}" / "trial.trc")
        assert "knee_l" in back.names
