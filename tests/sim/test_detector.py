"""The 2D keypoint detector model: exact without noise, and every corruption as stated."""

import numpy as np
import pytest

from gaitscope.data import Camera, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim import walk
from gaitscope.sim.detector import NOISE_FACTORS, detect_keypoints
from gaitscope.skeleton import keypoint_names

HEIGHT_M = 1.75
CLEAN = dict(noise_frac=0.0, swap_fraction=0.0, dropout_fraction=0.0, min_confidence=0.0)


def full_body(duration_s: float = 4.0, rate_hz: float = 100.0) -> Motion:
    """The twin's joints (every BODY_25 / COCO-17 keypoint), walking along +x from x = 0."""
    return walk(height_m=HEIGHT_M, duration_s=duration_s, rate_hz=rate_hz).motion


def look_from(name: str, centre: tuple[float, float, float],
              direction: tuple[float, float, float]) -> Camera:
    z = np.asarray(direction, float) / np.linalg.norm(direction)
    y = np.array([0.0, 0.0, -1.0]) - z * -z[2]
    y /= np.linalg.norm(y)
    R = np.stack([np.cross(y, z), y, z])
    K = np.array([[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]])
    return Camera(name, (640, 480), K, np.zeros(5), R, -R @ np.asarray(centre, float))


@pytest.fixture(scope="module")
def motion():
    return full_body()


@pytest.fixture(scope="module")
def cameras():
    # a side view of the right side, 5 m from the line of walking, and an oblique view
    return (look_from("side", (2.5, -5.0, 0.9), (0.0, 1.0, 0.0)),
            look_from("oblique", (6.5, -4.0, 1.0), (-1.0, 1.0, -0.05)))


def test_without_noise_the_detections_are_the_projections(motion, cameras):
    kp, truth = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(0),
                                 **CLEAN)
    names = keypoint_names("body25")
    for c, cam in enumerate(cameras):
        expected = cam.project(motion.select(names).positions)
        w, h = cam.size
        inside = ((expected >= -0.5) & (expected < [w - 0.5, h - 0.5])).all(axis=-1)
        np.testing.assert_array_equal(kp.xy[c], np.where(inside[..., None], expected, np.nan))
        np.testing.assert_array_equal(truth.xy_px[c], expected)
        np.testing.assert_array_equal(truth.visible[c], inside)
    assert truth.visible.mean() > 0.95


def test_models_report_their_own_names_and_order(cameras):
    legs = full_body(1.0, 50.0).select(                       # a twin with no upper body
        ["mid_hip", *(f"{j}_{s}" for j in ("hip", "knee", "ankle", "heel", "toe") for s in "lr")])
    for model, n in (("coco17", 17), ("body25", 25)):
        kp, _ = detect_keypoints(legs, cameras, model=model, rng=np.random.default_rng(1), **CLEAN)
        assert kp.names == keypoint_names(model) and len(kp.names) == n
        for i, name in enumerate(kp.names):
            if name in legs:
                np.testing.assert_array_equal(kp.xy[0, :, i], cameras[0].project(legs[name]))
            else:                                     # the twin lacks it: never detected
                assert np.isnan(kp.xy[:, :, i]).all() and np.isnan(kp.confidence[:, :, i]).all()
    assert keypoint_names("coco17")[5:7] == ("shoulder_l", "shoulder_r")
    assert keypoint_names("body25")[8] == "mid_hip"


