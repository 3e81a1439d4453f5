"""One camera + pressure walkway on the twin: T1, the paper's bone lengths, the command."""

import json

import numpy as np
import pytest

from gaitscope import io
from gaitscope.data import Motion
from gaitscope.pipelines.walkway import run_walkway
from gaitscope.sim.cameras import smooth_at
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.scenes import walkway_lab, write_scene
from tests.cli.test_app import run

START_S = 0.137                 # the camera starts 137 ms after the walkway


def _camera(sc, fps: float = 30.0):
    motion = sc.trial.motion
    t = START_S + np.arange(int((motion.times_s[-1] - START_S) * fps)) / fps
    seen = Motion(smooth_at(motion, t), motion.names, fps)
    kp, _ = detect_keypoints(seen, sc.sensors["camera"], model="body25",
                             rng=np.random.default_rng(0), noise_frac=0.0,
                             dropout_fraction=0.0, swap_fraction=0.0)
    return kp


@pytest.fixture(scope="module")
def lab():
    sc = walkway_lab(seed=0)
    return sc, _camera(sc)


@pytest.mark.parametrize("seed,fps", [(2, 60.0), (5, 30.0)])
def test_t1_is_not_a_step_off(seed, fps):
    # without the sensing area's columns these two land one step (~0.55 s) off
    sc = walkway_lab(seed=seed)
    r = run_walkway(sc.sensors["pressure"], _camera(sc, fps), sc.sensors["camera"],
                    sc.sensors["corners"])
    assert abs(r.t1_s - START_S) < 0.005             # stance-refined (measured ≤ 3.1 ms)


def test_bone_lengths_and_t1(lab):
    sc, kp = lab
    r = run_walkway(sc.sensors["pressure"], kp, sc.sensors["camera"], sc.sensors["corners"])
    # the paper's assumption (widest feet = equal load) puts T1 ~40 ms late on the twin
    # (tactile.temporal); the stance refinement removes it
    assert abs(r.t1_s - START_S) < 0.005
    paper = run_walkway(sc.sensors["pressure"], kp, sc.sensors["camera"],
                        sc.sensors["corners"], refine_clock=False)
    assert 0.02 < paper.t1_s - START_S < 0.05
    # the camera is adjusted as eq. (2) requires
    assert r.eq2_deviation < 1e-9
    m = sc.trial.motion
    for bone, (a, b), tol in (("shank", ("knee_r", "ankle_r"), 0.012),
                              ("thigh", ("hip_r", "knee_r"), 0.017),
                              ("forearm", ("elbow_r", "wrist_r"), 0.015)):
        true = np.linalg.norm(m[a] - m[b], axis=1).mean()
        assert r.paper_lengths_m[bone] == pytest.approx(true, abs=tol)   # measured 0–3 mm
    assert len(r.frames) >= 2 and [s["side"] for s in r.steps][:2] in (["R", "L"],
                                                                        ["L", "R"])


def test_least_squares_with_hidden_joints(lab):
    """The pass fit on detector-style keypoints: occluded and out-of-image joints are
    missing in ~30 % of the frames, yet every length is found (measured: thigh −0.9,
    shank +2.9, foot −1.5, forearm −0.8, upper arm −2.2 mm)."""
    sc, kp = lab
    assert np.isnan(kp.xy).any()
    r = run_walkway(sc.sensors["pressure"], kp, sc.sensors["camera"], sc.sensors["corners"])
    m = sc.trial.motion
    for bone, (a, b) in (("thigh", ("hip_r", "knee_r")), ("shank", ("knee_r", "ankle_r")),
                         ("foot", ("ankle_r", "toe_r")), ("forearm", ("elbow_r", "wrist_r")),
                         ("upper_arm", ("shoulder_r", "elbow_r"))):
        true = np.linalg.norm(m[a] - m[b], axis=1).mean()
        assert r.fit_lengths_m[bone] == pytest.approx(true, abs=0.004), bone
        assert 0 < r.fit_sd_m[bone] < 0.01


