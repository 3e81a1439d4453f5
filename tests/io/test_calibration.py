"""Pose2Sim / anipose calibration TOML: reading, writing, round trips, robustness."""

from __future__ import annotations

import tomllib

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Camera, CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io.calibration import (
    read_calibration_metadata,
    read_calibration_toml,
    write_calibration_toml,
)
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

# Exactly as Pose2Sim's toml_write formats it (its demo Calib.toml, cam_01 and cam_02).
POSE2SIM = """\
[cam_01]
name = "cam_01"
size = [ 1088.0, 1920.0]
matrix = [ [ 1681.244873046875, 0.0, 532.97369384375], [ 0.0, 1681.075439453125, 948.137390140625], [ 0.0, 0.0, 1.0]]
distortions = [ -0.000721609375, 0.002187234375, 9.5e-06, 1.078125e-05]
rotation = [ 1.6882754799999993, 1.0483220499999997, -0.41955852000000016]
translation = [ 0.32110488999999953, 0.9563320600000009, 2.8907130499999996]
fisheye = false

[cam_02]
name = "cam_02"
size = [ 1088.0, 1920.0]
matrix = [ [ 1673.729614265625, 0.0, 534.494567875], [ 0.0, 1673.79724121875, 963.225891109375], [ 0.0, 0.0, 1.0]]
distortions = [ -0.000747609375, 0.00213728125, 1.51875e-05, 4.546875e-06]
rotation = [ 1.34975875, 1.5963809099999993, -1.1983285799999999]
translation = [ -0.1115282900000002, 0.7766184800000001, 3.0675519599999994]
fisheye = false

[metadata]
adjusted = false
error = 0.0
"""  # noqa: E501

# As aniposelib's CameraGroup.dump writes it (old `toml` package: trailing commas, int
# sizes, 5 distortions, no fisheye key), translation in the board's unit (mm).
ANIPOSE = """\
[cam_0]
name = "cam088"
size = [ 1440, 1080,]
matrix = [ [ 1852.4059883563652, 0.0, 719.5,], [ 0.0, 1852.4059883563652, 539.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.03617269969805811, 0.0, 0.0, 0.0, 0.0,]
rotation = [ -0.0017222068652836759, -0.0017660019086589327, -0.004590121306089567,]
translation = [ 2.5517119183276713, -2.7696043565510524, -18.17036813575914,]

[cam_1]
name = "cam091"
size = [ 1440, 1080,]
matrix = [ [ 1935.9928441823383, 0.0, 719.5,], [ 0.0, 1935.9928441823383, 539.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.31335387778001184, 0.0, 0.0, 0.0, 0.0,]
rotation = [ -0.22567280935134637, -2.982027267048808, 0.38741210057825076,]
translation = [ 117.3672986155046, 262.4968784063239, 1478.8177605708502,]

[metadata]
adjusted = true
error = 1.6680509250648916
"""  # noqa: E501


