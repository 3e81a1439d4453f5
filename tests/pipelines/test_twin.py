"""Data sets from the twin: the cohort's GT and EST features, its files, its batch trials."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope import io
from gaitscope.classify.features import split_cycles
from gaitscope.kinematics.features import segment_angles
from gaitscope.naming import parse_trial_name
from gaitscope.pipelines.twin import cohort_walk, twin_datasets, twin_est_motion, write_cohort
from gaitscope.sim.cameras import diagonal_rig
from gaitscope.sim.cohort import cohort


@pytest.fixture(scope="module")
def tiny():
    return twin_datasets(2, ("normal", "drop_foot"), 2, seed=4)


def test_twin_gt_dataset_matches_the_cohort(tiny):
    gt, est = tiny
    assert len(gt) == len(est) == 8 and gt.angles.shape[2] == 30 and gt.seven.shape[2] == 7
    assert list(gt.ids[:2]) == ["S01_normal_01", "S01_normal_02"]
    assert list(np.unique(gt.subjects)) == ["S01", "S02"] and gt.steps.shape == (8, 3)
    trials = [c.trial for c in cohort(2, ("normal", "drop_foot"), 2, seed=4)]
    for x, t in zip(gt.angles, trials, strict=True):
        # GT uses the true events: one cycle per pair of consecutive heel strikes of a foot
        n = sum(max(len(t.events.times(side=s, kind="heel_strike")) - 1, 0) for s in "LR")
        assert len(split_cycles(x)) == n
    assert np.nanmax(np.abs(gt.angles)) <= np.pi


def test_est_angles_follow_the_truth():
    # EST error of the Table I angles on one trial: the markerless path's median
    # absolute error (measured 7–13° with 4 cameras) must stay under 15°
    t = next(iter(cohort(1, ("normal",), 1, seed=5))).trial
    m = twin_est_motion(t, rng=np.random.default_rng(0))
    gt = segment_angles(t.motion, floor_normal=(0, 0, 1), level_frame=True).deg
    est = segment_angles(m, floor_normal=(0, 0, 1), level_frame=True).deg
    assert np.nanmedian(np.abs(est - gt)) < 15.0
    assert np.isfinite(est).mean() > 0.8


def test_diagonal_rig_faces_the_walk():
    rig = diagonal_rig()
    centre = np.array([1.5, 1.0, 1.0])
    for cam in rig:
        assert np.linalg.norm(cam.center[:2] - centre[:2]) == pytest.approx(5.0, abs=1e-9)
        u, v = cam.project(centre[None])[0]
        assert abs(u - 319.5) < 1.0 and abs(v - 239.5) < 1.0  # on the optical axis


def test_cohort_files_are_named_and_hold_the_trials(tmp_path):
    files = write_cohort(tmp_path, 2, 1, seed=3, patterns=("normal", "pronation"))
    assert [f.name for f in files] == ["S01_normal_01.c3d", "S01_pronation_01.c3d",
                                       "S02_normal_01.c3d", "S02_pronation_01.c3d",
                                       "S01_static_01.c3d", "S02_static_01.c3d"]
    assert {f.parent.name for f in files[4:]} == {"static"}
    assert io.read(files[4]).subject.id == "S01"          # the subject of S01_…
    first = next(iter(cohort(2, ("normal", "pronation"), 1, seed=3))).trial
    back = io.read(files[0])
    np.testing.assert_allclose(back.motion.positions, first.motion.positions, atol=1e-6)
    assert [parse_trial_name(f)[:2] for f in files][3] == ("S02", "pronation")


def test_a_batch_twin_trial_walks_along_x_with_its_static():
    twin = {"seed": 0, "subject": 1, "pattern": "normal", "repeat": 0,
            "patterns": ["normal"], "repeats": 1}
    data = cohort_walk(twin)
    pelvis = data["trial"].motion["mid_hip"]
    ok = np.isfinite(pelvis).all(axis=1)
    d = pelvis[ok][-1] - pelvis[ok][0]
    assert abs(np.degrees(np.arctan2(d[1], d[0]))) < 1e-6       # turned onto +x exactly
    assert data["static"].motion.n_frames > 0
    again = cohort_walk(twin)                                  # any worker: the same trial
    np.testing.assert_array_equal(again["trial"].motion.positions,
                                  data["trial"].motion.positions)
