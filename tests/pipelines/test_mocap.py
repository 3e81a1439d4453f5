"""The camera-rig lab on the twin: calibrate from rendered board and rod images, then
capture a walk (the calibration, the synchronisation, gravity and the sagittal angles
against truth); reconstruction alone; several people."""

import numpy as np
import pytest

from gaitscope import io
from gaitscope.camera.rig import calibrate_folder
from gaitscope.data.timeseries import resample_linear
from gaitscope.errors import InvalidInput
from gaitscope.pipelines.calibrate import write_calibration
from gaitscope.pipelines.mocap import STANDARD_GRAVITY, reconstruct, run_mocap
from gaitscope.sim.scenes import stereo_lab, write_scene


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    scene = stereo_lab(seed=5, duration_s=3.0, calibration_views=8, extrinsic_views=8)
    out = tmp_path_factory.mktemp("stereo")
    write_scene(scene, out)
    return scene, out


@pytest.fixture(scope="module")
def calibrated(lab):
    scene, out = lab
    return calibrate_folder(out / "calibration")


def test_intrinsics_match_the_twin(lab, calibrated):
    scene, _ = lab
    for cam, truth in zip(calibrated.rig, scene.sensors["rig"], strict=True):
        # issue goal: focal length within 0.5 %; reprojection < 0.3 px
        assert abs(cam.K[0, 0] / truth.K[0, 0] - 1) < 0.005
        assert abs(cam.K[1, 1] / truth.K[1, 1] - 1) < 0.005
        assert calibrated.intrinsics[cam.name].rms_px_ < 0.3


def test_extrinsics_and_rod_world_frame(lab, calibrated):
    scene, _ = lab
    truth = scene.sensors["rig"]
    assert calibrated.extrinsics.rms_px_ < 0.3
    baseline = np.linalg.norm(calibrated.rig[1].center - calibrated.rig[0].center)
    assert baseline == pytest.approx(np.linalg.norm(truth[1].center - truth[0].center), abs=2e-3)
    rod = calibrated.rod
    # the rod's markers land on the world x axis at their spacing (origin = marker 0)
    spacing = scene.sensors["rod"].spacing_m
    np.testing.assert_allclose(rod["points_m"][:, 0], spacing, atol=2e-3)
    np.testing.assert_allclose(rod["points_m"][:, 1:], 0.0, atol=2e-3)
    assert rod["scale_ratio"] == pytest.approx(1.0, abs=0.005)
    # camera heights above the rod's marker centres (2 cm above the floor): within the
    # levelling of upright cameras (1° SD tilt at 3 m ≈ 5 cm), checked loosely here
    rod_z = scene.sensors["rod"].points_m[0, 2]
    for cam, t in zip(calibrated.rig, truth, strict=True):
        assert cam.center[2] == pytest.approx(t.center[2] - rod_z, abs=0.15)


def test_write_calibration_round_trips(calibrated, tmp_path):
    files = write_calibration(calibrated, tmp_path / "rig.toml")
    back = io.read(files[0])
    X = np.array([[0.5, 0.0, 0.5]])
    np.testing.assert_allclose(back.project(X), calibrated.rig.project(X), atol=1e-6)
    assert files[1].name == "rig_report.json" and files[1].stat().st_size > 100


@pytest.fixture(scope="module")
def captured(lab, calibrated):
    scene, out = lab
    tracks, drop = io.read(out / "markers.npz"), io.read(out / "drop.npz")
    return run_mocap(tracks, calibrated.rig, drop=drop, subject=scene.trial.subject)


def test_mocap_synchronises_and_measures_gravity(lab, captured):
    scene, _ = lab
    true = scene.sensors["markers"].offsets_s
    # issue goal: sync offset error < 2 ms
    assert np.abs(captured.offsets_s - (true - true[0])).max() < 2e-3
    # the drop's free fall in the calibrated (board-scaled) frame: g within 1 %
    assert np.linalg.norm(captured.gravity_m_s2) == pytest.approx(STANDARD_GRAVITY, rel=0.01)
    assert captured.quality["reprojection_px_median"] < 0.5


def test_mocap_sagittal_angles_against_truth(lab, captured):
    scene, _ = lab
    a = captured.analysis
    assert a.model == "one-side-sagittal"         # cameras on one side see one leg
    est, truth = a.trial.angles, scene.trial.angles
    t = est.times_s - captured.quality["clock_shift_s"] + scene.sensors["markers"].offsets_s[0]
    for name in ("knee_flexion_r", "ankle_dorsiflexion_r"):
        d = est[name] - np.interp(t, truth.times_s, truth[name])
        assert np.isfinite(d).sum() > 20
        # issue goal: sagittal angles RMSE < 1° after filtering (offset-free: the
        # twin's marker-to-joint offsets are not the capture's error); measured ~0.6°
        assert np.sqrt(np.nanmean((d - np.nanmean(d)) ** 2)) < 1.0
        assert abs(np.nanmean(d)) < 2.0


