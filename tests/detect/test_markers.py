"""Marker segmentation, tracking and labelling, scored against the digital twin's truth.

The scene is seed 002's: one 640 × 480 webcam 3 m beside the walkway (f = 700 px),
7 mm markers (≈ 1.6 px radius) on a dark suit, a 2 s walk at 50 Hz.
"""

import time

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from gaitscope.data import Keypoints2D, Motion
from gaitscope.detect.markers import (
    BlobDetector,
    MarkerTracker,
    label_from_static,
    markers_from_images,
)
from gaitscope.errors import InvalidInput
from gaitscope.sim import static_trial, walk
from gaitscope.sim.cameras import marker_names, render_marker_images, stereo_rig

RATE_HZ = 50.0
FAR_SIDE = ("thigh_wand_l", "knee_lat_l", "tibia_wand_l", "ankle_lat_l", "asis_l", "psis_l")
"""Lateral markers of the left side: they face away from the camera on the right."""

CAM = stereo_rig(n_cameras=1, centre_x_m=1.25)[0]
MOTION = walk(duration_s=2.0, rate_hz=RATE_HZ).motion
ALL = marker_names(MOTION)
NAMES = tuple(n for n in ALL if n not in FAR_SIDE)
COLS = [ALL.index(n) for n in NAMES]
IMAGES, TRUTH_ALL = render_marker_images(MOTION, CAM, np.arange(MOTION.n_frames),
                                         rng=np.random.default_rng(1))
TRUTH = TRUTH_ALL[:, COLS]                                  # (frames, markers, 2)
T_START = time.perf_counter()
DETECTIONS = BlobDetector().detect_sequence(IMAGES)
MS_PER_FRAME = (time.perf_counter() - T_START) * 1e3 / len(IMAGES)


def _template(cam, x_m=0.0):
    """The static trial (standing at ``x_m``) projected through ``cam``, and what it sees."""
    motion = static_trial(duration_s=0.0, rate_hz=RATE_HZ).motion
    motion = Motion(motion.positions + [x_m, 0.0, 0.0], motion.names, RATE_HZ)
    _, seen = render_marker_images(motion, cam, [0], names=NAMES, rng=np.random.default_rng(2))
    xy = cam.project(motion.positions[0, [motion.index(n) for n in NAMES]])
    return xy, np.isfinite(seen[0, :, 0])


TEMPLATE, TEMPLATE_SEEN = _template(CAM)


def _scores(kp, truth):
    """Fractions right of the named and of the visible markers; the masks."""
    xy = kp.xy[0]
    named = np.isfinite(xy[..., 0])
    seen = np.isfinite(truth[..., 0])
    right = named & seen & (np.linalg.norm(xy - truth, axis=-1) < 3.0)
    return right.sum() / named.sum(), right.sum() / seen.sum(), named, seen, right


def _match(found, truth, tol_px=1.5):
    """Pairs of detections ``(n, 2)`` and true centres ``(m, 2)`` closer than ``tol_px``."""
    if len(found) == 0 or len(truth) == 0:
        return np.zeros((0, 2)), np.zeros(0, dtype=int)
    d = cdist(found, truth)
    r, c = linear_sum_assignment(d)
    ok = d[r, c] < tol_px
    return found[r[ok]] - truth[c[ok]], c[ok]


def _isolated(truth, min_sep_px=6.0):
    """True centres (visible) with no other visible marker within ``min_sep_px``."""
    t = truth[np.isfinite(truth[:, 0])]
    d = cdist(t, t) + np.eye(len(t)) * 1e9
    return t, d.min(axis=1) > min_sep_px


# -- blobs ------------------------------------------------------------------------------
@pytest.mark.parametrize(("noise_dn", "rms_px"), [(0.5, 0.1), (8.0, 0.3)])
def test_centroids_match_truth(noise_dn, rms_px):
    frames = np.arange(0, MOTION.n_frames, 5)
    images, truth = render_marker_images(MOTION, CAM, frames, noise_dn=noise_dn,
                                         rng=np.random.default_rng(3))
    det = BlobDetector()
    errors, n_iso, n_false = [], 0, 0
    for image, tr in zip(images, truth, strict=True):
        t, iso = _isolated(tr)
        found = det.detect(image).centroids_
        n_false += int((cdist(found, t).min(axis=1) > 2.0).sum()) if len(found) else 0
        err, idx = _match(found, t[iso])
        errors.append(err)
        n_iso += int(iso.sum())
        assert det.areas_.shape == det.circularity_.shape == (len(found),)
    err = np.concatenate(errors)
    assert len(err) == n_iso > 100                          # every isolated marker found
    assert np.sqrt((err ** 2).sum(axis=1).mean()) < rms_px  # measured: 0.017 / 0.051 px
    assert n_false == 0


