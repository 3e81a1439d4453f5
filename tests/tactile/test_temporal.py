"""TemporalFusion: analytic signals and the twin's camera + walkway (seed 000 §2.1.1)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data import Keypoints2D, Motion
from gaitscope.data.timeseries import resample_linear
from gaitscope.errors import InvalidInput
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.scenes import walkway_lab
from gaitscope.tactile.footprints import FootprintAnalysis
from gaitscope.tactile.stance import stance_intervals
from gaitscope.tactile.temporal import (
    TemporalFusion,
    feet_distance_px,
    matching_cost,
    widest_feet_frames,
)


def _parabolas(n_frames: int, rate: float, period_s: float, phase_s: float) -> np.ndarray:
    """Feet distance made of parabolas peaking at phase + k·period: exact crossings."""
    t = np.arange(n_frames) / rate
    u = ((t - phase_s) / period_s + 0.5) % 1.0 - 0.5
    return 300.0 - 2000.0 * u**2


def test_widest_frames_exact_on_parabolas():
    rate, period, phase = 30.0, 0.55, 0.123
    n = widest_feet_frames(_parabolas(120, rate, period, phase))
    expect = (phase + period * np.arange(len(n))) * rate
    np.testing.assert_allclose(n, expect, atol=1e-9)


def _bumps(n_frames: int, rate: float, peaks_s: np.ndarray) -> np.ndarray:
    """Feet distance with parabolic peaks at ``peaks_s`` (cusps half-way between)."""
    t = np.arange(n_frames) / rate
    nearest = peaks_s[np.abs(t[:, None] - peaks_s).argmin(axis=1)]
    return 300.0 - 2000.0 * (t - nearest) ** 2


def test_t1_exact_analytic():
    rate, offset = 30.0, 1.2345
    peaks = np.cumsum([0.31, 0.55, 0.53, 0.58, 0.56, 0.52, 0.57])   # irregular steps
    d = _bumps(125, rate, peaks)
    np.testing.assert_allclose(widest_feet_frames(d), peaks * rate, atol=1e-9)
    walkway = offset + peaks[2:6]                        # the walkway sees 4 of 7
    fus = TemporalFusion(max_residual_s=0.01).fit(d, walkway, rate_hz=rate)
    assert len(fus.frames_) == 7
    assert abs(fus.offset_s_ - offset) < 1e-9
    assert abs(fus.t1_s_ - (offset + peaks[0])) < 1e-9
    assert abs(fus.camera_to_walkway_s(0.0) - offset) < 1e-9
    assert len(fus.pairs_) == 4 and np.max(np.abs(fus.residual_s_)) < 1e-9
    # the seed's in-order pairing on equal sets (camera frames 30 … of the same walk)
    start = 30
    fus = TemporalFusion(match="order").fit(d[start:106], walkway, rate_hz=rate)
    assert len(fus.frames_) == 4
    assert abs(fus.offset_s_ - (offset + start / rate)) < 1e-9
    # a walkway moment missing, and an extra spurious one far away
    fus = TemporalFusion(max_residual_s=0.01).fit(d, np.r_[np.delete(walkway, 1), 9.0],
                                                  rate_hz=rate)
    assert abs(fus.offset_s_ - offset) < 1e-9 and len(fus.pairs_) == 3


def test_matching_cost_is_l1():
    frames, t = np.array([3.0, 20.0]), np.array([1.0, 1.6])
    f = matching_cost(np.array([0.9, 1.0, 1.1]), frames, 30.0, t, match="order")
    np.testing.assert_allclose(f, [0.1 + abs(0.9 + 17 / 30 - 1.6), abs(1 + 17 / 30 - 1.6),
                                   0.1 + abs(1.1 + 17 / 30 - 1.6)], atol=1e-12)


def _camera(scene, rate_hz: float, start_s: float, noise: float, seed: int) -> Keypoints2D:
    m = scene.trial.motion
    times = start_s + np.arange(int((m.times_s[-1] - start_s) * rate_hz) + 1) / rate_hz
    cam_motion = Motion(resample_linear(m.positions, m.times_s, times, axis=0), m.names,
                        rate_hz)                     # t0 = 0: the camera's own clock
    kw = {} if noise else {"dropout_fraction": 0.0, "swap_fraction": 0.0}
    kp, _ = detect_keypoints(cam_motion, scene.sensors["camera"], model="body25",
                             rng=np.random.default_rng(seed), noise_frac=noise, **kw)
    return kp


def _roi(scene) -> tuple[float, float]:
    w = scene.sensors["walkway"]
    ends = np.array([w.sensing_offset_m, np.add(w.sensing_offset_m, (w.rows * w.pitch_m, 0))])
    return tuple(scene.sensors["camera"].project(w.to_lab(ends))[:, 0])


@pytest.fixture(scope="module", params=[1, 4])
def lab(request):
    scene = walkway_lab(seed=request.param)
    w = scene.sensors["walkway"]
    fa = FootprintAnalysis(sensing_offset_m=w.sensing_offset_m).fit(scene.sensors["pressure"])
    return request.param, scene, fa


@pytest.mark.parametrize(("rate_hz", "start_s"), [(30.0, 0.137), (60.0, 0.0123)])
def test_twin_exact_keypoints(lab, rate_hz, start_s):
    seed, scene, fa = lab
    kp = _camera(scene, rate_hz, start_s, 0.0, seed)
    # (a) the method itself: walkway moments = the true widest-feet moments (1 kHz)
    fine = _camera(scene, 1000.0, 0.0, 0.0, seed)
    true_widest = widest_feet_frames(feet_distance_px(fine)[0]) / 1000.0
    fus = TemporalFusion().fit(kp, true_widest)
    # sub-frame interpolation of the sharp heel-strike peak: measured 6–12 ms late
    assert abs(fus.offset_s_ - start_s) < (0.015 if rate_hz == 30.0 else 0.010)
    # (b) against the walkway's equal-load moments: the seed's assumption lags
    fus = TemporalFusion().fit(kp, fa.equal_load_s_, roi_x_px=_roi(scene))
    err = fus.offset_s_ - start_s
    assert 0.02 < err < 0.055                             # measured 36–46 ms (module notes)
    fus = TemporalFusion(lead_s=0.04).fit(kp, fa.equal_load_s_, roi_x_px=_roi(scene))
    assert abs(fus.offset_s_ - start_s) < 0.012


def _stance(fa):
    return [(s.side, s.onset_s, s.offset_s) for s in fa.steps_ if not s.on_edge]


@pytest.mark.parametrize(("rate_hz", "start_s"), [(30.0, 0.137), (60.0, 0.0123)])
def test_twin_stance_refinement(lab, rate_hz, start_s):
    """Beyond the paper: the feet's stance removes the widest-feet ≠ equal-load bias."""
    seed, scene, fa = lab
    kp = _camera(scene, rate_hz, start_s, 0.0, seed)
    fus = TemporalFusion().fit(kp, fa.equal_load_s_, roi_x_px=_roi(scene), steps=_stance(fa))
    assert 0.02 < fus.offset_coarse_s_ - start_s < 0.055   # the paper's moments alone
    assert abs(fus.offset_s_ - start_s) < 0.005            # measured −1.6…+1.9 ms (goal 5)
    assert fus.step_shift_ == 0
    # every walkway step wholly on the mat found its camera stance, within 10 ms
    assert len(fus.stance_residual_s_) == len(_stance(fa))
    assert np.max(np.abs(fus.stance_residual_s_)) < 0.01


