"""One subject among several people: a walker of the twin and a bystander standing close
to one camera, more confident there; the subject's 3D joints against the twin's truth."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.camera.associate import merge_detections
from gaitscope.camera.subject import main_person
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import Keypoints2D, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim.anthropometry import random_body
from gaitscope.sim.cameras import stereo_rig
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.patterns import random_style
from gaitscope.sim.subject_walk import simulate_walk, static_trial

RATE_HZ = 25.0
N_FRAMES = 80
LEGS = tuple(f"{j}_{s}" for j in ("hip", "knee", "ankle") for s in "lr")


def two_people(seed: int = 11, model: str = "body25b"):
    """A 4-camera rig, a walker and a bystander standing 1.6 m in front of ``cam0``,
    facing it, detected with full confidence (the walker: the twin's default 0.9 with
    its fall-off): ``(rig, walker motion, walker keypoints, bystander keypoints)``."""
    rng = np.random.default_rng(seed)
    rig = stereo_rig(n_cameras=4, rng=rng)
    body = random_body(rng, subject_id="S")
    walk = simulate_walk(body, "normal", random_style(rng, "normal"),
                         duration_s=(N_FRAMES - 1) / RATE_HZ, rate_hz=RATE_HZ,
                         start_xy=(0.3, 0.0), rng=rng).motion
    other = random_body(rng, subject_id="B")
    still = static_trial(other, rate_hz=RATE_HZ, duration_s=(N_FRAMES - 1) / RATE_HZ).motion
    c0 = rig[0].center[:2]
    ahead = np.array([2.0, 0.0]) - c0
    ahead /= np.linalg.norm(ahead)
    spot = c0 + 1.6 * ahead + 0.3 * np.array([-ahead[1], ahead[0]])
    face = np.arctan2(-ahead[1], -ahead[0])
    Rz = np.array([[np.cos(face), -np.sin(face), 0], [np.sin(face), np.cos(face), 0],
                   [0, 0, 1]])
    pos = (still.positions - np.nanmean(still.positions[0], axis=0) * [1, 1, 0]) @ Rz.T
    bystander = Motion(pos + [spot[0], spot[1], 0.0], still.names, RATE_HZ)
    kp_s, _ = detect_keypoints(walk, rig, model=model, rng=np.random.default_rng([seed, 1]),
                               height_m=body.subject.height_m)
    kp_b, _ = detect_keypoints(bystander, rig, model=model,
                               rng=np.random.default_rng([seed, 2]),
                               height_m=other.subject.height_m, base_confidence=1.0,
                               confidence_sd=0.02, centre_falloff=0.0)
    return rig, walk, kp_s, kp_b


def best_per_camera(detections, names, rig) -> Keypoints2D:
    """Each camera's most confident person on its own (the former default)."""
    n = len(detections[0])
    data = np.full((len(rig), n, len(names), 3), np.nan)
    for c, frames in enumerate(detections):
        for f, people in enumerate(frames):
            if len(people):
                score = np.nanmean(np.where(people[..., 2] > 0, people[..., 2], np.nan), axis=1)
                data[c, f] = people[int(np.nanargmax(score))]
    return Keypoints2D(data[..., :2], data[..., 2], names, RATE_HZ, rig.names)


def leg_error_m(kp: Keypoints2D, rig, truth: Motion) -> float:
    m = triangulate(kp, rig).motion
    return float(np.nanmedian(np.linalg.norm(m.select(LEGS).positions
                                             - truth.select(LEGS).positions, axis=-1)))


@pytest.fixture(scope="module")
def scene():
    rig, walk, kp_s, kp_b = two_people()
    detections, _ = merge_detections([kp_s, kp_b], rng=np.random.default_rng(0))
    return rig, walk, kp_s, kp_b, detections


def test_the_bystander_outshines_the_walker_in_one_camera(scene):
    """The set-up that fools a per-camera choice: in cam0 the bystander is the most
    confident person in every frame, and the cameras' choices then triangulate to
    nobody (measured median 432 mm from the walker's legs)."""
    rig, walk, kp_s, kp_b, detections = scene
    both = np.isfinite(kp_s.xy[0, ..., 0]).any(-1) & np.isfinite(kp_b.xy[0, ..., 0]).any(-1)
    assert both.mean() > 0.9
    assert np.nanmean(kp_b.confidence[0]) > np.nanmean(kp_s.confidence[0]) + 0.2
    assert leg_error_m(best_per_camera(detections, kp_s.names, rig), rig, walk) > 0.2


def test_the_subject_is_the_person_every_camera_agrees_on(scene):
    rig, walk, kp_s, _, detections = scene
    found = main_person(detections, rig, rate_hz=RATE_HZ, names=kp_s.names)
    assert found.keypoints.camera_names == rig.names
    assert found.keypoints.xy.shape == kp_s.xy.shape
    # the walker's own detections, whatever the bystander did: within 5 mm of the walker
    # triangulated alone (measured 40.2 vs 39.9 mm, the detector's noise, unfiltered)
    alone = leg_error_m(kp_s, rig, walk)
    assert alone < 0.05
    assert leg_error_m(found.keypoints, rig, walk) < alone + 0.005
    assert found.n_cameras[found.index] == 4
    assert "follows the one seen" in found.note and "left out" in found.note
    # the bystander's views were not taken for the walker's
    taken = np.isfinite(found.keypoints.xy[..., 0]).any(-1)
    agree = np.isclose(found.keypoints.xy, kp_s.xy, equal_nan=True).all(axis=(-1, -2))
    assert agree[taken].mean() > 0.99


def test_unsynchronised_cameras_are_aligned_then_given_back_on_their_own_clocks(scene):
    rig, walk, kp_s, kp_b, _ = scene
    lag = np.array([0, 3, 1, 2])                 # cameras 1–3 started late by whole frames
    shifted = []
    for kp in (kp_s, kp_b):
        xy = np.full_like(kp.xy, np.nan)
        conf = np.full_like(kp.confidence, np.nan)
        for c, s in enumerate(lag):
            xy[c, :kp.n_frames - s], conf[c, :kp.n_frames - s] = kp.xy[c, s:], \
                kp.confidence[c, s:]
        shifted.append(Keypoints2D(xy, conf, kp.names, kp.rate_hz, kp.camera_names))
    detections, _ = merge_detections(shifted, rng=np.random.default_rng(1))
    found = main_person(detections, rig, rate_hz=RATE_HZ, names=kp_s.names,
                        offsets_s=lag / RATE_HZ)
    own = found.keypoints                          # camera c's frame k: the scene at k + lag
    taken = np.isfinite(own.xy[..., 0]).any(-1)
    agree = np.isclose(own.xy, shifted[0].xy, equal_nan=True).all(axis=(-1, -2))
    assert taken.sum() > 200 and agree[taken].mean() > 0.99


def test_nobody_seen_by_two_cameras_is_an_error(scene):
    rig, _, kp_s, _, _ = scene
    lonely = [[np.zeros((0, kp_s.n_points, 3))] * 10 for _ in rig]
    lonely[0] = [np.concatenate([kp_s.xy[0, f], kp_s.confidence[0, f][:, None]], -1)[None]
                 for f in range(10)]
    with pytest.raises(InvalidInput, match="no person was seen consistently"):
        main_person(lonely, rig, rate_hz=RATE_HZ, names=kp_s.names)
    with pytest.raises(InvalidInput, match="3 cameras of detections but 4"):
        main_person(lonely[:3], rig, rate_hz=RATE_HZ, names=kp_s.names)
