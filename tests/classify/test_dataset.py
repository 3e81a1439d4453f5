"""Data sets from the twin: shapes, cycle counts against the true events, EST accuracy."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.classify.dataset import GaitDataset, build_dataset, parse_trial_name, twin_datasets
from gaitscope.classify.est import diagonal_rig, twin_est_motion
from gaitscope.classify.features import split_cycles
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.features import segment_angles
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


def test_npz_round_trip_and_subset(tiny, tmp_path):
    gt, _ = tiny
    back = GaitDataset.load(gt.save(tmp_path / "gt.npz"))
    np.testing.assert_array_equal(back.angles, gt.angles)
    np.testing.assert_array_equal(back.y, gt.y)
    assert back.source == gt.source
    sub = gt.subset(["drop_foot"])
    assert len(sub) == 4 and set(sub.y) == {"drop_foot"}
    (tmp_path / "bad.npz").write_bytes(b"nope")
    with pytest.raises(InvalidInput, match="bad.npz"):
        GaitDataset.load(tmp_path / "bad.npz")


def test_trial_names_and_unusable_trials():
    assert parse_trial_name("x/S03_in_toeing_07.c3d") == ("S03", "in_toeing", 7)
    with pytest.raises(InvalidInput, match="S01_normal_01"):
        parse_trial_name("walk.c3d")
    t = next(iter(cohort(1, ("normal",), 1, seed=6))).trial
    empty = t.events.select(side="L")  # only left strikes left: fewer cycles, still usable
    ds = build_dataset([(t.motion, empty, "normal", "S01", "a"),
                        (t.motion, t.events.select(kind="toe_off"), "normal", "S01", "b")])
    assert len(ds) == 1 and ds.dropped == ("b: no usable gait cycle",)
