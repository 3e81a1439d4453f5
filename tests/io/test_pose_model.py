"""Which pose model keypoint files hold: BODY_25B, HALPE_26 and COCO-133 JSON written
from the twin's detector model, told apart from BODY_25 by anatomy, against the twin's
truth; analytic skeletons for the checks themselves."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.camera.triangulate import triangulate
from gaitscope.errors import InvalidInput
from gaitscope.io.openpose import (
    load_openpose,
    openpose_pose_model,
    read_openpose,
    write_openpose,
)
from gaitscope.io.pose_model import anatomical_fit, choose_pose_model
from gaitscope.sim.anthropometry import random_body
from gaitscope.sim.cameras import stereo_rig
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.patterns import random_style
from gaitscope.sim.subject_walk import simulate_walk
from gaitscope.skeleton import keypoint_names

RATE_HZ = 25.0
LEGS = tuple(f"{j}_{s}" for j in ("hip", "knee", "ankle") for s in "lr")


def twin_walker(seed: int = 3, n_cameras: int = 4, duration_s: float = 2.0):
    """A rig and one walker of the twin: ``(rig, motion, height_m)``."""
    rng = np.random.default_rng(seed)
    rig = stereo_rig(n_cameras=n_cameras, rng=rng)
    body = random_body(rng, subject_id="S0")
    trial = simulate_walk(body, "normal", random_style(rng, "normal"), duration_s=duration_s,
                          rate_hz=RATE_HZ, start_xy=(0.5, 0.0), rng=rng)
    return rig, trial.motion, body.subject.height_m


def write_twin_json(folder, rig, motion, model: str, height_m: float, seed: int = 1):
    """The twin's detector in ``model``'s order, one OpenPose folder per camera."""
    kp, _ = detect_keypoints(motion, rig, model=model, rng=np.random.default_rng(seed),
                             height_m=height_m)
    folders = []
    folder.mkdir(parents=True, exist_ok=True)
    for cam in kp.camera_names:
        write_openpose(folder / cam, kp, camera=cam)
        folders.append(folder / cam)
    return kp, folders


@pytest.fixture(scope="module")
def walker():
    return twin_walker()


@pytest.fixture(scope="module")
def written(walker, tmp_path_factory):
    rig, motion, height = walker
    root = tmp_path_factory.mktemp("json")
    return {m: write_twin_json(root / m, rig, motion, m, height)
            for m in ("body25", "body25b", "halpe26", "coco133")}


def _leg_error_m(kp, rig, motion) -> np.ndarray:
    m = triangulate(kp, rig).motion
    return np.linalg.norm(m.select(LEGS).positions - motion.select(LEGS).positions, axis=-1)


@pytest.mark.parametrize(("model", "other"), [("body25b", "body25"), ("body25", "body25b")])
def test_body25_and_body25b_are_told_apart_by_their_anatomy(written, model, other):
    kp, folders = written[model]
    choice = openpose_pose_model(folders)
    assert choice.model == model and choice.how == "anatomy"
    # measured on this walk: the true order fits 99 % of the frames, the other ≤ 1 %
    assert choice.fit[model] > 0.9 and choice.fit[other] < 0.1
    assert choice.checked >= 190                 # nearly all of 4 cameras × 50 frames
    assert choice.note.startswith(f"read as {choice.title}:") and "%" in choice.note
    back = read_openpose(folders, rate_hz=RATE_HZ)
    assert back.names == keypoint_names(model)
    np.testing.assert_allclose(back.xy, kp.xy, atol=1e-4, equal_nan=True)


def test_the_true_order_reconstructs_the_twin_and_the_other_misnames_every_joint(written,
                                                                                 walker):
    rig, motion, _ = walker
    _, folders = written["body25b"]
    right = read_openpose(folders, rate_hz=RATE_HZ)
    # the twin's detector noise (1.5 % of body height per axis) triangulated frame by
    # frame, unfiltered: measured median 38–40 mm over hips, knees and ankles (any model)
    assert np.nanmedian(_leg_error_m(right, rig, motion)) < 0.05
    # the same files read as BODY_25 (what a reader by point count did): "knee_r" is the
    # right wrist, "ankle_l" the right knee … — the legs land tens of centimetres away
    # (measured median 370 mm; BODY_25 files read as BODY_25B: 743 mm)
    wrong_choice = openpose_pose_model(folders, model="BODY_25")
    assert wrong_choice.how == "given" and wrong_choice.fit["body25"] < 0.1
    assert "check the pose model" in wrong_choice.note
    wrong = read_openpose(folders, rate_hz=RATE_HZ, model="body25")
    assert np.nanmedian(_leg_error_m(wrong, rig, motion)) > 0.2


@pytest.mark.parametrize("model", ["halpe26", "coco133"])
def test_halpe26_and_coco133_are_read_by_their_count_and_checked(written, walker, model):
    rig, motion, _ = walker
    kp, folders = written[model]
    choice = openpose_pose_model(folders)
    assert choice.model == model and choice.how == "count" and choice.note is None
    assert choice.fit[model] > 0.85                   # measured 100 % (HALPE), 92 %
    back = read_openpose(folders, rate_hz=RATE_HZ)
    assert back.names == keypoint_names(model)
    np.testing.assert_allclose(back.xy, kp.xy, atol=1e-4, equal_nan=True)
    assert np.nanmedian(_leg_error_m(back, rig, motion)) < 0.05
    if model == "halpe26":                              # its neck and pelvis are the twin's
        m = triangulate(back, rig).motion
        for name in ("neck", "mid_hip"):
            assert np.nanmedian(np.linalg.norm(m[name] - motion[name], axis=-1)) < 0.05
    else:                                               # the twin has no face or fingers
        assert np.isnan(back.xy[..., back.names.index("face_30"), :]).all()


def test_a_named_model_is_used_and_its_count_checked_against_each_file(written):
    _, folders = written["body25b"]
    assert openpose_pose_model(folders, model="BODY_25B").how == "given"
    with pytest.raises(InvalidInput) as info:
        read_openpose(folders, rate_hz=RATE_HZ, model="HALPE_26")
    assert "cam0_000000000000_keypoints.json" in str(info.value)
    assert "pose_keypoints_2d" in str(info.value) and "expected 26" in str(info.value)
    with pytest.raises(InvalidInput, match="unknown pose model 'BODY_99'") as info:
        read_openpose(folders, rate_hz=RATE_HZ, model="BODY_99")
    assert info.value.field == "model"
    # a parsed recording checked against another count names the model and the file
    rec = load_openpose(folders)
    with pytest.raises(InvalidInput, match="COCO-17 has 17 keypoints but the files have 25"):
        openpose_pose_model(rec, model="coco17")


def test_an_unclear_anatomy_is_never_guessed(tmp_path):
    rng = np.random.default_rng(0)
    noise = np.concatenate([rng.uniform(0, 640, (40, 25, 2)), np.full((40, 25, 1), 0.9)], -1)
    with pytest.raises(InvalidInput, match="25 keypoints could be BODY_25 or BODY_25B") as e:
        choose_pose_model(noise, source=tmp_path / "cam0")
    assert e.value.field == "model" and "--pose-model" in str(e.value)
    assert "cam0" in str(e.value)
    # a clear fit over too few frames is no evidence either
    few = _standing("body25")[None].repeat(5, axis=0)
    with pytest.raises(InvalidInput, match=r"too few frames \(5\)"):
        choose_pose_model(few)
    assert choose_pose_model(few.repeat(2, axis=0)).model == "body25"


# -- the checks on analytic skeletons --------------------------------------------------------
# a person facing the camera, 1.7 m tall at 1 px/cm (image y down, the subject's left on
# the image's right)
_FRONT = {"nose": (0, 10), "neck": (0, 30), "shoulder_l": (20, 30), "shoulder_r": (-20, 30),
          "elbow_l": (25, 60), "elbow_r": (-25, 60), "wrist_l": (27, 85),
          "wrist_r": (-27, 85), "mid_hip": (0, 85), "hip_l": (10, 85), "hip_r": (-10, 85),
          "knee_l": (11, 130), "knee_r": (-11, 130), "ankle_l": (12, 170),
          "ankle_r": (-12, 170), "heel_l": (12, 176), "heel_r": (-12, 176),
          "toe_l": (14, 178), "toe_r": (-14, 178)}


def _standing(model: str, flip_y: bool = False) -> np.ndarray:
    names = keypoint_names(model)
    out = np.full((len(names), 3), np.nan)
    for i, n in enumerate(names):
        if n in _FRONT:
            x, y = _FRONT[n]
            out[i] = (300 + x, (400 - y) if flip_y else 100 + y, 0.9)
    return out


def test_anatomy_checks_on_analytic_skeletons():
    one = _standing("body25")[None]
    assert anatomical_fit(one, "body25") == (1.0, 1)
    assert anatomical_fit(one, "body25b") == (0.0, 1)           # its hips are feet and hips
    assert anatomical_fit(_standing("body25", flip_y=True)[None], "body25")[0] == 0.0
    # the shoulders' left and right swapped against the hips': a misread order
    swapped = one.copy()
    names = keypoint_names("body25")
    il, ir = names.index("shoulder_l"), names.index("shoulder_r")
    swapped[0, [il, ir]] = swapped[0, [ir, il]]
    assert anatomical_fit(swapped, "body25")[0] == 0.0
    # seen from the side (hips and shoulders overlap) the left/right test is not made
    side = one.copy()
    side[0, :, 0] = 300.0
    assert anatomical_fit(side, "body25")[0] == 1.0
    # only knees and ankles seen (a camera near the floor): still checked, still fits
    low = np.full_like(one, np.nan)
    for n in ("knee_l", "knee_r", "ankle_l", "ankle_r"):
        low[0, names.index(n)] = one[0, names.index(n)]
    assert anatomical_fit(low, "body25") == (1.0, 1)
    # no hip, knee or ankle: nothing to check
    assert np.isnan(anatomical_fit(np.full_like(one, np.nan), "body25")[0])


def test_a_camera_behind_the_walker_that_sees_the_legs_still_tells_body25():
    """The RGB-D robot's camera follows the walker from behind, close: a wrong order has
    few checks to fail (BODY_25B ~87 % where BODY_25 fits every frame); nearly faultless
    against four times the failures is clear enough."""
    from gaitscope.sim.scenes import make_scene

    scene = make_scene("rgbd", seed=2, moving=False, n_frames=60, image_size=(320, 240))
    kp = scene.sensors["keypoints"]
    people = np.concatenate([kp.xy[0], kp.confidence[0][..., None]], axis=-1)
    choice = choose_pose_model(people)
    assert choice.model == "body25" and choice.how == "anatomy"
    assert choice.fit["body25"] >= 0.95 and choice.fit["body25b"] < choice.fit["body25"]