@pytest.mark.parametrize("noise_dn", [2.0, 8.0])
def test_no_blobs_on_suit_or_background(noise_dn):
    frames = np.arange(0, MOTION.n_frames, 20)
    images, _ = render_marker_images(MOTION, CAM, frames, marker=40.0, noise_dn=noise_dn,
                                     rng=np.random.default_rng(4))   # markers = suit grey
    assert sum(len(c) for c in BlobDetector().detect_sequence(images)) == 0


def test_single_disc_subpixel_and_shape():
    yy, xx = np.mgrid[0:40, 0:50]
    for cx, cy in [(20.0, 15.0), (20.3, 15.7), (25.55, 18.2)]:
        r = np.hypot(xx - cx, yy - cy)
        img = 20 + 210 * np.clip(3.0 + 0.5 - r, 0, 1)
        det = BlobDetector().detect(img.astype(np.uint8))
        np.testing.assert_allclose(det.centroids_, [[cx, cy]], atol=0.02)
        assert det.circularity_[0] == pytest.approx(1.0, abs=0.02)
        assert det.areas_[0] == pytest.approx(np.pi * 9, rel=0.25)
    line = np.full((40, 50), 20, np.uint8)
    line[20, 10:30] = 230
    assert len(BlobDetector().detect(line).centroids_) == 0      # a line is not round
    assert len(BlobDetector(min_circularity=0.0).detect(line).centroids_) == 1


def test_detection_runtime_reported():
    print(f"\nBlobDetector: {MS_PER_FRAME:.1f} ms per 640×480 frame")
    assert len(DETECTIONS) == MOTION.n_frames


# -- tracking ---------------------------------------------------------------------------
def test_tracker_keeps_crossing_markers_apart_and_leaves_gaps_nan():
    f = np.arange(30.0)
    a = np.column_stack([10 + 4 * f, 50 + 0 * f])                # → along x
    b = np.column_stack([130 - 4 * f, 53 + 0 * f])               # ← 3 px below: they cross
    dets = [np.array([a[i], b[i]]) for i in range(30)]
    dets[12] = b[12:13]                                          # a missed for 2 frames
    dets[13] = b[13:14]
    tr = MarkerTracker(max_jump_px=10.0).track(dets)
    assert tr.tracks_.shape == (30, 2, 2)
    i_a = int(np.argmin(np.abs(tr.tracks_[0, :, 0] - 10)))
    ok = np.isfinite(tr.tracks_[:, i_a, 0])
    np.testing.assert_array_equal(np.flatnonzero(~ok), [12, 13])
    np.testing.assert_allclose(tr.tracks_[ok, i_a], a[ok])
    np.testing.assert_allclose(tr.tracks_[:, 1 - i_a], b)
    assert [list(d) for d in tr.detection_track_[:2]] == [[i_a, 1 - i_a]] * 2


def test_tracker_ends_long_gaps_and_starts_new_tracks():
    dets = [np.array([[5.0 * i, 0.0]]) for i in range(10)]
    dets[3:9] = [np.zeros((0, 2))] * 6
    tr = MarkerTracker(max_jump_px=8.0, max_gap_frames=3).track(dets)
    assert tr.tracks_.shape == (10, 2, 2)
    assert np.isfinite(tr.tracks_[:3, 0, 0]).all() and np.isnan(tr.tracks_[3:, 0, 0]).all()
    assert np.isfinite(tr.tracks_[9, 1, 0]) and np.isnan(tr.tracks_[:9, 1, 0]).all()
    still = MarkerTracker(prediction="constant_position", max_jump_px=8.0,
                          min_length_frames=2).track([[[0.0, 0.0]], [[6.0, 0.0]], [[0, 40.0]]])
    assert still.tracks_.shape == (3, 1, 2)                       # the 1-frame track dropped


# -- labelling --------------------------------------------------------------------------
def test_static_template_labels_its_own_frame():
    motion = static_trial(duration_s=0.0, rate_hz=RATE_HZ).motion
    images, truth = render_marker_images(motion, CAM, [0], rng=np.random.default_rng(5))
    found = BlobDetector().detect(images[0]).centroids_
    rng = np.random.default_rng(6)
    kp = label_from_static(rng.permutation(found), TEMPLATE + rng.normal(0, 3, TEMPLATE.shape),
                           NAMES, template_visible=TEMPLATE_SEEN)
    truth = truth[0, [marker_names(motion).index(n) for n in NAMES]]
    iso = np.zeros(len(NAMES), bool)
    iso[np.isfinite(truth[:, 0])] = _isolated(truth)[1]
    assert iso.sum() >= 8
    assert np.abs(kp.xy[0, 0, iso] - truth[iso]).max() < 0.1   # every isolated marker right
    assert np.isnan(kp.xy[0, 0, ~np.isfinite(truth[:, 0])]).all()


