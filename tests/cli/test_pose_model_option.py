"""``--pose-model`` on the commands that read keypoint files, and ``info``'s account of
the pose model: BODY_25B JSON written from the twin's detector, told from BODY_25 by
the body's layout; a named model of another count is one clear error."""

import json

import numpy as np
import pytest

from gaitscope import io
from gaitscope.data import Motion
from gaitscope.sim.cameras import smooth_at
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.scenes import walkway_lab, write_scene
from tests.cli.test_app import run


@pytest.fixture(scope="module")
def walkway_body25b(tmp_path_factory):
    """The walkway lab with its camera's keypoints written in BODY_25B's order."""
    root = tmp_path_factory.mktemp("walkway25b")
    sc = walkway_lab(seed=0)
    write_scene(sc, root)
    motion = sc.trial.motion
    t = 0.137 + np.arange(int((motion.times_s[-1] - 0.137) * 30.0)) / 30.0
    kp, _ = detect_keypoints(Motion(smooth_at(motion, t), motion.names, 30.0),
                             sc.sensors["camera"], model="body25b",
                             rng=np.random.default_rng(0), noise_frac=0.0,
                             dropout_fraction=0.0, swap_fraction=0.0)
    io.write(root / "keypoints", kp)
    return sc, root


def _walkway(root, out, *extra):
    return ["walkway", "--pressure", str(root / "pressure.asf"),
            "--camera", str(root / "camera.toml"),
            "--corners", str(root / "frame_corners.json"),
            "--keypoints", str(root / "keypoints"), "--rate-hz", "30", "--out", str(out),
            *extra]


def test_walkway_reads_body25b_by_its_anatomy(walkway_body25b, tmp_path, capsys):
    sc, root = walkway_body25b
    code, out, err = run(_walkway(root, tmp_path / "out"), capsys)
    assert code in (0, None), err
    assert "read as BODY_25B" in " ".join(out.split())
    # the shank of the joints read by their true names: within 4 mm of the twin's (as the
    # BODY_25 files of tests/pipelines/test_walkway.py give it)
    doc = json.loads((tmp_path / "out" / "bones.json").read_text())
    true = np.linalg.norm(sc.trial.motion["knee_r"] - sc.trial.motion["ankle_r"], axis=1).mean()
    assert doc["bone_lengths_mm_least_squares"]["shank"] == pytest.approx(1e3 * true, abs=4)
    code, _, err = run(_walkway(root, tmp_path / "bad", "--pose-model", "COCO-17"), capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "pose_keypoints_2d" in err and "expected 17" in err
    assert not (tmp_path / "bad").exists()


def test_info_tells_the_pose_model_and_asks_when_it_cannot(walkway_body25b, tmp_path, capsys):
    _, root = walkway_body25b
    code, out, err = run(["info", str(root / "keypoints"), "--rate-hz", "30"], capsys)
    assert code in (0, None), err
    out = " ".join(out.split())
    assert "BODY_25B (told by the body's layout)" in out and "anatomy check" in out
    # 25 points at random: neither order fits, so info shows the files and asks
    rng = np.random.default_rng(0)
    folder = tmp_path / "noise"
    folder.mkdir()
    for f in range(12):
        pts = np.concatenate([rng.uniform(0, 640, (25, 2)), np.full((25, 1), 0.9)], -1)
        (folder / f"noise_{f:012d}_keypoints.json").write_text(json.dumps(
            {"people": [{"pose_keypoints_2d": pts.ravel().tolist()}]}))
    code, out, err = run(["info", str(folder)], capsys)
    assert code in (0, None), err
    out = " ".join(out.split())
    assert "could be BODY_25 or BODY_25B" in out and "--pose-model" in out
    assert "25 per person" in out
    code, out, err = run(["info", str(folder), "--pose-model", "BODY_25"], capsys)
    assert code in (0, None), err
    assert "BODY_25 (as asked)" in " ".join(out.split())
