"""Seed 000 skeleton geometry (eqs. 3, 7–13): analytic scenes and the walkway twin."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.sim import walkway as ww
from gaitscope.sim.scenes import walkway_lab
from gaitscope.tactile import skeleton as sk
from gaitscope.tactile import spatial as sp

P = 0.027
LEN = {"shank": 0.45, "thigh": 0.43, "forearm": 0.25, "upper_arm": 0.30}


def _chain(top_y, mid_xy, dist_angle, mid_angle, z_r, z_l, lower, upper):
    """A right/left limb pair meeting all of seed 000's assumptions, O1 (2, 3, 3):
    [side, (distal, mid, proximal), xyz]; proximal joints level (equal Y)."""
    out = np.empty((2, 3, 3))
    for s, z in enumerate((z_r, z_l)):
        mid = np.array([mid_xy[s][0], mid_xy[s][1]])
        a = dist_angle[s]
        distal = mid + lower * np.array([np.sin(a), -np.cos(a)])
        # proximal at height top_y, |proximal − mid| = upper: pick the x offset's sign
        dy = top_y - mid[1]
        dx = np.sqrt(upper ** 2 - dy ** 2) * np.sign(mid_angle[s])
        prox = mid + np.array([dx, dy])
        out[s] = np.column_stack([np.stack([distal, mid, prox]), np.full(3, z)])
    return out


def _analytic_scene(n, rng):
    """Frames of O1 joints (n, 14, 3), M points (n, 2, 3) and image points (n, 12, 2)."""
    joints = np.empty((n, 14, 3))
    m = np.empty((n, 2, 3))
    for f in range(n):
        z5 = -rng.uniform(1.8, 2.6)
        half = rng.uniform(0.06, 0.12)
        z_r, z_l = z5 + half, z5 - half        # right nearer (camera on the right)
        x0 = rng.uniform(-0.8, 0.8)
        hip_y = rng.uniform(0.05, 0.2)
        legs = _chain(hip_y, [(x0 + 0.15, hip_y - 0.42), (x0 - 0.1, hip_y - 0.40)],
                      rng.uniform(-0.4, 0.4, 2), rng.uniform(-0.6, 0.6, 2), z_r, z_l,
                      LEN["shank"], LEN["thigh"])
        zr1, zl1 = z5 + 1.05 * half, z5 - 1.05 * half
        sh_y = hip_y + 0.5
        arms = _chain(sh_y, [(x0 - 0.1, sh_y - 0.29), (x0 + 0.08, sh_y - 0.295)],
                      rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.3, 0.3, 2), zr1, zl1,
                      LEN["forearm"], LEN["upper_arm"])
        # JOINTS_2D order: S, E, W, H, K, A (right, left)
        for limb, level in ((arms, 0), (legs, 6)):
            for j in range(3):          # proximal, mid, distal
                joints[f, level + 2 * j:level + 2 * j + 2] = limb[:, 2 - j]
        m[f, 0] = [x0 + 0.3, -0.8, z5 + half]
        m[f, 1] = [x0 - 0.3, -0.8, z5 - half]
    # arms shifted along X so that S_C is straight above H_C (a rigid trunk)
    joints[:, :6, 0] += (joints[:, 6:8, 0].mean(1) - joints[:, 0:2, 0].mean(1))[:, None]
    joints[:, 12] = joints[:, 0:2].mean(1)
    joints[:, 13] = joints[:, 6:8].mean(1)
    image = P * joints[:, :12, :2] / joints[:, :12, 2:]   # eq. (3): x' = p X / Z
    return joints, m, image


def test_analytic_scene_is_rebuilt_exactly():
    joints, m, image = _analytic_scene(40, np.random.default_rng(0))
    hidden = image.copy()
    hidden[:, [0, 1, 6, 7]] += 0.1 * (image[:, [0, 1, 6, 7]] - image[:, [2, 3, 8, 9]])
    r = sk.WalkwaySkeleton(P).solve(hidden, m)   # only the hip/shoulder directions
    np.testing.assert_allclose(r.joints_, joints, atol=1e-9)
    for bone in ("shank", "thigh", "forearm", "upper_arm"):
        np.testing.assert_allclose(r.bone_lengths_m_[bone], LEN[bone], atol=1e-9)
    np.testing.assert_allclose(r.plane_depths_m_[:, 4], m[..., 2].mean(1), atol=1e-12)


def test_explicit_slopes_give_the_same_result():
    joints, m, image = _analytic_scene(10, np.random.default_rng(1))
    d = image[:, [6, 7, 0, 1]] - image[:, [8, 9, 2, 3]]
    k = d[..., 1] / d[..., 0]
    r = sk.WalkwaySkeleton(P).solve(np.where(np.isin(np.arange(12), [0, 1, 6, 7])[:, None],
                                             np.nan, image), m,
                                    thigh_slopes=k[:, :2], upper_arm_slopes=k[:, 2:])
    np.testing.assert_allclose(r.joints_, joints, atol=1e-9)


def test_equal_proportion_model_sets_every_bone():
    joints, _, _ = _analytic_scene(5, np.random.default_rng(2))
    lengths = {"shoulder_width": 0.40, "upper_arm": 0.31, "forearm": 0.26, "hip_width": 0.16,
               "thigh": 0.44, "shank": 0.43, "trunk": 0.52}
    model = sk.equal_proportion_model(joints, lengths)
    ix = {n: k for k, n in enumerate(sk.JOINTS_3D)}
    for bone, (a, b) in sk.BONES.items():
        np.testing.assert_allclose(np.linalg.norm(model[:, ix[a]] - model[:, ix[b]], axis=-1),
                                   lengths[bone], atol=1e-12)
    for a, b in (("hip_l", "knee_l"), ("elbow_l", "wrist_l")):
        bone = "thigh" if a == "hip_l" else "forearm"
        np.testing.assert_allclose(np.linalg.norm(model[:, ix[a]] - model[:, ix[b]], axis=-1),
                                   lengths[bone], atol=1e-12)
    np.testing.assert_allclose(model[:, ix["mid_hip"]], joints[:, ix["mid_hip"]])


def _twin_frames(distance_m, side):
    """Seed 000 frames (equal load = widest step) of the twin: exact image points, true M
    points through eq. (6), true joints in O1."""
    scene = walkway_lab(seed=0)
    walkway, truth, motion = (scene.sensors["walkway"], scene.sensors["pressure_truth"],
                              scene.trial.motion)
    cam = ww.walkway_camera(walkway, distance_m=distance_m, side=side)
    corners = sp.image_coordinates(cam, ww.frame_corner_pixels(cam, walkway), focal_m=P)
    g = sp.frame_gammas(corners)
    idx = [int(np.argmin(abs(motion.times_s - t))) for t in truth.equal_load_s]
    lab = np.stack([motion[n][idx] for n in sk.JOINTS_2D], 1)
    m = []
    for t in motion.times_s[idx]:
        on = {s.side: s.m_m for s in truth.steps if s.start_s <= t <= s.end_s}
        m.append([on["R"], on["L"]])
    m = np.array(m)
    if side == "L":   # O2's origin b turns with the camera (sim.walkway notes)
        m = np.array([walkway.frame_length_m, walkway.frame_width_m]) - m
    m_o1 = sp.walkway_to_camera(m, corners, g, focal_m=P)
    image = sp.image_coordinates(cam, cam.project(lab), focal_m=P)
    true = np.concatenate([lab, lab[:, 0:2].mean(1, keepdims=True),
                           lab[:, 6:8].mean(1, keepdims=True)], 1)
    return image, m_o1, sp.lab_to_o1(cam, true)


def _true_lengths(joints):
    ix = {n: k for k, n in enumerate(sk.JOINTS_3D)}
    return {b: np.linalg.norm(joints[:, ix[a]] - joints[:, ix[c]], axis=-1)
            for b, (a, c) in sk.BONES.items()}


# measured on walkway_lab(seed=0), 7 equal-load frames, exact keypoints (mm, max |error|):
# shank 10.3, forearm 13.2 at either distance; thigh 14.8, upper arm 42.3, trunk 11.4
# with proximal="keypoints"
TOL_MM = {"shank": 12.0, "forearm": 15.0}
TOL_KP_MM = {"shank": 12.0, "forearm": 15.0, "thigh": 17.0, "upper_arm": 45.0,
             "trunk": 13.0}


@pytest.mark.parametrize("distance_m", [2.33, 1.85])
def test_twin_bone_lengths_from_exact_keypoints(distance_m):
    image, m, true = _twin_frames(distance_m, "R")
    truth = _true_lengths(true)
    paper = sk.WalkwaySkeleton(P).solve(image, m).bone_lengths_m_
    for bone, tol in TOL_MM.items():
        assert np.nanmax(np.abs(paper[bone] - truth[bone])) * 1e3 < tol, bone
    kps = sk.WalkwaySkeleton(P, proximal="keypoints").solve(image, m).bone_lengths_m_
    for bone, tol in TOL_KP_MM.items():
        assert np.nanmax(np.abs(kps[bone] - truth[bone])) * 1e3 < tol, bone


def test_twin_left_camera_matches_the_right_one_in_shanks():
    image, m, true = _twin_frames(2.33, "L")
    r = sk.WalkwaySkeleton(P).solve(image[:, _MIRROR], m[:, ::-1])
    # from the left the walker's left leg is the near one: swap R/L labels in and out
    truth = _true_lengths(true[:, _MIRROR3])
    assert np.nanmax(np.abs(r.bone_lengths_m_["shank"] - truth["shank"])) * 1e3 < 15.0


_MIRROR = np.arange(12).reshape(6, 2)[:, ::-1].ravel()
_MIRROR3 = np.r_[_MIRROR, 12, 13]


def test_invalid_inputs_raise():
    _, m, image = _analytic_scene(3, np.random.default_rng(3))
    with pytest.raises(InvalidInput):
        sk.WalkwaySkeleton(P).solve(image[:, :10], m)
    with pytest.raises(InvalidInput):
        sk.WalkwaySkeleton(P).solve(image, m[:2])
    with pytest.raises(InvalidInput):
        sk.WalkwaySkeleton(P).solve(image, -m)            # M behind the camera
    with pytest.raises(InvalidInput):
        sk.WalkwaySkeleton(-1.0).solve(image, m)
    with pytest.raises(InvalidInput):
        sk.WalkwaySkeleton(P, proximal="guess").solve(image, m)
    with pytest.raises(InvalidInput):
        sk.WalkwaySkeleton(P).solve(image, m, thigh_slopes=np.zeros(3))
    with pytest.raises(InvalidInput):
        sk.equal_proportion_model(np.zeros((14, 2)), {})
    with pytest.raises(InvalidInput):
        sk.equal_proportion_model(np.zeros((14, 3)), {"thigh": 0.4})


def test_public_steps_compose_into_solve():
    joints, m, image = _analytic_scene(6, np.random.default_rng(6))
    z5 = sk.plane5_depth(m[:, 0], m[:, 1])
    l_r, l_l = (np.linalg.norm(image[:, 10 + s] - image[:, 8 + s], axis=-1) for s in (0, 1))
    z3, z4 = sk.pair_plane_depths(z5, l_r, l_l)
    h_r, h_l = sk.hidden_joints(image[:, 8], image[:, 9], image[:, 6] - image[:, 8],
                                image[:, 7] - image[:, 9], z3 / z4)
    np.testing.assert_allclose(sk.back_project(h_r, z3, P), joints[:, 6], atol=1e-9)
    np.testing.assert_allclose(sk.back_project(h_l, z4, P), joints[:, 7], atol=1e-9)
    np.testing.assert_allclose(sk.WalkwaySkeleton(P).solve(image, m).plane_depths_m_[:, 2:4],
                               np.column_stack([z3, z4]), atol=1e-12)
