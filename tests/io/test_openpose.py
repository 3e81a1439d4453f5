"""OpenPose JSON folders: reading, person choice, padding, round trip, robustness."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.io.openpose import read_openpose, write_openpose
from gaitscope.skeleton import keypoint_names
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

N = 25  # BODY_25


def _person(kp: np.ndarray, pid: int = -1) -> dict:
    """An OpenPose person from ``kp (points, 3)`` (x, y, c), as OpenPose writes it."""
    return {"person_id": [pid], "pose_keypoints_2d": np.asarray(kp, float).ravel().tolist(),
            "face_keypoints_2d": [], "hand_left_keypoints_2d": [],
            "hand_right_keypoints_2d": [], "pose_keypoints_3d": [], "face_keypoints_3d": [],
            "hand_left_keypoints_3d": [], "hand_right_keypoints_3d": []}


def _frames(folder: Path, frames: list[list[dict]], *, stem: str = "walk",
            numbers: list[int] | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i, people in zip(numbers or range(len(frames)), frames, strict=True):
        doc = {"version": 1.3, "people": people}
        (folder / f"{stem}_{i:012d}_keypoints.json").write_text(json.dumps(doc))
    return folder


def _kp(seed: int, n: int = N, conf: float | None = None) -> np.ndarray:
    rng = np.random.default_rng(seed)
    kp = np.column_stack([rng.uniform(0, 1920, n), rng.uniform(0, 1080, n),
                          rng.uniform(0.1, 1.0, n) if conf is None else np.full(n, conf)])
    return kp


def test_reads_one_camera(tmp_path):
    kps = [_kp(i) for i in range(3)]
    kps[1][4] = 0.0  # wrist_r not detected
    folder = _frames(tmp_path / "cam_left", [[_person(k)] for k in kps])
    out = read_openpose(folder, rate_hz=30.0, model="body25")
    assert isinstance(out, Keypoints2D)
    assert out.xy.shape == (1, 3, N, 2) and out.confidence.shape == (1, 3, N)
    assert out.names == keypoint_names("body25") and out.camera_names == ("cam_left",)
    assert out.rate_hz == 30.0
    np.testing.assert_array_equal(out.xy[0, 0], kps[0][:, :2])
    np.testing.assert_array_equal(out.confidence[0, 2], kps[2][:, 2])
    assert np.isnan(out.xy[0, 1, 4]).all() and np.isnan(out.confidence[0, 1, 4])
    assert np.isfinite(out.xy[0, 1, 5]).all()


def test_frames_sorted_by_number(tmp_path):
    folder = tmp_path / "cam"
    folder.mkdir()
    for n in (10, 2, 0, 1):  # names sort as text 0, 1, 10, 2
        doc = {"version": 1.3, "people": [_person(_kp(0, conf=0.5) + [n, 0, 0])]}
        (folder / f"v_{n}_keypoints.json").write_text(json.dumps(doc))
    x0 = read_openpose(folder, rate_hz=25, model="body25").xy[0, :, 0, 0] - _kp(0)[0, 0]
    np.testing.assert_allclose(x0, [0, 1, 2, 10], atol=1e-9)


def test_best_person_is_highest_mean_confidence_of_detected(tmp_path):
    crowd = _kp(1, conf=0.5)  # 25 keypoints at 0.5: mean 0.5
    few = _kp(2, conf=0.0)
    few[:5, 2] = 0.9  # 5 keypoints at 0.9, the rest undetected: mean 0.9
    folder = _frames(tmp_path / "c", [[_person(crowd), _person(few)],
                                      [_person(few), _person(crowd)]])
    out = read_openpose(folder, rate_hz=30, model="BODY_25")
    for f in range(2):
        np.testing.assert_array_equal(out.xy[0, f, :5], few[:5, :2])
        assert np.isnan(out.xy[0, f, 5:]).all()


def test_person_by_index_and_by_id(tmp_path):
    a, b = _kp(3), _kp(4)
    untracked = _frames(tmp_path / "u", [[_person(a), _person(b)], [_person(b)]])
    out = read_openpose(untracked, rate_hz=30, person=1, model="body25")
    np.testing.assert_array_equal(out.xy[0, 0], b[:, :2])
    assert np.isnan(out.xy[0, 1]).all()  # only one person in frame 1
    tracked = _frames(tmp_path / "t", [[_person(a, 3), _person(b, 7)],
                                       [_person(b, 7), _person(a, 3)], [_person(a, 3)]])
    out = read_openpose(tracked, rate_hz=30, person=7, model="body25")
    np.testing.assert_array_equal(out.xy[0, :2], [b[:, :2], b[:, :2]])
    assert np.isnan(out.xy[0, 2]).all()
    for bad in (-1, True, "first", 1.0):
        with pytest.raises(InvalidInput, match="person"):
            read_openpose(tracked, rate_hz=30, person=bad, model="body25")


def test_empty_frames_and_padding_of_shorter_camera(tmp_path):
    left = _frames(tmp_path / "left", [[_person(_kp(i))] for i in range(4)])
    right = _frames(tmp_path / "right", [[_person(_kp(9))], [], [_person(_kp(8))]])
    out = read_openpose([left, right], rate_hz=50, model="body25")
    assert out.camera_names == ("left", "right") and out.xy.shape == (2, 4, N, 2)
    assert np.isnan(out.xy[1, 1]).all() and np.isnan(out.confidence[1, 1]).all()
    assert np.isnan(out.xy[1, 3]).all()  # padded
    np.testing.assert_array_equal(out.xy[1, 2], _kp(8)[:, :2])
    np.testing.assert_array_equal(out.xy[0, 3], _kp(3)[:, :2])


@pytest.mark.parametrize(("n", "model"), [(18, "coco18"), (17, "coco17"), (33, "mediapipe33"),
                                          (26, "halpe26"), (133, "coco133")])
def test_model_from_keypoint_count(tmp_path, n, model):
    folder = _frames(tmp_path / "c", [[], [_person(_kp(0, n))]])
    out = read_openpose(folder, rate_hz=30)
    assert out.names == keypoint_names(model) and out.n_points == n
    assert read_openpose(folder, rate_hz=30, model=model).names == out.names


def test_model_mismatch_and_unknown_count(tmp_path):
    folder = _frames(tmp_path / "c", [[_person(_kp(0))]])
    with pytest.raises(InvalidInput, match="pose_keypoints_2d.*expected 18") as info:
        read_openpose(folder, rate_hz=30, model="coco18")
    assert "walk_000000000000_keypoints.json" in str(info.value)
    with pytest.raises(InvalidInput, match="model"):
        read_openpose(folder, rate_hz=30, model="body99")
    odd = _frames(tmp_path / "odd", [[_person(_kp(0, 27))]])
    with pytest.raises(InvalidInput, match="model=") as info:
        read_openpose(odd, rate_hz=30)
    assert "odd/walk_000000000000_keypoints.json" in str(info.value)
    nobody = _frames(tmp_path / "nobody", [[], []])
    with pytest.raises(InvalidInput, match="model="):
        read_openpose(nobody, rate_hz=30)
    out = read_openpose(nobody, rate_hz=30, model="body25")
    assert out.xy.shape == (1, 2, N, 2) and np.isnan(out.xy).all()


def test_folder_errors(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(InvalidInput, match="no OpenPose JSON") as info:
        read_openpose(tmp_path / "empty", rate_hz=30)
    assert str(tmp_path / "empty") in str(info.value)
    with pytest.raises(InvalidInput, match="does not exist"):
        read_openpose(tmp_path / "nope", rate_hz=30)
    a = _frames(tmp_path / "a" / "pose", [[_person(_kp(0))]])
    b = _frames(tmp_path / "b" / "pose", [[_person(_kp(0))]])
    with pytest.raises(InvalidInput, match="different names"):
        read_openpose([a, b], rate_hz=30)
    with pytest.raises(InvalidInput, match="frame 0"):
        _frames(tmp_path / "dup", [[_person(_kp(0))]], stem="x")
        _frames(tmp_path / "dup", [[_person(_kp(0))]], stem="y")
        read_openpose(tmp_path / "dup", rate_hz=30)


@pytest.mark.parametrize(("people", "field"), [
    ([{"person_id": [-1], "pose_keypoints_2d": [1.0] * 74}], "people[0].pose_keypoints_2d"),
    ([{"pose_keypoints_2d": [1.0, 2.0, "x"] * 25}], "people[0].pose_keypoints_2d"),
    ([{"pose_keypoints_2d": [1.0, 2.0, -0.5] * 25}], "people[0].pose_keypoints_2d"),
    ([_person(_kp(0)), {"pose_keypoints_2d": [1.0] * 54}], "people[1].pose_keypoints_2d"),
    ([{"person_id": "me", "pose_keypoints_2d": [1.0] * 75}], "people[0].person_id"),
    ([{"face_keypoints_2d": []}], "people[0].pose_keypoints_2d"),
    ([3], "people[0]"),
    ("everyone", "people"),
])
def test_malformed_file_names_file_and_field(tmp_path, people, field):
    folder = _frames(tmp_path / "c", [[_person(_kp(0))], [_person(_kp(1))]])
    bad = folder / "walk_000000000001_keypoints.json"
    bad.write_text(json.dumps({"version": 1.3, "people": people}))
    with pytest.raises(InvalidInput) as info:
        read_openpose(folder, rate_hz=30)
    assert str(bad) in str(info.value) and field in str(info.value)


def test_inconsistent_count_between_files_and_garbage(tmp_path):
    folder = _frames(tmp_path / "c", [[_person(_kp(0))], [_person(_kp(1, 18))]])
    with pytest.raises(InvalidInput, match="18 keypoints, expected 25") as info:
        read_openpose(folder, rate_hz=30)
    assert "walk_000000000001" in str(info.value)
    (folder / "walk_000000000001_keypoints.json").write_bytes(b'{"people": [{"pose_k')
    with pytest.raises(InvalidInput, match="not a valid OpenPose JSON") as info:
        read_openpose(folder, rate_hz=30)
    assert "walk_000000000001" in str(info.value)


def test_confidence_above_one_is_clipped(tmp_path):
    kp = _kp(0)
    kp[3, 2] = 1.40701  # seen in OpenPose output (its issue #615)
    out = read_openpose(_frames(tmp_path / "c", [[_person(kp)]]), rate_hz=30, model="body25")
    assert out.confidence[0, 0, 3] == 1.0


def _random_keypoints(n_cameras=2, n_frames=6, seed=0) -> Keypoints2D:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 1000, (n_cameras, n_frames, N, 2))
    conf = rng.uniform(0.05, 1.0, (n_cameras, n_frames, N))
    gaps = rng.random((n_cameras, n_frames, N)) < 0.2
    xy[gaps] = np.nan
    xy[:, 2] = np.nan  # a frame with no one
    return Keypoints2D(xy, conf, keypoint_names("body25"), 60.0, ("left", "right")[:n_cameras])


def test_round_trip(tmp_path):
    kp = _random_keypoints()
    for cam in kp.camera_names:
        write_openpose(tmp_path / cam, kp, camera=cam)
    assert len(list((tmp_path / "left").glob("left_*_keypoints.json"))) == kp.n_frames
    doc = json.loads((tmp_path / "left" / "left_000000000002_keypoints.json").read_text())
    assert doc == {"version": 1.3, "people": []}
    back = read_openpose([tmp_path / "left", tmp_path / "right"], rate_hz=60.0, model="body25")
    assert back.names == kp.names and back.camera_names == kp.camera_names
    np.testing.assert_allclose(back.xy, kp.xy, atol=1e-6, equal_nan=True)
    np.testing.assert_allclose(back.confidence, kp.confidence, atol=1e-6, equal_nan=True)
    write_openpose(tmp_path / "left", kp.camera("right"))  # replaces the folder
    np.testing.assert_allclose(read_openpose(tmp_path / "left", rate_hz=60, model="body25").xy[0],
                               kp.xy[1],
                               atol=1e-6, equal_nan=True)


def test_write_refusals(tmp_path):
    kp = _random_keypoints()
    with pytest.raises(InvalidInput, match="camera="):
        write_openpose(tmp_path / "out", kp)
    shuffled = kp.select(list(reversed(kp.names)))
    with pytest.raises(InvalidInput, match="order"):
        write_openpose(tmp_path / "out", shuffled, camera="left")
    with pytest.raises(InvalidInput, match="no camera"):
        write_openpose(tmp_path / "out", kp, camera="middle")
    assert not (tmp_path / "out").exists()


VALID = json.dumps({"version": 1.3, "people": [_person(_kp(0)), _person(_kp(1), 2)]}).encode()
FRAME_NAME = "_000000000000_keypoints.json"


def _read_one(path: Path, **options) -> Keypoints2D:
    return read_openpose(path.parent, rate_hz=30, **options)


@fuzz_settings
@given(data=mutated(VALID))
def test_fuzz_mutated(data):
    only_invalid_input(lambda p: _read_one(p, model="body25"), data, FRAME_NAME)


@fuzz_settings
@given(data=st.one_of(st.binary(max_size=256), st.text(max_size=256).map(str.encode)),
       person=st.sampled_from(["best", 0, 2]))
def test_fuzz_random(data, person):
    only_invalid_input(lambda p: _read_one(p, model="body25", person=person), data, FRAME_NAME)


@fuzz_settings
@given(data=mutated(VALID))
def test_fuzz_mutated_model_inferred(data):
    # Without model= a file with no person can only be blamed on its folder.
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"fuzz{FRAME_NAME}"
        path.write_bytes(data)
        try:
            _read_one(path)
        except InvalidInput as exc:
            assert tmp in str(exc)


def test_read_all_people_of_every_camera(tmp_path):
    from gaitscope.io.openpose import read_openpose_people

    a, b = _kp(1), _kp(2)
    b[3] = 0.0                                      # an undetected keypoint: 0, 0, 0
    cam0 = _frames(tmp_path / "cam0", [[_person(a), _person(b)], [], [_person(b)]])
    cam1 = _frames(tmp_path / "cam1", [[_person(b)], [_person(a)]])
    detections, names = read_openpose_people([cam0, cam1], model="body25")
    assert names == keypoint_names("body25")
    assert [len(f) for f in detections] == [3, 3]        # the shorter camera is padded
    assert [f.shape[0] for f in detections[0]] == [2, 0, 1]
    assert [f.shape[0] for f in detections[1]] == [1, 1, 0]
    np.testing.assert_allclose(detections[0][0][0], a)
    assert np.isnan(detections[0][0][1][3]).all()       # missing point → NaN
    np.testing.assert_allclose(detections[0][0][1][4:], b[4:])
    with pytest.raises(InvalidInput, match="no person in any frame"):
        read_openpose_people(_frames(tmp_path / "empty", [[], []]))
