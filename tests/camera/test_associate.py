"""Multi-person association on the twin: identities and joints against the truth."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.camera._associate_frame import fundamental_matrices
from gaitscope.camera.associate import PersonAssociator, merge_detections
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.sim.anthropometry import random_body
from gaitscope.sim.cameras import stereo_rig
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.patterns import random_style
from gaitscope.sim.subject_walk import simulate_walk

RATE_HZ = 25.0
N_FRAMES = 80
# one walker on the walkway line along +x, one 0.8 m farther along −x (crossing the
# others), one 0.7 m nearer and 0.6 m ahead along +x
PEOPLE = (((0.3, 0.0), 0.0), ((4.0, 0.8), np.pi), ((0.9, -0.7), 0.0))
# the first two side by side, 0.6 m apart in depth (they overlap in every image)
SIDE_BY_SIDE = (((0.3, 0.0), 0.0), ((0.3, 0.6), 0.0), ((4.0, -0.3), np.pi))


def make_scene(seed: int, n_cameras: int, *, exact: bool = False, span=None, people=PEOPLE):
    """Rig, true motions and single-person detections (each with its own generator)."""
    rng = np.random.default_rng(seed)
    rig = stereo_rig(n_cameras=n_cameras, rng=rng)
    clean = dict(noise_frac=0.0, dropout_fraction=0.0, swap_fraction=0.0) if exact else {}
    motions, kps = [], []
    for k, (start, heading) in enumerate(people):
        body = random_body(rng, subject_id=f"S{k}")
        trial = simulate_walk(body, "normal", random_style(rng, "normal"),
                              duration_s=(N_FRAMES - 1) / RATE_HZ, rate_hz=RATE_HZ,
                              heading_rad=heading, start_xy=start,
                              start_phase=float(rng.uniform()), rng=rng)
        kp, _ = detect_keypoints(trial.motion, rig, rng=np.random.default_rng([seed, k]),
                                 height_m=body.subject.height_m, **clean)
        if span is not None and k == 2:                  # enters late, leaves early
            xy = kp.xy.copy()
            xy[:, :span[0]] = xy[:, span[1]:] = np.nan
            kp = Keypoints2D(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names)
        motions.append(trial.motion)
        kps.append(kp)
    return rig, motions, kps


def run(scene, seed: int = 7, **params):
    rig, motions, kps = scene
    dets, sources = merge_detections(kps, rng=np.random.default_rng(seed))
    return PersonAssociator(**params).fit(dets, rig, rate_hz=RATE_HZ), sources


def confusion(assoc, sources, n_true: int) -> np.ndarray:
    """``(true, found + 1)`` counts of all input detections; last column: unassigned."""
    table = np.zeros((n_true, assoc.n_persons_ + 1), dtype=int)
    for rows, labels in zip(sources, assoc.labels_, strict=True):
        for src, lab in zip(rows, labels, strict=True):
            np.add.at(table, (src, lab), 1)
    return table


def assignable(kp: Keypoints2D, min_points: int = 4) -> int:
    """Detections sharing ≥ ``min_points`` confident keypoints with the same person's
    detection in another camera (the ones a cross-camera match can find)."""
    good = (kp.confidence >= 0.2).astype(int)
    shared = np.einsum("cfp,dfp->cdf", good, good)
    np.einsum("ccf->cf", shared)[:] = 0
    return int(((shared >= min_points).any(axis=1) & np.isfinite(kp.xy[..., 0]).any(-1)).sum())


def rmse_m(kp: Keypoints2D, motion, rig) -> float:
    m = triangulate(kp, rig).motion
    names = [n for n in m.names if n in motion.names]
    err = np.linalg.norm(m.select(names).positions - motion.select(names).positions, axis=-1)
    return float(np.sqrt(np.nanmean(err ** 2)))


@pytest.fixture(scope="module", params=[(3, PEOPLE), (4, PEOPLE), (3, SIDE_BY_SIDE)],
                ids=["3cams", "4cams", "3cams-side-by-side"])
def noisy(request):
    n_cameras, people = request.param
    scene = make_scene(n_cameras, n_cameras, people=people)
    return scene, *run(scene)


@pytest.fixture(scope="module")
def entering():
    scene = make_scene(5, 4, span=(20, 60))
    return scene, *run(scene)


def test_fundamental_matrices_hold_for_true_projections():
    rig = stereo_rig(n_cameras=3, rng=np.random.default_rng(0))
    X = np.random.default_rng(1).uniform([0, -1, 0], [4, 1, 1.8], (50, 3))
    ideal = [np.c_[cam.undistort_points(cam.project(X), normalised=False), np.ones(50)]
             for cam in rig]
    for (i, j), F in fundamental_matrices(rig).items():
        lines = ideal[i] @ F.T
        d = np.abs((lines * ideal[j]).sum(1)) / np.linalg.norm(lines[:, :2], axis=1)
        assert d.max() < 1e-6                                          # pixels


def test_exact_detections_give_the_truth():
    """Noiseless detections: epipolar distance 0 and the association's skeletons are
    the true joints (to the undistortion's precision)."""
    rig, motions, kps = scene = make_scene(1, 4, exact=True)
    assoc, sources = run(scene)
    assert assoc.n_persons_ == 3
    table = confusion(assoc, sources, 3)
    found = table[:, :-1].argmax(axis=1)
    assert sorted(found) == [0, 1, 2]
    assert table[:, :-1].sum() == table[np.arange(3), found].sum()     # nobody mixed up
    assert np.nanmax(assoc.epipolar_px_) < 1e-6
    assert np.nanmax(assoc.reprojection_px_) < 1e-6
    for s, m in enumerate(motions):
        names = [n for n in kps[s].names if n in m.names]
        idx = [kps[s].names.index(n) for n in names]
        err = np.linalg.norm(assoc.positions_[found[s]][:, idx] - m.select(names).positions,
                             axis=-1)
        assert np.nanmax(err) < 1e-6                                  # metres
        own = triangulate(kps[s], rig).motion.positions[:, idx, 0]
        assert np.isfinite(err).sum() >= 0.97 * np.isfinite(own).sum()  # measured 0.98–1


def test_identities_match_the_truth(noisy):
    (rig, motions, kps), assoc, sources = noisy
    assert assoc.n_persons_ == len(kps) == 3
    table = confusion(assoc, sources, 3)
    found = table[:, :-1].argmax(axis=1)
    assert sorted(found) == [0, 1, 2]
    right = table[np.arange(3), found].sum()
    # measured: 100 % of the assigned detections right; right ones 102–106 % of the
    # cross-camera matchable count (tracks also keep unambiguous single views)
    assert right >= 0.99 * table[:, :-1].sum()
    assert right >= 0.95 * sum(assignable(kp) for kp in kps)
    # first appearance order and the output layout
    firsts = [np.flatnonzero(np.isfinite(p.xy[..., 0]).any(axis=(0, 2)))[0]
              for p in assoc.persons_]
    assert firsts == sorted(firsts)
    assert all(p.xy.shape == kps[0].xy.shape and p.camera_names == rig.names
               for p in assoc.persons_)
    assert assoc.positions_.shape == (3, N_FRAMES, 17, 3)
    assert assoc.epipolar_px_.shape == assoc.reprojection_px_.shape == (3, N_FRAMES)


def test_triangulated_persons_are_as_good_as_truth_associated(noisy):
    """The detector model errs 1.5 % of body height per axis (≈ 6 px for the torso at
    3 m, more for the limbs, plus left/right swaps): triangulating each person's own
    detections gives an RMSE of 6–9 cm.  The associated keypoints must do as well
    (measured ratio 0.92–1.02; below 1 where views dropped as inconsistent were
    left/right swaps, above where a few frames are triangulated from fewer views)."""
    (rig, motions, kps), assoc, sources = noisy
    found = confusion(assoc, sources, 3)[:, :-1].argmax(axis=1)
    for s in range(3):
        ours = rmse_m(assoc.persons_[found[s]], motions[s], rig)
        peer = rmse_m(kps[s], motions[s], rig)
        assert ours < 1.05 * peer
        assert ours < 0.15                                             # metres


def test_person_entering_and_leaving_keeps_identities(entering):
    (rig, motions, kps), assoc, sources = entering
    assert assoc.n_persons_ == 3
    table = confusion(assoc, sources, 3)
    found = table[:, :-1].argmax(axis=1)
    assert sorted(found) == [0, 1, 2]
    right = table[np.arange(3), found].sum()
    assert right >= 0.99 * table[:, :-1].sum()
    late = assoc.persons_[found[2]]
    frames = np.flatnonzero(np.isfinite(late.xy[..., 0]).any(axis=(0, 2)))
    assert frames.min() >= 20 and frames.max() < 60
    # every frame where two cameras see ≥ 4 of its keypoints (20–54: it walks out of
    # view before its detections stop)
    two_views = ((kps[2].confidence >= 0.2).sum(-1) >= 4).sum(0) >= 2
    assert set(np.flatnonzero(two_views)) <= set(frames)
    # the late person is found last
    assert found[2] == 2


def test_two_camera_rig_and_empty_frames():
    """A stereo pair (birth with 2 views) and frames where nobody is detected."""
    rig, motions, kps = make_scene(2, 2, exact=True)
    dets, sources = merge_detections(kps[:2], rng=np.random.default_rng(0))
    for c in range(2):
        for f in range(30, 35):
            dets[c][f] = np.zeros((0, 17, 3))
            sources[c][f] = np.zeros(0, dtype=int)
    assoc = PersonAssociator(max_missing_frames=10).fit(dets, rig, rate_hz=RATE_HZ)
    table = confusion(assoc, sources, 2)
    found = table[:, :-1].argmax(axis=1)
    assert assoc.n_persons_ == 2 and sorted(found) == [0, 1]
    assert table[np.arange(2), found].sum() == table[:, :-1].sum()
    assert np.isnan(assoc.positions_[:, 30:35]).all()


@pytest.fixture(scope="module")
def exact3():
    return make_scene(1, 3, exact=True)


def test_merge_detections_layout(exact3):
    rig, motions, kps = exact3
    dets, sources = merge_detections(kps, rng=np.random.default_rng(3))
    assert len(dets) == 3 and len(dets[0]) == N_FRAMES
    for c in range(3):
        for f in (0, 40):
            for row, s in zip(dets[c][f], sources[c][f], strict=True):
                np.testing.assert_array_equal(row[:, :2], kps[s].xy[c, f])


def test_openpose_zeros_mean_missing_and_labels_match_persons(exact3):
    """Missing points written as OpenPose does (0, 0, 0) associate exactly as NaN ones,
    and every labelled detection is the one copied into its person's keypoints."""
    rig, motions, kps = exact3
    dets, _ = merge_detections(kps, rng=np.random.default_rng(4))
    a = PersonAssociator().fit(dets, rig, rate_hz=RATE_HZ)
    zeros = [[np.nan_to_num(d) for d in row] for row in dets]
    b = PersonAssociator().fit(zeros, rig, rate_hz=RATE_HZ)
    for la, lb in zip(a.labels_, b.labels_, strict=True):
        for x, y in zip(la, lb, strict=True):
            np.testing.assert_array_equal(x, y)
    for c in range(3):
        for f in range(N_FRAMES):
            for d, p in enumerate(a.labels_[c][f]):
                if p >= 0:
                    np.testing.assert_array_equal(a.persons_[p].xy[c, f], dets[c][f][d, :, :2])


@pytest.fixture(scope="module")
def small(exact3):
    rig, motions, kps = exact3
    dets, _ = merge_detections(kps)
    return rig, [[d.copy() for d in row] for row in dets]


@pytest.mark.parametrize(("change", "field"), [
    (lambda d: d[:2], "detections"),                                   # 2 cameras, rig 3
    (lambda d: [d[0][:-1], d[1], d[2]], "detections"),                 # frame counts
    (lambda d: [[x[..., :2] for x in d[0]], d[1], d[2]], "detections[0][0]"),
    (lambda d: [d[0], [x[:, :5] for x in d[1]], d[2]], "detections[1][0]"),
    (lambda d: [d[0], d[1], [x * [1, 1, 2] for x in d[2]]], "detections[2][0]"),
    (lambda d: [[np.zeros((0, 17, 3))] * len(d[0])] * 3, "detections"),
    (lambda d: "cam0", "detections"),
])
def test_bad_detections_are_rejected(small, change, field):
    rig, dets = small
    with pytest.raises(InvalidInput) as err:
        PersonAssociator().fit(change(dets), rig, rate_hz=RATE_HZ)
    assert err.value.field == field


@pytest.mark.parametrize(("params", "kwargs", "field"), [
    ({"max_jump_m": -1.0}, {}, "max_jump_m"),
    ({"max_missing_frames": 1.5}, {}, "max_missing_frames"),
    ({"min_points": 0}, {}, "min_points"),
    ({}, {"rate_hz": 0.0}, "rate_hz"),
    ({}, {"names": ("a", "b")}, "names"),
])
def test_bad_parameters_are_rejected(small, params, kwargs, field):
    rig, dets = small
    kwargs = {"rate_hz": RATE_HZ, **kwargs}
    with pytest.raises(InvalidInput) as err:
        PersonAssociator(**params).fit(dets, rig, **kwargs)
    assert err.value.field == field


def test_bad_rig_is_rejected(small):
    rig, dets = small
    with pytest.raises(InvalidInput) as err:
        PersonAssociator().fit(dets, list(rig), rate_hz=RATE_HZ)
    assert err.value.field == "rig"
    with pytest.raises(InvalidInput):
        merge_detections([])
