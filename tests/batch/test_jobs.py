"""Trial discovery (names, static trials, scene folders), the cohort table, the command,
and classification folds on the batch's cluster."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from gaitscope import io
from gaitscope.batch import discover_trials, run_batch
from gaitscope.errors import InvalidInput
from gaitscope.results.cohort import read_cohort_csv, write_cohort_table
from tests.batch.conftest import CORRUPT


def test_names_static_trials_and_duplicates(cohort_master, tmp_path):
    root = tmp_path / "lab"
    shutil.copytree(cohort_master, root / "flat")
    shutil.copy(cohort_master / "S01_normal_01.c3d", root / "flat" / "S01_static_01.c3d")
    walk = io.read(cohort_master / "S02_normal_01.c3d")
    io.write(root / "flat" / "S01_normal_01.trc", walk.motion)       # same trial as .c3d
    (root / "P7" / "barefoot").mkdir(parents=True)
    io.write(root / "P7" / "barefoot" / "walk3.trc", walk.motion)   # folder-named
    (root / "out").mkdir()
    io.write(root / "out" / "S09_normal_01.c3d", walk)                # excluded
    jobs = {j.trial_id: j for j in discover_trials(root, "analyze", exclude=[root / "out"])}
    assert sorted(jobs) == sorted([f"flat__{n.stem}" for n in cohort_master.glob("*.c3d")]
                                  + ["P7__barefoot__walk3"])
    j = jobs["flat__S01_normal_01"]
    assert (j.subject, j.condition) == ("S01", "normal")
    assert j.inputs["trial"].endswith(".c3d")
    assert Path(j.inputs["static"]).name == "S01_static_01.c3d"
    assert "static" not in jobs["flat__S02_normal_01"].inputs
    assert (jobs["P7__barefoot__walk3"].subject, jobs["P7__barefoot__walk3"].condition) == \
        ("P7", "barefoot")
    assert jobs["flat__S01_normal_01"].options["cutoff_hz"] is None
    with pytest.raises(InvalidInput, match="unknown option"):
        discover_trials(root, "analyze", cutof_hz=6)
    with pytest.raises(InvalidInput, match="no mocap trials"):
        discover_trials(root, "mocap")
    with pytest.raises(InvalidInput, match="unknown set-up"):
        discover_trials(root, "stereo-magic")


@pytest.fixture(scope="module")
def scene_root(tmp_path_factory) -> Path:
    """One folder per scene as ``gaitscope simulate`` writes them (+ the walkway's 2D
    joints, which the simulator does not write)."""
    from gaitscope.data import Motion
    from gaitscope.sim.cameras import smooth_at
    from gaitscope.sim.detector import detect_keypoints
    from gaitscope.sim.scenes import make_scene, write_scene

    root = tmp_path_factory.mktemp("scenes")
    write_scene(make_scene("stereo", seed=1), root / "stereo" / "S01_normal_01")
    sc = make_scene("walkway", seed=0)
    write_scene(sc, root / "walkway" / "S02_normal_01")
    m = sc.trial.motion
    t = 0.137 + np.arange(int((m.times_s[-1] - 0.137) * 30)) / 30
    kp, _ = detect_keypoints(Motion(smooth_at(m, t), m.names, 30.0), sc.sensors["camera"],
                             model="body25", rng=np.random.default_rng(0), noise_frac=0.0,
                             dropout_fraction=0.0, swap_fraction=0.0)
    io.write(root / "walkway" / "S02_normal_01" / "keypoints", kp)
    write_scene(make_scene("rgbd", seed=2, moving=False, n_frames=60, image_size=(320, 240)),
                root / "rgbd" / "S03_normal_01")
    return root


@pytest.mark.parametrize("pipeline,roles", [
    ("mocap", ["calibration", "drop", "tracks"]),
    ("walkway", ["camera", "corners", "keypoints", "pressure"]),
    ("rgbd", ["color", "depth", "intrinsics", "keypoints"]),
])
def test_scene_folders_are_discovered_and_run(scene_root, tmp_path, pipeline, roles):
    (job,) = discover_trials(scene_root, pipeline)
    assert sorted(job.inputs) == roles and job.subject.startswith("S0")
    result = run_batch([job], tmp_path, serial=True)
    assert not result.failed, result.failed
    (row,) = read_cohort_csv(tmp_path / "cohort.csv")
    assert row["pipeline"] == pipeline and row["condition"] == "normal"
    if pipeline == "mocap":           # the rig's scale: the dropped ball falls at g
        assert row["gravity_m_s2"] == pytest.approx(9.81, abs=0.1)
        assert (tmp_path / job.trial_id / "trial.c3d").is_file()
    if pipeline == "walkway":         # the camera starts 137 ms after the walkway
        assert row["t1_s"] == pytest.approx(0.137, abs=0.01)
        assert (tmp_path / job.trial_id / "bones.json").is_file()
    if pipeline == "rgbd":
        assert row["camera_lost_pct"] == 0.0
        assert (tmp_path / job.trial_id / "joints.c3d").is_file()


def test_csv_and_parquet_hold_the_same_table(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    rows = [{"trial_id": "b", "subject": "S2", "condition": "normal", "pipeline": "analyze",
             "model": "joint-centres", "n_events": 9, "speed_m_s": 1.2345678901234567,
             "gps_deg_L": float("nan"), "flags": "no_gps_L"},
            {"trial_id": "a", "subject": "S1", "condition": "drop_foot",
             "pipeline": "walkway", "t1_s": 0.137, "bone_thigh_mm": 436.3, "flags": ""}]
    csv_path, pq_path = write_cohort_table(rows, tmp_path)
    from_csv = read_cohort_csv(csv_path)
    from_pq = pq.read_table(pq_path).to_pylist()
    assert from_csv == from_pq
    assert [r["trial_id"] for r in from_csv] == ["a", "b"]
    assert from_csv[1]["speed_m_s"] == 1.2345678901234567 and from_csv[1]["gps_deg_L"] is None
    assert from_csv[0]["n_events"] is None and from_csv[1]["n_events"] == 9
    assert list(from_csv[0])[:5] == ["trial_id", "subject", "condition", "pipeline", "model"]
    assert list(from_csv[0])[-1] == "flags"


def test_batch_command(cohort_dir, tmp_path, capsys):
    from tests.cli.test_app import run

    out = tmp_path / "out"
    code, text, err = run(["batch", "analyze", str(cohort_dir), "--out", str(out),
                           "--serial"], capsys)
    assert code == 1 and CORRUPT in text and "6 done, 0 skipped" in text and not err
    (cohort_dir / CORRUPT).unlink()
    code, text, _ = run(["batch", "analyze", str(cohort_dir), "--out", str(out), "--serial"],
                        capsys)
    assert code == 0 and "0 done, 6 skipped" in text
    code, text, _ = run(["batch", "analyze", "--twin", "2", "--out", str(tmp_path / "twin"),
                         "--serial", "--cutoff-hz", "6"], capsys)
    assert code == 0 and "2 done" in text
    assert len(read_cohort_csv(tmp_path / "twin" / "cohort.csv")) == 2
    record = json.loads((tmp_path / "twin" / "S01_normal_01" / "batch.json").read_text())
    assert record["options"]["cutoff_hz"] == 6.0
    code, _, err = run(["batch", "analyze", str(tmp_path / "nowhere"), "--out", str(out)],
                       capsys)
    assert code == 2 and "not a folder" in err


def test_session_file_gives_the_batch_its_options(cohort_master, tmp_path, capsys):
    """The options of the session file's table, the command line's winning over it."""
    from tests.cli.test_app import run

    session = tmp_path / "lab.toml"
    session.write_text('[analyze]\ntrial = "walk.c3d"\ncutoff_hz = 4.0\nfill_gaps_s = 0.05\n')
    single = tmp_path / "one"
    single.mkdir()
    shutil.copy(cohort_master / "S01_normal_01.c3d", single)
    code, text, err = run(["batch", "analyze", str(single), "--out", str(tmp_path / "o"),
                           "--serial", "--session", str(session), "--cutoff-hz", "5"], capsys)
    assert code == 0, err
    assert "inputs itself" in text
    record = json.loads((tmp_path / "o" / "S01_normal_01" / "batch.json").read_text())
    assert record["options"]["cutoff_hz"] == 5.0          # the command line's
    assert record["options"]["fill_gaps_s"] == 0.05       # the session file's
    assert record["options"]["flat_foot"] is False        # the set-up's default


def test_classification_folds_run_on_the_batch_cluster(cluster_client):
    from sklearn.neighbors import KNeighborsClassifier

    from gaitscope.classify.protocols import evaluate

    rng = np.random.default_rng(0)
    y = np.repeat(["normal", "drop_foot"], 12)
    subjects = np.tile(np.repeat(["S1", "S2", "S3"], 4), 2)
    X = (y == "normal").astype(float)[:, None] + rng.normal(0, 0.8, (len(y), 1))
    serial = evaluate(KNeighborsClassifier(3), X, y, subjects, "loso")
    dist = evaluate(KNeighborsClassifier(3), X, y, subjects, "loso", client=cluster_client)
    np.testing.assert_array_equal(dist.accuracies, serial.accuracies)
    np.testing.assert_array_equal(dist.confusion, serial.confusion)
    assert serial.n_folds == 3


def test_bad_walkway_corners_fail_once_naming_the_file(scene_root, tmp_path):
    """Malformed input is a deterministic failure: reported with its file, not retried."""
    import json

    src = scene_root / "walkway" / "S02_normal_01"
    trial = Path(shutil.copytree(src, tmp_path / "in" / src.name))
    doc = json.loads((trial / "frame_corners.json").read_text())
    doc = {k: [*v, 1.0] for k, v in doc.items()}              # [u, v, ?]: shape (4, 3)
    (trial / "frame_corners.json").write_text(json.dumps(doc))
    (job,) = discover_trials(tmp_path / "in", "walkway")
    result = run_batch([job], tmp_path / "out", serial=True, retries=3)
    (bad,) = result.failed
    assert bad.error.startswith("InvalidInput") and "frame_corners.json: corners" in bad.error


def test_earlier_results_inside_the_data_are_not_new_trials(cohort_master, tmp_path):
    data = Path(shutil.copytree(cohort_master, tmp_path / "data"))
    (data / CORRUPT).unlink()
    first = discover_trials(data, "analyze")
    run_batch(first, data / "batch1", serial=True, table=False)
    again = discover_trials(data, "analyze")
    assert [j.trial_id for j in again] == [j.trial_id for j in first]   # not analysis.c3d
