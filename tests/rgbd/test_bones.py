"""Bone-length repair of occluded lifted joints (beyond seed 001)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.rgbd.bones import (
    LEG_BONES,
    WALKING_PROCESS_NOISE,
    BoneRepairer,
    bone_lengths,
    process_noise_for,
    repair_with_bones,
)

NAMES = ("mid_hip", "hip_l", "hip_r", "knee_l", "knee_r", "ankle_l", "ankle_r",
         "heel_l", "heel_r", "toe_l", "toe_r")
LOWER_LIMB = tuple(f"{j}_{s}" for j in ("hip", "knee", "ankle", "heel", "toe") for s in "lr")


def _skeleton(n_frames: int = 40) -> np.ndarray:
    """A walking-like leg skeleton ``(frames, 11, 3)`` about 3 m in front of the camera
    (camera frame: x right, y down, z forward), exact bone lengths, legs swinging."""
    t = np.linspace(0.0, 1.2, n_frames)
    pelvis = np.stack([0.3 * t, np.full_like(t, -0.1), 3.0 - 0.5 * t], axis=1)
    side = np.array([0.6, 0.0, 0.8])                       # pelvis axis (unit)
    pts = np.empty((n_frames, len(NAMES), 3))
    pts[:, 0] = pelvis
    for k, (s, sign) in enumerate((("l", -1.0), ("r", 1.0))):
        phase = 2 * np.pi * t + k * np.pi
        hip = pelvis + sign * 0.09 * side
        thigh = 0.43 * np.stack([0.3 * np.sin(phase), np.cos(0.3 * np.sin(phase)),
                                 0.4 * np.sin(phase)], axis=1)
        thigh /= np.linalg.norm(thigh, axis=1, keepdims=True) / 0.43
        knee = hip + thigh
        shank = np.stack([0.1 * np.sin(phase + 0.5), np.ones_like(t),
                          0.3 * np.sin(phase - 0.4)], axis=1)
        ankle = knee + 0.45 * shank / np.linalg.norm(shank, axis=1, keepdims=True)
        heel = ankle + np.array([0.0, 0.085, 0.0])
        toe = ankle + 0.14 * np.array([1.0, 0.2, 0.1]) / np.linalg.norm([1.0, 0.2, 0.1])
        for name, v in (("hip", hip), ("knee", knee), ("ankle", ankle), ("heel", heel),
                        ("toe", toe)):
            pts[:, NAMES.index(f"{name}_{s}")] = v
    return pts


def _push(points: np.ndarray, name: str, frames, metres: float) -> np.ndarray:
    """Move joint ``name`` ``metres`` toward the camera along its ray in ``frames``."""
    out = points.copy()
    j = NAMES.index(name)
    p = out[frames, j]
    out[frames, j] = p * (1.0 - metres / np.linalg.norm(p, axis=-1, keepdims=True))
    return out


# -- analytic ------------------------------------------------------------------------
def test_consistent_skeleton_is_unchanged():
    pts = _skeleton()
    fixed, moved = repair_with_bones(pts, NAMES)
    np.testing.assert_allclose(fixed, pts, rtol=0, atol=1e-12)
    assert not moved.any()


def test_lengths_are_the_skeletons_and_robust_to_occluded_frames():
    pts = _skeleton()
    truth = bone_lengths(pts, NAMES)
    np.testing.assert_allclose(truth, [0.09, 0.09, 0.43, 0.43, 0.45, 0.45, 0.085, 0.085,
                                       0.14, 0.14], atol=1e-9)
    bad = _push(_push(pts, "knee_l", slice(0, 12), 0.2), "ankle_r", slice(5, 15), 0.25)
    np.testing.assert_allclose(bone_lengths(bad, NAMES), truth, atol=1e-3)   # 1 mm


@pytest.mark.parametrize("name", ["knee_l", "ankle_r", "toe_l", "heel_r", "hip_l"])
def test_joint_pushed_toward_the_camera_is_restored(name):
    pts = _skeleton()
    frames = slice(10, 20)
    bad = _push(pts, name, frames, 0.20)
    fixed, moved = repair_with_bones(bad, NAMES, lengths=bone_lengths(pts, NAMES))
    j = NAMES.index(name)
    err = np.linalg.norm(fixed[frames, j] - pts[frames, j], axis=-1)
    assert err.max() < 0.01                                                  # 1 cm
    assert moved[frames, j].all()
    # the other joints stay where they were (to 1e-12)
    others = np.delete(np.arange(len(NAMES)), j)
    np.testing.assert_allclose(fixed[:, others], pts[:, others], rtol=0, atol=1e-12)
    # and each bone of the joint has its length back (1 mm)
    for b, (p, d) in enumerate(LEG_BONES):
        if name in (p, d):
            length = np.linalg.norm(fixed[frames, NAMES.index(d)]
                                    - fixed[frames, NAMES.index(p)], axis=-1)
            np.testing.assert_allclose(length, bone_lengths(pts, NAMES)[b], atol=1e-3)


def test_occluded_knee_between_a_visible_hip_and_ankle():
    """The knee is hidden, the ankle below it is fine: the knee moves, not the ankle."""
    pts = _skeleton()
    bad = _push(pts, "knee_r", slice(0, 40), 0.25)
    fixed, moved = repair_with_bones(bad, NAMES, lengths=bone_lengths(pts, NAMES))
    assert np.linalg.norm(fixed[:, NAMES.index("knee_r")] - pts[:, NAMES.index("knee_r")],
                          axis=-1).max() < 0.01
    assert not moved[:, NAMES.index("ankle_r")].any()


def test_ray_that_misses_the_sphere_takes_its_closest_point():
    names = ("hip_l", "knee_l")
    # the knee's ray passes 3 · 0.5 / sqrt(4.25) = 0.728 m from the hip, beyond 0.45 m:
    # the knee goes to the ray's point closest to the hip, u (u · hip)
    pts = np.array([[[0.0, 0.0, 3.0], [0.5, 0.0, 2.0]]])
    fixed, moved = repair_with_bones(pts, names, lengths=[0.45], bones=[names], root=None,
                                     max_shift_m=1.0)
    np.testing.assert_allclose(fixed[0, 1], np.array([0.5, 0.0, 2.0]) * 6.0 / 4.25,
                               atol=1e-12)
    assert moved[0].tolist() == [False, True]
    # that is a 0.82 m shift: beyond max_shift_m (0.4 m by default) the joint stays
    kept, moved = repair_with_bones(pts, names, lengths=[0.45], bones=[names], root=None)
    np.testing.assert_array_equal(kept, pts)
    assert not moved.any()


def test_streaming_repairer_matches_the_batch_once_lengths_are_learnt():
    pts = _skeleton(60)
    bad = _push(pts, "ankle_l", slice(40, 50), 0.2)
    rep = BoneRepairer(min_frames=30).reset(NAMES)
    online = np.stack([rep.update(f) for f in bad])
    np.testing.assert_allclose(rep.lengths_, bone_lengths(pts, NAMES), atol=1e-3)
    j = NAMES.index("ankle_l")
    assert np.linalg.norm(online[40:50, j] - pts[40:50, j], axis=-1).max() < 0.01


def test_process_noise_by_joint():
    q = process_noise_for(("mid_hip", "ankle_l", "nose"))
    np.testing.assert_array_equal(q, [WALKING_PROCESS_NOISE["mid_hip"],
                                      WALKING_PROCESS_NOISE["ankle_l"], 5.0])


def test_invalid_input():
    with pytest.raises(InvalidInput, match="points"):
        repair_with_bones(np.zeros((3, 4, 3)), NAMES)
    with pytest.raises(InvalidInput, match="lengths"):
        repair_with_bones(_skeleton(), NAMES, lengths=[0.4, 0.4])
    with pytest.raises(InvalidInput, match="update"):
        BoneRepairer().update(np.zeros((11, 3)))


# -- twin ----------------------------------------------------------------------------
def test_twin_tail_drops_with_exact_2d_joints():
    """Robot camera, exact 2D joints, depth with sensor noise and holes: the p95 of the
    lower-limb errors (occluded heels, ankles, toes) falls from 184 mm to 125 mm
    (measured, seed 0; seeds 1–7: factors 0.56–0.82); asserted: a factor 0.8 or
    better, the median not worse."""
    from gaitscope.rgbd import DepthLifter, filter_depth
    from gaitscope.sim.detector import detect_keypoints
    from gaitscope.sim.scenes import rgbd_robot

    seq = rgbd_robot(seed=0, moving=True, n_frames=30, image_size=(320, 240)).sensors["rgbd"]
    cam = seq.camera.camera((np.eye(3), np.zeros(3)))
    kp, _ = detect_keypoints(seq.joints, cam, model="body25", rng=np.random.default_rng(0),
                             noise_frac=0.0, dropout_fraction=0.0, swap_fraction=0.0)
    lifted = DepthLifter().lift(kp, filter_depth(seq.depth_m), cam).motion_
    names = list(lifted.names)
    fixed, moved = repair_with_bones(lifted.positions, names)
    truth = seq.joints.select(names).positions
    sel = [names.index(n) for n in LOWER_LIMB]
    before = np.linalg.norm(lifted.positions - truth, axis=-1)[:, sel]
    after = np.linalg.norm(fixed - truth, axis=-1)[:, sel]
    p95 = [np.nanpercentile(e, 95) for e in (before, after)]
    assert p95[1] < 0.8 * p95[0]
    assert np.nanmedian(after) <= np.nanmedian(before) + 1e-3
    assert np.isnan(after).sum() == np.isnan(before).sum()      # nothing lost or invented