def test_noise_sd_per_keypoint_is_the_stated_one(motion, cameras):
    noise_frac = 0.015
    kp, truth = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(2),
                                 noise_frac=noise_frac, swap_fraction=0.0, dropout_fraction=0.0,
                                 min_confidence=0.0)
    # the stated SD: noise_frac × factor × fy·H/z̄ (the side camera is 5 m from the walk)
    np.testing.assert_allclose(truth.scale_px[0], 500 * HEIGHT_M / 5.0, rtol=0.03)
    i_hip, i_ankle = kp.index("hip_r"), kp.index("ankle_r")
    seen = ~truth.occluded[0, :, i_hip]
    np.testing.assert_allclose(truth.sd_px[0, seen, i_hip], noise_frac * truth.scale_px[0, seen],
                               rtol=1e-12)
    ratio = truth.sd_px[..., i_ankle] / truth.sd_px[..., i_hip]
    both = ~truth.occluded[..., i_hip] & ~truth.occluded[..., i_ankle]
    np.testing.assert_allclose(ratio[both], NOISE_FACTORS["ankle"], rtol=1e-12)
    # measured per-keypoint error SD within ±20 % of the stated SD
    err = kp.xy - truth.xy_px
    ok = np.isfinite(err).all(axis=-1)
    for p, name in enumerate(kp.names):
        e, sd = err[..., p, :][ok[..., p]], truth.sd_px[..., p][ok[..., p]]
        measured = np.sqrt(np.mean(e ** 2))
        stated = np.sqrt(np.mean(sd ** 2))
        assert measured == pytest.approx(stated, rel=0.2), name
    # a fixed pixel SD instead of one that scales with the person
    _, fixed = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(2),
                                noise_px=2.0, occluded_noise_gain=1.0)
    np.testing.assert_allclose(fixed.sd_px[..., i_ankle], 2.0 * NOISE_FACTORS["ankle"])
    # mean radial error: 2–5 % of the person's image height, like published detectors
    radial = np.linalg.norm(err, axis=-1)[ok] / np.broadcast_to(truth.scale_px[..., None],
                                                                 ok.shape)[ok]
    assert 0.02 < radial.mean() < 0.05


def test_jitter_is_ar1_with_the_stated_correlation(motion, cameras):
    tau_s = 0.05
    kp, truth = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(3),
                                 jitter_tau_s=tau_s, swap_fraction=0.0, dropout_fraction=0.0,
                                 min_confidence=0.0)
    z = (kp.xy - truth.xy_px) / truth.sd_px[..., None]           # unit AR(1) innovations
    ok = np.isfinite(z[:, 1:] * z[:, :-1])
    lag1 = np.mean((z[:, 1:] * z[:, :-1])[ok]) / np.mean((z[:, 1:] ** 2)[ok])
    assert lag1 == pytest.approx(np.exp(-1 / (motion.rate_hz * tau_s)), abs=0.03)


def test_dropout_fraction_and_threshold(motion, cameras):
    fraction = 0.1
    kp, truth = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(4),
                                 dropout_fraction=fraction, dropout_duration_s=0.02,
                                 occluded_confidence=1.0, confidence_sd=0.0, centre_falloff=0.0,
                                 edge_margin_px=0.0, swap_fraction=0.0)
    detectable = truth.visible & np.isfinite(truth.xy_px).all(axis=-1)
    # ~1000 bursts of mean length 2 frames: 3 SD of the fraction is < 15 %
    assert truth.dropped[detectable].mean() == pytest.approx(fraction, rel=0.15)
    lost = np.isnan(kp.xy).any(axis=-1)
    np.testing.assert_array_equal(lost[truth.dropped], True)
    # with the default confidence model, nothing below ε = 0.2 survives (seed 001, Table II)
    kp, truth = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(4),
                                 dropout_fraction=0.0)
    assert np.nanmin(kp.confidence) >= 0.2
    np.testing.assert_array_equal(kp.thresholded(0.2).xy, kp.xy)
    assert truth.dropped.any() and np.isnan(kp.xy[truth.dropped]).all()


def test_swaps_happen_at_the_requested_rate_and_are_flagged(cameras):
    motion = full_body(duration_s=20.0, rate_hz=50.0)
    fraction = 0.1
    kp, truth = detect_keypoints(motion, cameras, model="coco17", rng=np.random.default_rng(5),
                                 noise_frac=0.0, swap_fraction=fraction, swap_duration_s=0.04,
                                 dropout_fraction=0.0, min_confidence=0.0)
    chains = {"leg": ("hip", "knee", "ankle"), "arm": ("shoulder", "elbow", "wrist")}
    in_front = np.isfinite(truth.xy_px).all(axis=-1).all(axis=-1)     # (cameras, frames)
    per_chain = []
    for bases in chains.values():
        flags = np.stack([truth.swapped[..., kp.index(f"{b}_{s}")] for b in bases for s in "lr"])
        # the whole chain swaps, both sides at once (where the camera sees the person)
        assert (flags[:, in_front] == flags[0][in_front]).all()
        per_chain.append(flags[0][in_front])
    # ~2 × 1400 chain-frames in front of the cameras, bursts of 2 frames: 3 SD ≈ 25 %
    assert np.concatenate(per_chain).size > 2700
    assert np.concatenate(per_chain).mean() == pytest.approx(fraction, rel=0.25)
    for name in ("hip_l", "knee_r", "wrist_l"):
        i, j = kp.index(name), kp.index(name[:-1] + ("r" if name.endswith("l") else "l"))
        sw = truth.swapped[..., i] & np.isfinite(kp.xy[..., i, 0])
        np.testing.assert_array_equal(kp.xy[..., i, :][sw], truth.xy_px[..., j, :][sw])
        keep = ~truth.swapped[..., i] & np.isfinite(kp.xy[..., i, 0])
        np.testing.assert_array_equal(kp.xy[..., i, :][keep], truth.xy_px[..., i, :][keep])
    assert not truth.swapped[..., kp.index("nose")].any()