def _write(tmp_path, text, name="calib.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _rig(n=3, seed=0) -> CameraRig:
    rng = np.random.default_rng(seed)
    cams = []
    for i in range(n):
        K = np.array([[rng.uniform(500, 2000), rng.uniform(-1, 1), rng.uniform(300, 700)],
                      [0.0, rng.uniform(500, 2000), rng.uniform(200, 500)], [0, 0, 1]])
        dist = rng.normal(0, 0.05, 5)
        cams.append(Camera.from_rvec(f"cam{i}", (1280, 720), K, dist, rng.normal(0, 1.5, 3),
                                     rng.normal(0, 2, 3)))
    return CameraRig(tuple(cams))


def test_reads_pose2sim_file(tmp_path):
    rig = read_calibration_toml(_write(tmp_path, POSE2SIM))
    assert rig.names == ("cam_01", "cam_02")
    c = rig["cam_02"]
    assert c.size == (1088, 1920)
    assert c.K[0, 0] == 1673.729614265625 and c.K[1, 2] == 963.225891109375
    np.testing.assert_array_equal(c.dist, [-0.000747609375, 0.00213728125, 1.51875e-05,
                                           4.546875e-06, 0.0])
    np.testing.assert_array_equal(c.t, [-0.1115282900000002, 0.7766184800000001,
                                        3.0675519599999994])
    R = cv2.Rodrigues(np.array([1.34975875, 1.5963809099999993, -1.1983285799999999]))[0]
    np.testing.assert_array_equal(c.R, R)
    assert read_calibration_metadata(tmp_path / "calib.toml") == {"adjusted": False,
                                                                  "error": 0.0}


def test_reads_anipose_file_in_mm(tmp_path):
    path = _write(tmp_path, ANIPOSE)
    rig = read_calibration_toml(path, length_unit="mm")
    assert rig.names == ("cam088", "cam091")
    assert rig[1].size == (1440, 1080)
    assert rig[1].dist[0] == -0.31335387778001184
    np.testing.assert_allclose(rig[1].t, [0.1173672986155046, 0.2624968784063239,
                                          1.4788177605708502], rtol=1e-15)
    in_m = read_calibration_toml(path)
    np.testing.assert_allclose(in_m[1].t, rig[1].t * 1000, rtol=1e-15)
    assert read_calibration_metadata(path)["error"] == 1.6680509250648916


def test_round_trip_is_exact(tmp_path):
    rig = _rig(3)
    path = tmp_path / "out.toml"
    write_calibration_toml(path, rig)
    back = read_calibration_toml(path)
    assert back.names == rig.names
    for a, b in zip(rig, back, strict=True):
        assert a.size == b.size
        np.testing.assert_array_equal(a.K, b.K)
        np.testing.assert_array_equal(a.dist, b.dist)
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_allclose(a.R, b.R, rtol=0, atol=1e-15)  # via a Rodrigues vector
    # the text holds each float's repr: the same numbers parse back
    doc = tomllib.loads(path.read_text())
    assert doc["cam_02"]["translation"] == rig[1].t.tolist()
    assert doc["cam_02"]["rotation"] == rig[1].rvec.tolist()
    # written → read → written gives the same file, numbers to the last bit but R's
    write_calibration_toml(tmp_path / "again.toml", back)
    again = tomllib.loads((tmp_path / "again.toml").read_text())
    for key in doc:
        if key == "metadata":
            continue
        for field in ("name", "size", "matrix", "distortions", "translation", "fisheye"):
            assert again[key][field] == doc[key][field]
        np.testing.assert_allclose(again[key]["rotation"], doc[key]["rotation"], atol=1e-15)
    # same pixels, to 1e-9 px
    X = np.random.default_rng(1).normal([0, 0, 0], 0.3, (20, 3))
    ok = np.isfinite(rig.project(X))
    np.testing.assert_allclose(back.project(X)[ok], rig.project(X)[ok], atol=1e-9)


def test_round_trip_in_mm(tmp_path):
    rig = _rig(2, seed=3)
    path = tmp_path / "mm.toml"
    write_calibration_toml(path, rig, length_unit="mm")
    doc = tomllib.loads(path.read_text())
    np.testing.assert_allclose(doc["cam_01"]["translation"], rig[0].t * 1000, rtol=1e-15)
    back = read_calibration_toml(path, length_unit="mm")
    for a, b in zip(rig, back, strict=True):
        np.testing.assert_allclose(b.t, a.t, rtol=1e-15)


def test_written_layout_matches_pose2sim(tmp_path):
    rig = read_calibration_toml(_write(tmp_path, POSE2SIM))
    write_calibration_toml(tmp_path / "w.toml", rig)
    ours = tomllib.loads((tmp_path / "w.toml").read_text())
    theirs = tomllib.loads(POSE2SIM)
    assert list(ours) == list(theirs)
    for key in ("cam_01", "cam_02"):
        assert list(ours[key]) == list(theirs[key])  # same keys, same order
        for field in ("name", "size", "matrix", "distortions", "translation", "fisheye"):
            assert ours[key][field] == theirs[key][field], field
        np.testing.assert_allclose(ours[key]["rotation"], theirs[key]["rotation"], atol=1e-15)
        assert all(isinstance(v, float) for v in ours[key]["size"])  # floats, as Pose2Sim
    assert ours["metadata"] == {"adjusted": False, "error": 0.0}


def test_k3_and_skew_are_kept(tmp_path):
    rig = _rig(1, seed=5)
    write_calibration_toml(tmp_path / "k3.toml", rig, metadata={"adjusted": True, "error": 0.4})
    doc = tomllib.loads((tmp_path / "k3.toml").read_text())
    assert len(doc["cam_01"]["distortions"]) == 5
    assert doc["cam_01"]["matrix"][0][1] == rig[0].K[0, 1] != 0
    assert read_calibration_metadata(tmp_path / "k3.toml") == {"adjusted": True, "error": 0.4}


def test_table_names_sort_in_rig_order(tmp_path):
    rig = _rig(12, seed=2)
    write_calibration_toml(tmp_path / "many.toml", rig)
    doc = tomllib.loads((tmp_path / "many.toml").read_text())
    keys = [k for k in doc if k != "metadata"]
    assert keys == sorted(keys)  # anipose sorts the table names
    assert [doc[k]["name"] for k in keys] == list(rig.names)


@pytest.mark.parametrize("field", ["name", "size", "matrix", "distortions", "rotation",
                                   "translation"])
def test_missing_field_names_file_and_key(tmp_path, field):
    text = "\n".join(line for line in POSE2SIM.splitlines()
                     if not line.startswith(f"{field} = ") or "cam_02" in line)
    path = _write(tmp_path, text)
    with pytest.raises(InvalidInput) as info:
        read_calibration_toml(path)
    assert str(path) in str(info.value)
    assert f"[cam_01].{field}" in str(info.value)
    assert "missing" in str(info.value)


def test_fisheye_is_refused_clearly(tmp_path):
    path = _write(tmp_path, POSE2SIM.replace("fisheye = false", "fisheye = true", 1))
    with pytest.raises(InvalidInput, match=r"\[cam_01\]\.fisheye.*not supported") as info:
        read_calibration_toml(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(("old", "new", "field"), [
    ("size = [ 1088.0, 1920.0]", "size = [ 1088.5, 1920.0]", "size"),
    ("size = [ 1088.0, 1920.0]", "size = [ 1088.0]", "size"),
    ("[ 0.0, 0.0, 1.0]]", "[ 0.0, 0.0]]", "matrix"),
    ("[ 0.0, 0.0, 1.0]]", "[ 0.0, 0.0, 2.0]]", "matrix"),
    ("distortions = [ -0.000721609375, ", "distortions = [ ", "distortions"),
    ("rotation = [ 1.6882754799999993,", 'rotation = [ "x",', "rotation"),
    ("translation = [ 0.32110488999999953,", "translation = [ nan,", "translation"),
    ("translation = [ 0.32110488999999953,", "translation = [ true,", "translation"),
    ('name = "cam_01"', "name = 3", "name"),
    ("fisheye = false", 'fisheye = "no"', "fisheye"),
])
def test_malformed_field(tmp_path, old, new, field):
    path = _write(tmp_path, POSE2SIM.replace(old, new, 1))
    with pytest.raises(InvalidInput) as info:
        read_calibration_toml(path)
    assert str(path) in str(info.value) and f"[cam_01].{field}" in str(info.value)


def test_moving_camera_and_empty_files_are_refused(tmp_path):
    moving = POSE2SIM.replace(
        "matrix = [ [ 1681.244873046875, 0.0, 532.97369384375], [ 0.0, 1681.075439453125, "
        "948.137390140625], [ 0.0, 0.0, 1.0]]",
        "matrix = [[[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]]]")
    with pytest.raises(InvalidInput, match="moving or zooming"):
        read_calibration_toml(_write(tmp_path, moving, "moving.toml"))
    with pytest.raises(InvalidInput, match="no camera table"):
        read_calibration_toml(_write(tmp_path, "[metadata]\nerror = 0.0\n", "empty.toml"))
    with pytest.raises(InvalidInput, match="camera table"):
        read_calibration_toml(_write(tmp_path, "version = 2\n", "scalar.toml"))
    with pytest.raises(InvalidInput, match="does not exist"):
        read_calibration_toml(tmp_path / "nope.toml")
    with pytest.raises(InvalidInput, match="length unit"):
        read_calibration_toml(_write(tmp_path, POSE2SIM), length_unit="furlong")


def test_duplicate_names_and_bad_metadata(tmp_path):
    with pytest.raises(InvalidInput):
        read_calibration_toml(_write(tmp_path, POSE2SIM.replace('"cam_02"', '"cam_01"')))
    with pytest.raises(InvalidInput, match="metadata"):
        write_calibration_toml(tmp_path / "x.toml", _rig(1), metadata={"when": object()})
    assert not (tmp_path / "x.toml").exists()


def test_other_toml_readers_agree(tmp_path):
    toml = pytest.importorskip("toml")  # the package Pose2Sim and anipose read with
    rig = _rig(2, seed=7)
    write_calibration_toml(tmp_path / "w.toml", rig)
    theirs = toml.loads((tmp_path / "w.toml").read_text())
    assert theirs == tomllib.loads((tmp_path / "w.toml").read_text())


@fuzz_settings
@given(data=mutated(POSE2SIM.encode()))
def test_fuzz_mutated(data):
    only_invalid_input(read_calibration_toml, data, ".toml")


@fuzz_settings
@given(data=st.one_of(st.binary(max_size=512), st.text(max_size=512).map(str.encode)))
def test_fuzz_random(data):
    only_invalid_input(read_calibration_toml, data, ".toml")
