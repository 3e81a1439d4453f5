"""Least-squares bone lengths over a pass (beyond seed 000): analytic and twin truth."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.sim import walkway as ww
from gaitscope.sim.scenes import walkway_lab
from gaitscope.tactile import bone_fit as bf
from gaitscope.tactile import skeleton as sk

from .test_skeleton import LEN, _analytic_scene


def test_exact_model_scene_is_recovered():
    # seed 000's assumptions hold exactly; one body (rigid widths) translated along the
    # walk and in depth; O1 (X, Y, Z) → walkway-like (−X, −Z, Y)
    base, _, _ = _analytic_scene(1, np.random.default_rng(4))
    rng = np.random.default_rng(5)
    joints = base + np.column_stack([rng.uniform(-0.8, 0.8, 12), np.zeros(12),
                                     rng.uniform(-0.3, 0.3, 12)])[:, None]
    w = np.stack([-joints[..., 0], -joints[..., 2], joints[..., 1]], -1)[:, :12]
    rays = w / w[..., 1:2]                         # camera-z depth = −Z = walkway y here
    foot = np.array([0.12, 0.0, -0.06])            # M in the ankle's plane, rigid
    m = w[:, 10:12] + foot
    fit = bf.PassBoneFit().fit(rays, np.zeros(3), m)
    got = dict(zip(bf.LENGTH_NAMES, fit.lengths_m_, strict=True))
    for bone in ("shank", "thigh", "forearm", "upper_arm"):
        assert got[bone] == pytest.approx(LEN[bone], abs=1e-6)
    assert got["foot"] == pytest.approx(np.linalg.norm(foot), abs=1e-6)
    np.testing.assert_allclose(fit.joints_, w, atol=1e-5)


def _twin_pass(step=6):
    scene = walkway_lab(seed=0)
    motion, truth, walkway = (scene.trial.motion, scene.sensors["pressure_truth"],
                              scene.sensors["walkway"])
    cam = ww.walkway_camera(walkway, misalignment_deg=2.0, rng=np.random.default_rng(5))
    idx = np.arange(0, motion.n_frames, step)
    t = motion.times_s[idx]
    lab = np.stack([motion[n][idx] for n in sk.JOINTS_2D], 1)
    m = np.full((len(idx), 2, 3), np.nan)
    for s in truth.steps:   # M known while the forefoot carries the step's peak
        near = np.abs(t - s.peak_s) < 0.021
        m[near, "RL".index(s.side)] = [*s.m_m, 0.0]
    rays, centre = bf.walkway_rays(cam, ww.frame_corner_pixels(cam, walkway),
                                   cam.project(lab))
    wk = np.concatenate([walkway.to_walkway(lab), lab[..., 2:]], -1)
    return rays, centre, m, wk, cam, walkway, motion


def test_walkway_rays_recover_the_camera_without_adjustment():
    rays, centre, _, wk, cam, walkway, _ = _twin_pass(20)
    np.testing.assert_allclose(centre, [*walkway.to_walkway(cam.center), cam.center[2]],
                               atol=1e-6)
    depth = (wk - centre) @ cam.R[2]               # camera-z of the true joints
    np.testing.assert_allclose(centre + depth[..., None] * rays, wk, atol=1e-6)


# measured (walkway_lab(seed=0), every 6th frame of 100 Hz = 59 frames, exact keypoints,
# camera misaligned by N(0, 2°) — eq. (2) broken): errors mm shank +2.0, thigh −1.4,
# foot −0.2, forearm −0.9, upper arm −2.3, trunk −0.5, shoulder width +2.9, hip width
# +11.2 (the swing-plane prior pulls the hips out towards the feet's planes)
TOL_MM = {"shank": 3.0, "thigh": 3.0, "foot": 2.0, "forearm": 2.0, "upper_arm": 3.5,
          "trunk": 2.0, "shoulder_width": 4.0, "hip_width": 15.0}
# with 20 % of the joints hidden at random: measured shank +1.6, thigh −2.2, foot −0.6,
# forearm −1.0, upper arm −3.5, trunk −1.9, shoulder width −2.7, hip width +12.8
TOL_HIDDEN_MM = {**TOL_MM, "upper_arm": 5.0, "trunk": 3.0}


def _true_lengths(wk, motion):
    ix = {n: k for k, n in enumerate(sk.JOINTS_2D)}
    true = {b: np.linalg.norm(wk[:, ix[a]] - wk[:, ix[c]], axis=-1).mean()
            for b, (a, c) in sk.BONES.items() if b != "trunk"}
    true["trunk"] = np.linalg.norm(wk[:, 0:2].mean(1) - wk[:, 6:8].mean(1), axis=-1).mean()
    true["foot"] = np.linalg.norm(motion["ankle_r"] - motion["toe_r"], axis=-1).mean()
    return true


def test_twin_pass_bone_lengths():
    rays, centre, m, wk, _, _, motion = _twin_pass()
    fit = bf.PassBoneFit().fit(rays, centre, m)
    true = _true_lengths(wk, motion)
    for k, name in enumerate(bf.LENGTH_NAMES):
        assert abs(fit.lengths_m_[k] - true[name]) * 1e3 < TOL_MM[name], name
    assert np.isfinite(fit.lengths_sd_m_).all() and (fit.lengths_sd_m_ > 0).all()
    assert (fit.lengths_sd_m_ < 0.01).all()


def test_twin_pass_with_hidden_joints():
    rays, centre, m, wk, _, _, motion = _twin_pass()
    hidden = np.random.default_rng(1).random(rays.shape[:2]) < 0.2
    rays[hidden] = np.nan
    fit = bf.PassBoneFit().fit(rays, centre, m)
    true = _true_lengths(wk, motion)
    for k, name in enumerate(bf.LENGTH_NAMES):
        assert abs(fit.lengths_m_[k] - true[name]) * 1e3 < TOL_HIDDEN_MM[name], name
    # hidden joints are NaN; so is a seen joint no kept residual touches (all its
    # partners hidden in that frame)
    assert np.isnan(fit.joints_[hidden]).all()
    assert np.isfinite(fit.joints_[~hidden]).all(-1).mean() > 0.9       # measured 0.93
    # no wrist or elbow ever seen: the arm lengths are unknown, the rest still fit
    rays[:, 2:6] = np.nan
    fit = bf.PassBoneFit().fit(rays, centre, m)
    got = dict(zip(bf.LENGTH_NAMES, fit.lengths_m_, strict=True))
    assert np.isnan(got["upper_arm"]) and np.isnan(got["forearm"])
    assert np.isnan(fit.lengths_sd_m_[[1, 2]]).all()
    assert abs(got["shank"] - true["shank"]) < 0.004 and abs(got["thigh"] - true["thigh"]) < 0.004


def test_one_foot_anchored_starts_on_the_right_side():
    """M for one foot only: the other side must start a walking base away (not on the
    same plane, which leads to the mirrored minimum)."""
    rays, centre, m, wk, _, _, motion = _twin_pass()
    m[:, 0] = np.nan                                   # no M of the right (near) foot
    fit = bf.PassBoneFit().fit(rays, centre, m)
    true = _true_lengths(wk, motion)
    for name in ("thigh", "shank", "forearm", "upper_arm"):
        k = bf.LENGTH_NAMES.index(name)
        assert abs(fit.lengths_m_[k] - true[name]) < 0.006, name


def test_invalid_inputs_raise():
    with pytest.raises(InvalidInput):
        bf.PassBoneFit().fit(np.ones((3, 11, 3)), np.zeros(3), np.zeros((3, 2, 3)))
    with pytest.raises(InvalidInput):
        bf.PassBoneFit().fit(np.ones((3, 12, 3)), np.zeros(3), np.full((3, 2, 3), np.nan))
    with pytest.raises(InvalidInput):
        bf.PassBoneFit().fit(np.ones((3, 12, 3)), np.zeros(2), np.zeros((3, 2, 3)))
    with pytest.raises(InvalidInput):
        bf.walkway_rays("camera", np.zeros((4, 2)), np.zeros((1, 2)))


def test_upper_body_left_out_without_a_trunk_frame():
    """The far hip never seen (seed 000's premise): no frame ties the arms to the legs,
    so the arm lengths are NaN instead of a confident wrong scale; the legs still fit."""
    rays, centre, m, wk, _, _, motion = _twin_pass()
    rays[:, 7] = np.nan                                  # hip_l
    fit = bf.PassBoneFit().fit(rays, centre, m)
    got = dict(zip(bf.LENGTH_NAMES, fit.lengths_m_, strict=True))
    for name in ("shoulder_width", "upper_arm", "forearm", "trunk"):
        assert np.isnan(got[name]), name
    true = _true_lengths(wk, motion)
    assert abs(got["shank"] - true["shank"]) < 0.004
    assert fit.converged_


def test_near_side_start_for_a_left_camera_order():
    """Only the near foot has M, the near side being index 1 (camera on the left, in
    this pass's labels swapped): the far side must start farther from the camera."""
    rays, centre, m, wk, _, _, motion = _twin_pass()
    swap = np.arange(12).reshape(6, 2)[:, ::-1].ravel()
    rays, m = rays[:, swap], m[:, ::-1].copy()
    m[:, 0] = np.nan                                    # the far foot (now index 0)
    fit = bf.PassBoneFit().fit(rays, centre, m, near_side=1)
    true = _true_lengths(wk, motion)
    for name in ("thigh", "shank", "forearm"):
        k = bf.LENGTH_NAMES.index(name)
        assert abs(fit.lengths_m_[k] - true[name]) < 0.006, name


def test_invalid_settings_raise():
    for kw in ({"sigma_bone_m": 0.0}, {"sigma_plane_m": np.nan}, {"max_iterations": 0}):
        with pytest.raises(InvalidInput):
            bf.PassBoneFit(**kw)
    rays, centre, m, *_ = _twin_pass(20)
    with pytest.raises(InvalidInput, match="near_side"):
        bf.PassBoneFit().fit(rays, centre, m, near_side=2)