def test_occluded_keypoints_get_lower_confidence(motion, cameras):
    kp, truth = detect_keypoints(motion, cameras, model="body25", rng=np.random.default_rng(6),
                                 occluded_confidence=0.4, centre_falloff=0.0, edge_margin_px=0.0,
                                 swap_fraction=0.0, dropout_fraction=0.0, min_confidence=0.0)
    side = 0
    # seen from the right, the left hip is behind the pelvis; the right leg is in front
    assert truth.occluded[side, :, kp.index("hip_l")].all()
    for name in ("knee_r", "ankle_r", "shoulder_r"):
        assert not truth.occluded[side, :, kp.index(name)].any()
    conf, occ = kp.confidence, truth.occluded
    ok = np.isfinite(conf)
    ratio = np.mean(conf[ok & occ]) / np.mean(conf[ok & ~occ])
    assert ratio == pytest.approx(0.4, abs=0.04)


def test_confidence_falls_towards_the_image_border(cameras):
    # a person entering the side view at its left edge
    cam = cameras[0]
    near_edge = full_body(1.0, 50.0).transform(np.eye(3), [-1.2, 0.0, 0.0])
    kp, truth = detect_keypoints(near_edge, cam, model="body25", rng=np.random.default_rng(7),
                                 confidence_sd=0.0, occluded_confidence=1.0, swap_fraction=0.0,
                                 dropout_fraction=0.0, min_confidence=0.0, centre_falloff=0.25,
                                 edge_margin_px=20.0, base_confidence=0.9)
    xy = truth.xy_px[0]
    centre = np.array([319.5, 239.5])
    rho2 = (((xy - centre) / centre) ** 2).sum(axis=-1) / 2
    edge_px = np.minimum(xy + 0.5, np.array([640.0, 480.0]) - 0.5 - xy).min(axis=-1)
    expected = 0.9 * (1 - 0.25 * np.clip(rho2, 0, 1)) * np.clip(edge_px / 20.0, 0, 1)
    seen = np.isfinite(kp.confidence[0])
    np.testing.assert_allclose(kp.confidence[0][seen], expected[seen], rtol=1e-12)
    assert ((edge_px[seen] < 20.0) & (expected[seen] < 0.5)).any()    # the ramp is exercised
    assert np.isnan(kp.xy[0][~truth.visible[0]]).all()                 # outside: not detected


def test_same_seed_same_output_and_different_seed_differs(motion, cameras):
    a, ta = detect_keypoints(motion, cameras, model="coco17", rng=np.random.default_rng(8))
    b, tb = detect_keypoints(motion, cameras, model="coco17", rng=np.random.default_rng(8))
    c, _ = detect_keypoints(motion, cameras, model="coco17", rng=np.random.default_rng(9))
    np.testing.assert_array_equal(a.xy, b.xy)
    np.testing.assert_array_equal(a.confidence, b.confidence)
    for field in ("swapped", "dropped", "sd_px"):
        np.testing.assert_array_equal(getattr(ta, field), getattr(tb, field))
    assert not np.array_equal(a.xy, c.xy, equal_nan=True)


@pytest.mark.parametrize("kwargs", [
    {"rng": 42}, {"dropout_fraction": 1.0}, {"swap_fraction": -0.1}, {"model": "body99"},
    {"noise_frac": float("nan")}, {"min_confidence": 1.5},
])
def test_bad_arguments_raise_invalid_input(motion, cameras, kwargs):
    args = {"rng": np.random.default_rng(0), **kwargs}
    with pytest.raises(InvalidInput):
        detect_keypoints(motion, cameras, **args)