def test_ambiguous_detection_stays_unnamed():
    template = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 100.0], [100.0, 100.0]])
    dets = np.array([[10.0, 0.0], [0.0, 100.0], [100.0, 100.0]])  # halfway between 2
    kp = label_from_static(dets, template, ["a", "b", "c", "d"])
    assert np.isnan(kp.xy[0, 0, :2]).all()
    np.testing.assert_allclose(kp.xy[0, 0, 2:], dets[1:])


def test_walk_identities_through_occlusions():
    kp = markers_from_images(IMAGES, TEMPLATE, NAMES, RATE_HZ, "cam0",
                             template_visible=TEMPLATE_SEEN)
    assert isinstance(kp, Keypoints2D) and kp.xy.shape == (1, MOTION.n_frames, len(NAMES), 2)
    precision, recall, named, seen, right = _scores(kp, TRUTH)
    assert precision >= 0.98                                   # measured: 0.999
    assert recall >= 0.9                                       # measured: 0.92 (merged blobs)
    assert right[0, seen[0]].all()                             # the first frame: all right
    assert (named & ~seen).sum() <= 0.002 * named.sum()        # hidden: NaN (measured: 1
    #                                         frame of 903: a coasting track took a neighbour)
    # markers hidden by the body come back under their own name
    for name in ("heel_l", "toe_l"):
        j = NAMES.index(name)
        hidden = np.flatnonzero(~seen[:, j])
        back = hidden[hidden + 1 < len(seen)] + 1
        back = back[seen[back, j]]
        assert len(back) >= 2, name
        assert (right[back, j] == named[back, j]).all(), name    # never under a wrong name
        assert named[back, j].sum() >= len(back) - 1, name       # toe_l's first: not found


def test_walk_identities_second_camera_with_lens_distortion():
    cam = stereo_rig(rng=np.random.default_rng(3))[1]            # x = 1.5 m, varied lens
    images, truth = render_marker_images(MOTION, cam, np.arange(MOTION.n_frames),
                                         rng=np.random.default_rng(7))
    tpl, tpl_seen = _template(cam, x_m=cam.center[0] - 1.0)      # static trial in view
    kp = markers_from_images(images, tpl, NAMES, RATE_HZ, "cam1", template_visible=tpl_seen)
    precision, recall, named, seen, _ = _scores(kp, truth[:, COLS])
    assert precision >= 0.98 and recall >= 0.9                   # measured: 0.995, 0.977
    assert (named & ~seen).sum() <= 0.01 * named.sum()           # measured: 3 of 591


def test_labelled_result_metadata():
    kp = label_from_static(TRUTH[:3], TEMPLATE, NAMES, template_visible=TEMPLATE_SEEN,
                           rate_hz=RATE_HZ, camera_name="left", t0_s=1.5)
    assert kp.camera_names == ("left",) and kp.t0_s == 1.5 and kp.names == NAMES
    assert np.array_equal(np.isfinite(kp.confidence), np.isfinite(kp.xy[..., 0]))


# -- validation -------------------------------------------------------------------------
@pytest.mark.parametrize(("call", "field"), [
    (lambda: BlobDetector().detect(np.zeros((4, 4, 3))), "image"),
    (lambda: BlobDetector(threshold=-1).detect(np.zeros((8, 8))), "threshold"),
    (lambda: BlobDetector(min_area_px=5, max_area_px=2).detect(np.zeros((8, 8))),
     "max_area_px"),
    (lambda: BlobDetector(background_px=4).detect(np.zeros((8, 8))), "background_px"),
    (lambda: BlobDetector().detect_sequence(np.zeros((8, 8))), "images"),
    (lambda: MarkerTracker(prediction="kalman").track([]), "prediction"),
    (lambda: MarkerTracker(max_jump_px=0).track([]), "max_jump_px"),
    (lambda: MarkerTracker(max_gap_frames=-1).track([]), "max_gap_frames"),
    (lambda: MarkerTracker().track([np.zeros((2, 3))]), "detections"),
    (lambda: label_from_static(np.zeros((2, 2)), np.zeros((3,)), "abc"), "template_xy"),
    (lambda: label_from_static(np.zeros((2, 2)), np.zeros((3, 2)), "ab"), "names"),
    (lambda: label_from_static(np.zeros((2, 3)), np.zeros((3, 2)), "abc"), "tracks"),
    (lambda: label_from_static(np.zeros((2, 2)), np.zeros((3, 2)), "abc",
                               template_visible=[1, 0, 1]), "template_visible"),
    (lambda: markers_from_images(np.zeros((8, 8)), np.zeros((3, 2)), "abc", 50.0, "c"),
     "images"),
])
def test_invalid_input_names_the_field(call, field):
    with pytest.raises(InvalidInput) as info:
        call()
    assert info.value.field == field