def test_walkway_command(lab, tmp_path, capsys):
    sc, kp = lab
    write_scene(sc, tmp_path)
    io.write(tmp_path / "keypoints", kp)
    code, out, err = run(["walkway", "--pressure", str(tmp_path / "pressure.asf"),
                          "--camera", str(tmp_path / "camera.toml"),
                          "--corners", str(tmp_path / "frame_corners.json"),
                          "--keypoints", str(tmp_path / "keypoints"), "--rate-hz", "30",
                          "--out", str(tmp_path / "out")], capsys)
    assert code in (0, None), err
    doc = json.loads((tmp_path / "out" / "bones.json").read_text())
    true = np.linalg.norm(sc.trial.motion["knee_r"] - sc.trial.motion["ankle_r"], axis=1).mean()
    assert doc["bone_lengths_mm_paper"]["shank"] == pytest.approx(1e3 * true, abs=12)
    assert doc["bone_lengths_mm_least_squares"]["shank"] == pytest.approx(1e3 * true, abs=4)
    assert "least squares" in out
    (tmp_path / "bad.json").write_text('{"a": [1, 2]}')
    code, _, err = run(["walkway", "--pressure", str(tmp_path / "pressure.asf"),
                        "--camera", str(tmp_path / "camera.toml"),
                        "--corners", str(tmp_path / "bad.json"),
                        "--keypoints", str(tmp_path / "keypoints"),
                        "--out", str(tmp_path / "out2")], capsys)
    assert code == 2 and "bad.json" in err and not (tmp_path / "out2").exists()


def test_simulated_scene_feeds_the_command(tmp_path, capsys):
    """``simulate --scene walkway`` writes the camera's keypoints too: the command runs
    on its folder as is, and T1 comes out within 5 ms of the scene's camera start."""
    sc = walkway_lab(seed=3)
    write_scene(sc, tmp_path)
    code, out, err = run(["walkway", "--pressure", str(tmp_path / "pressure.asf"),
                          "--camera", str(tmp_path / "camera.toml"),
                          "--corners", str(tmp_path / "frame_corners.json"),
                          "--keypoints", str(tmp_path / "keypoints"),
                          "--out", str(tmp_path / "out")], capsys)
    assert code in (0, None), err
    doc = json.loads((tmp_path / "out" / "bones.json").read_text())
    start = float(np.load(tmp_path / "pressure_truth.npz")["camera_start_s"])
    assert start == sc.sensors["camera_start_s"]
    assert abs(doc["t1_s"] - start) < 0.005


def test_left_camera_step_ambiguity_resolved_by_stance_sides():
    """Camera on the walker's left (seed 3): the paper's moments alone land one step
    (~0.55 s) off — three camera moments, two walkway ones; the stances carry their
    side and put the clock back (measured +0.4 ms; bones within 1 mm)."""
    from gaitscope.sim import walkway as ww

    sc = walkway_lab(seed=3)
    cam = ww.walkway_camera(sc.sensors["walkway"], side="L")
    sc.sensors["camera"] = cam
    kp = _camera(sc)
    corners = ww.frame_corner_pixels(cam, sc.sensors["walkway"])
    paper = run_walkway(sc.sensors["pressure"], kp, cam, corners, side="L",
                        refine_clock=False, fit_pass=False)
    assert abs(abs(paper.t1_s - START_S) - 0.55) < 0.05
    r = run_walkway(sc.sensors["pressure"], kp, cam, corners, side="L")
    assert abs(r.t1_s - START_S) < 0.005
    # the clock moved by one whole step (the stances' sides settled it)
    from gaitscope.tactile import FootprintAnalysis, TemporalFusion, sensing_columns

    w = sc.sensors["walkway"]
    fa = FootprintAnalysis(sensing_offset_m=w.sensing_offset_m).fit(sc.sensors["pressure"])
    tf = TemporalFusion().fit(
        kp, fa.equal_load_s_, steps=[(s.side, s.onset_s, s.offset_s) for s in fa.steps_
                                     if not s.on_edge],
        roi_x_px=sensing_columns(sc.sensors["pressure"], corners, 2.035, 0.455,
                                  w.sensing_offset_m))
    assert abs(tf.step_shift_) == 1
    m = sc.trial.motion
    true = np.linalg.norm(m["knee_l"] - m["ankle_l"], axis=1).mean()
    assert r.fit_lengths_m["shank"] == pytest.approx(true, abs=0.004)