def test_mocap_refuses_an_empty_camera(lab, calibrated):
    import dataclasses

    _, out = lab
    tracks = io.read(out / "markers.npz")
    xy = np.array(tracks.xy)
    xy[1] = np.nan
    empty = dataclasses.replace(tracks, xy=xy, confidence=np.where(np.isnan(xy[..., 0]),
                                                                   np.nan, 1.0))
    with pytest.raises(InvalidInput, match="camera 'cam1' has no tracked point"):
        run_mocap(empty, calibrated.rig, analyze=False)
    with pytest.raises(InvalidInput, match="2 cameras of tracks but 1"):
        run_mocap(tracks, type(calibrated.rig)((calibrated.rig[0],)), analyze=False)


def test_mocap_of_several_people_with_unsynchronised_cameras():
    from gaitscope.camera.associate import merge_detections
    from gaitscope.data import Keypoints2D
    from gaitscope.pipelines.mocap import run_mocap_people
    from tests.camera.test_associate import RATE_HZ, make_scene

    rig, motions, kps = make_scene(3, 4)
    # cameras 1–3 started 2, 5 and 1 frames after camera 0: drop their
    # first frames, so frame k of camera c shows the scene at (k + lag_c) / rate
    lag = np.array([0, 2, 5, 1])
    offsets = lag / RATE_HZ
    shifted = []
    for kp in kps:
        xy = np.full_like(kp.xy, np.nan)
        conf = np.full_like(kp.confidence, np.nan)
        for c, s in enumerate(lag):
            xy[c, :kp.n_frames - s] = kp.xy[c, s:]
            conf[c, :kp.n_frames - s] = kp.confidence[c, s:]
        shifted.append(Keypoints2D(xy, conf, kp.names, kp.rate_hz, kp.camera_names))
    dets, _ = merge_detections(shifted, rng=np.random.default_rng(1))
    people = run_mocap_people(dets, kps[0].names, rig, rate_hz=RATE_HZ, offsets_s=offsets,
                              analyze=False)
    assert len(people) == 3
    # each reconstructed person follows one true walker: mid-hip within 10 cm (median;
    # the simulated detector's noise is ~1.5 % of the person's height)
    found = set()
    for r in people:
        m = r.trial.motion                          # on camera 0's clock = the scene's
        k = np.rint((m.times_s - r.quality["clock_shift_s"]) * RATE_HZ).astype(int)
        inside = (k >= 0) & (k < motions[0].n_frames)
        hips = (m["hip_l"] + m["hip_r"])[inside] / 2
        errs = [np.nanmedian(np.linalg.norm(hips - (t["hip_l"] + t["hip_r"])[k[inside]] / 2,
                                            axis=1)) for t in motions]
        best = int(np.nanargmin(errs))
        assert errs[best] < 0.10
        found.add(best)
    assert found == {0, 1, 2}


def test_calibration_brief_absent_or_corrupt(tmp_path):
    from gaitscope.results import calibration_brief

    assert calibration_brief(tmp_path / "rig.toml") is None
    (tmp_path / "rig_report.json").write_text('{"cameras": {"cam0": {"rms": 1}}}')
    with pytest.raises(InvalidInput, match="rig_report.json"):
        calibration_brief(tmp_path / "rig.toml")


def _errors(scene, trial):
    view = scene.sensors["markers"]
    m, truth = trial.motion, scene.trial.motion
    names = [n for n in m.names if n in truth]
    tp = resample_linear(truth.select(names).positions, truth.times_s,
                         m.times_s + view.offsets_s[0])
    return np.linalg.norm(m.select(names).positions - tp, axis=-1)


@pytest.mark.parametrize("n_cameras,rmse_mm", [(2, 14.0), (4, 4.0)])
def test_reconstruction_against_truth(n_cameras, rmse_mm):
    # 3 m from the walkway, 0.5 m baseline (2) or a 90° arc (4), 0.3 px noise: the depth
    # error of a pair is z²·√2σ/(f·b) ≈ 11 mm; measured 10.3 mm (2) and 2.7 mm (4)
    scene = stereo_lab(seed=1, n_cameras=n_cameras, duration_s=3.0)
    view, drop = scene.sensors["markers"], scene.sensors["drop"]
    trial, offsets, _ = reconstruct(view.keypoints, scene.sensors["rig"], drop=drop.keypoints)
    true_rel = view.offsets_s - view.offsets_s[0]
    assert np.abs(offsets - true_rel).max() < 0.002                # sync within 2 ms
    err = _errors(scene, trial)
    assert np.isfinite(err).mean() > 0.15                           # the walk passes by
    assert np.sqrt(np.nanmean(err ** 2)) * 1e3 < rmse_mm


def test_camera_count_mismatch_is_named():
    scene = stereo_lab(seed=0, n_cameras=2, duration_s=1.0)
    rig = scene.sensors["rig"]
    with pytest.raises(InvalidInput, match="2 cameras of tracks but 1 in the rig"):
        reconstruct(scene.sensors["markers"].keypoints, rig.select([rig.names[0]]))
