"""Each seed's laboratory: scenes render, write to disk, read back, and repeat by seed."""

import numpy as np
import pytest

from gaitscope import io
from gaitscope.sim.cohort import cohort
from gaitscope.sim.patterns import PATTERNS
from gaitscope.sim.scenes import make_scene, rgbd_robot, stereo_lab, walkway_lab, write_scene


@pytest.fixture(scope="module")
def stereo():
    return stereo_lab(seed=3, duration_s=2.0, calibration_views=2)


def test_stereo_scene_writes_files_that_read_back(stereo, tmp_path):
    files = write_scene(stereo, tmp_path)
    names = {f.name for f in files}
    assert {"truth.c3d", "truth.trc", "calibration.toml", "markers.npz", "drop.npz",
            "rod.npz"} <= names
    back = io.read(tmp_path / "truth.c3d")
    np.testing.assert_allclose(back.motion.positions, stereo.trial.motion.positions, atol=1e-6)
    np.testing.assert_allclose(back.events.time_s, stereo.trial.events.time_s, atol=1e-6)
    rig = io.read(tmp_path / "calibration.toml")
    point = np.array([[2.0, 0.0, 0.9]])
    np.testing.assert_allclose(rig.project(point), stereo.sensors["rig"].project(point),
                               atol=1e-6)
    board = np.load(tmp_path / "calibration" / "intrinsic" / "cam0" / "truth.npz")
    assert board["corners_px"].shape == (2, 54, 2)
    view = np.load(tmp_path / "markers.npz")
    np.testing.assert_array_equal(view["xy"], stereo.sensors["markers"].keypoints.xy)


def test_stereo_scene_is_reproducible(stereo):
    again = stereo_lab(seed=3, duration_s=2.0)
    other = stereo_lab(seed=4, duration_s=2.0)
    a = stereo.sensors["markers"].keypoints.xy
    np.testing.assert_array_equal(a, again.sensors["markers"].keypoints.xy)
    assert not np.array_equal(np.nan_to_num(a),
                              np.nan_to_num(other.sensors["markers"].keypoints.xy))


def test_rgbd_scene_depth_survives_png16(tmp_path):
    scene = rgbd_robot(seed=1, n_frames=2, image_size=(160, 120))
    seq = scene.sensors["rgbd"]
    assert seq.color.shape == (2, 120, 160, 3) and seq.body_mask.any()
    write_scene(scene, tmp_path)
    from gaitscope.io.depth import read_depth_png

    depth = read_depth_png(tmp_path / "depth" / "000001.png")
    ok = np.isfinite(seq.depth_m[1])
    np.testing.assert_array_equal(np.isfinite(depth), ok)
    np.testing.assert_allclose(depth[ok], seq.depth_m[1][ok], atol=5e-4)  # mm quantisation
    truth = np.load(tmp_path / "rgbd_truth.npz")
    assert truth["R_world_to_camera"].shape == (2, 3, 3)


def test_walkway_scene_pressure_round_trip_and_body_weight(tmp_path):
    scene = walkway_lab(seed=2)
    write_scene(scene, tmp_path)
    pressure = io.read(tmp_path / "pressure.asf")
    np.testing.assert_allclose(pressure.kpa, scene.sensors["pressure"].kpa, rtol=1e-9,
                               atol=1e-9)
    weight = scene.trial.subject.mass_kg * 9.81
    truth = scene.sensors["pressure_truth"]
    on_mat = [st for st in truth.steps if st.coverage > 0.99]
    assert len(on_mat) >= 2                         # the walk crosses the mat
    t = pressure.times_s
    inside = np.zeros(len(t), dtype=bool)
    for st in on_mat:
        inside |= (t > st.start_s) & (t < st.end_s)
    # while only fully-covered feet carry the body, the mat reads the body weight
    full = inside & (np.abs(truth.force_n.sum(axis=1) - pressure.force_n()) < 0.05 * weight)
    assert full.sum() > 10
    ratio = pressure.force_n()[full] / weight
    assert 0.85 < np.median(ratio) < 1.15


def test_make_scene_rejects_unknown_names():
    from gaitscope.errors import InvalidInput

    with pytest.raises(InvalidInput, match="unknown scene"):
        make_scene("lab9")
    with pytest.raises(InvalidInput, match="unknown gait pattern"):
        stereo_lab(pattern="limping")


def test_cohort_design_labels_and_determinism():
    a = list(cohort(2, PATTERNS, 2, seed=9))
    b = list(cohort(2, PATTERNS, 2, seed=9))
    assert len(a) == 2 * 6 * 2
    assert [c.trial.label for c in a[:12]] == [p for p in PATTERNS for _ in range(2)]
    assert a[0].trial.subject.id == "S01" and a[-1].trial.subject.id == "S02"
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.trial.motion.positions, y.trial.motion.positions)
    # walks cross the 3 m × 2 m area along its diagonal
    pelvis = a[0].trial.motion["mid_hip"]
    d = pelvis[-1, :2] - pelvis[0, :2]
    assert np.degrees(np.arctan2(d[1], d[0])) == pytest.approx(np.degrees(np.arctan2(2, 3)),
                                                               abs=3.0)


def test_marker_lab_is_a_vicon_style_session(tmp_path):
    from gaitscope.sim.scenes import marker_lab

    scene = marker_lab(duration_s=2.0)
    files = {f.name for f in write_scene(scene, tmp_path)}
    assert {"walk.c3d", "walk.trc", "walk.csv", "walk.mot", "static.c3d"} <= files
    walk = io.read(tmp_path / "walk.c3d")
    assert "LASI" in walk.motion.names or "asis_l" in walk.motion.names
    np.testing.assert_allclose(walk.motion.positions, scene.trial.motion.positions, atol=1e-6)
    static = io.read(tmp_path / "static.c3d")
    # the static trial stands still: every marker moves less than 1 mm
    spread = np.nanmax(np.ptp(static.motion.positions, axis=0))
    assert spread < 1e-3 and static.subject.height_m == pytest.approx(1.75)
    other = marker_lab(duration_s=2.0, mean_subject=False, seed=5)
    assert other.trial.subject.height_m != pytest.approx(1.75, abs=1e-6)


def test_markerless_lab_writes_one_openpose_folder_per_camera(tmp_path):
    from gaitscope.sim.scenes import markerless_lab

    scene = markerless_lab(seed=2, duration_s=1.0)
    write_scene(scene, tmp_path)
    kp = scene.sensors["camera_keypoints"]
    assert kp.camera_names == ("cam0", "cam1", "cam2", "cam3") and kp.rate_hz == 50.0
    back = io.read(tmp_path / "keypoints" / "cam2", rate_hz=50.0)
    sent = kp.camera("cam2")
    np.testing.assert_allclose(back.xy, sent.xy, atol=1e-6)     # JSON keeps the pixels
    rig = io.read(tmp_path / "calibration.toml")
    assert rig.names == kp.camera_names