def test_stance_intervals_bracket_true_contacts(lab):
    seed, scene, _ = lab
    kp = _camera(scene, 60.0, 0.0, 0.0, seed)
    ev = scene.trial.events
    got = stance_intervals(kp)
    assert {s for s, _, _ in got} == {"L", "R"}
    later = [g for g in got if g[1] > 0.5]             # the twin's first step settles
    assert len(later) >= 4                              # 3.5 s of walking, two feet
    for side, a, b in later:
        hs = ev.time_s[(ev.kind == "heel_strike") & (ev.side == side)]
        to = ev.time_s[(ev.kind == "toe_off") & (ev.side == side)]
        # the heel keypoint settles after contact and the toe lifts before toe off
        # (measured +10…+16 ms and −16…−8 ms at 60 fps)
        assert np.min(np.abs(hs - a)) < 0.03 and np.min(np.abs(to - b)) < 0.03
        assert 0.4 < b - a < 0.9                           # a stance at ~1.2 m/s


def test_twin_noisy_keypoints(lab):
    seed, scene, fa = lab
    kp = _camera(scene, 30.0, 0.137, 0.015, seed)
    fus = TemporalFusion(cutoff_hz=3.0, min_prominence_px=60.0).fit(
        kp, fa.equal_load_s_, roi_x_px=_roi(scene))
    assert abs(fus.offset_s_ - 0.137) < 0.03              # measured 12–15 ms
    assert len(fus.pairs_) >= 1


def test_invalid():
    with pytest.raises(InvalidInput):
        TemporalFusion().fit(np.ones(50), [], rate_hz=30.0)
    with pytest.raises(InvalidInput):
        TemporalFusion().fit(np.ones(50), [1.0])                 # no rate
    with pytest.raises(InvalidInput):
        TemporalFusion(match="bogus").fit(_parabolas(60, 30, 0.5, 0.1), [1.0], rate_hz=30.0)
    with pytest.raises(InvalidInput):
        widest_feet_frames(np.ones((3, 3)))


def test_twin_missing_walkway_moment_needs_bracket(lab):
    """One walkway moment lost: periodic gait makes T1 ambiguous by one step; a rough
    bracket (recordings started within ±0.2 s of a guess) resolves it."""
    seed, scene, fa = lab
    start = 0.137
    kp = _camera(scene, 30.0, start, 0.0, seed)
    full = TemporalFusion(lead_s=0.04).fit(kp, fa.equal_load_s_, roi_x_px=_roi(scene))
    guess = full.t1_s_ + 0.15
    fus = TemporalFusion(lead_s=0.04, t1_bounds_s=(guess - 0.2, guess + 0.2)).fit(
        kp, fa.equal_load_s_[1:], roi_x_px=_roi(scene))
    assert len(fus.pairs_) == 1
    assert abs(fus.offset_s_ - start) < 0.015


def test_stance_refinement_abstains_and_validates(lab):
    seed, scene, fa = lab
    kp = _camera(scene, 30.0, 0.137, 0.0, seed)
    coarse = TemporalFusion().fit(kp, fa.equal_load_s_, roi_x_px=_roi(scene))
    # walkway stances no camera stance lasts as long as: the coarse clock stays
    odd = [(side, a, a + 0.1) for side, a, _ in _stance(fa)]
    fus = TemporalFusion().fit(kp, fa.equal_load_s_, roi_x_px=_roi(scene), steps=odd)
    assert fus.offset_s_ == coarse.offset_s_ and len(fus.stance_residual_s_) == 0
    with pytest.raises(InvalidInput, match="steps"):
        TemporalFusion().fit(kp, fa.equal_load_s_, steps=[("left", 1.0, 1.5)])
    with pytest.raises(InvalidInput, match="cutoff"):
        stance_intervals(kp, cutoff_hz=20.0)                 # ≥ Nyquist at 30 fps
    assert stance_intervals(_first_frames(kp, 2)) == []        # too short to tell


def _first_frames(kp, n):
    import dataclasses

    return dataclasses.replace(kp, xy=kp.xy[:, :n],
                               confidence=None if kp.confidence is None
                               else kp.confidence[:, :n])
