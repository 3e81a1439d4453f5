"""Filters: Butterworth against its analytic response, spline gap filling against
polynomials, Kalman/RTS against the exact Gaussian posterior, the model's own χ²
statistics and the digital twin's true trajectories."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from gaitscope import Angles, Motion
from gaitscope.errors import InvalidInput
from gaitscope.filters import (
    KalmanSmoother,
    butterworth,
    corrected_cutoff_hz,
    fill_gaps,
    lowpass,
    mask_groups,
    true_runs,
)
from gaitscope.sim import walk

RATE = 100.0


def _sine_response(f_hz, *, cutoff_hz=6.0, order=4, seconds=20.0):
    """Amplitude gain and phase shift (rad) of butterworth() on a sine, in steady state."""
    t = np.arange(int(seconds * RATE)) / RATE
    y = butterworth(np.sin(2 * np.pi * f_hz * t), rate_hz=RATE, cutoff_hz=cutoff_hz,
                    order=order)
    mid = slice(len(t) // 4, 3 * len(t) // 4)  # away from the edge transients
    basis = np.stack([np.sin(2 * np.pi * f_hz * t), np.cos(2 * np.pi * f_hz * t)], axis=1)
    (a, b), *_ = np.linalg.lstsq(basis[mid], y[mid], rcond=None)
    return np.hypot(a, b), np.arctan2(b, a)


# -- Butterworth --------------------------------------------------------------------------
def test_butterworth_passband_is_flat_with_zero_phase():
    gain, phase = _sine_response(1.0)
    assert abs(gain - 1) < 0.01       # < 1 % amplitude error (analytic: 3e-4)
    assert abs(phase) < 1e-6          # zero lag (forward-backward)


def test_butterworth_stopband_is_attenuated_by_more_than_40_db():
    gain, _ = _sine_response(30.0)
    assert 20 * np.log10(gain) < -40


@pytest.mark.parametrize(("cutoff_hz", "order"), [(6.0, 4), (10.0, 2), (4.0, 8)])
def test_butterworth_minus_3db_point_is_at_the_cutoff(cutoff_hz, order):
    gain, _ = _sine_response(cutoff_hz, cutoff_hz=cutoff_hz, order=order)
    assert gain == pytest.approx(1 / np.sqrt(2), rel=1e-6)  # measured: exact to 1e-15
    # Winter's factor: 0.802 for a 2nd-order design run twice (analog limit)
    ratio = 6.0 / corrected_cutoff_hz(6.0, 1e6, 2)
    assert ratio == pytest.approx(0.802, abs=5e-4)


def test_butterworth_filters_each_finite_run_and_never_spreads_nan():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, 2))
    x[100:120, 0] = np.nan        # column 0: runs 0:100, 120:295 (+ 5-sample run)
    x[295, 0] = np.nan
    x[:, 1] = np.nan
    x[50:56, 1] = 1.0 + np.arange(6)  # a run shorter than the padding: left as it is
    y = butterworth(x, rate_hz=RATE)
    np.testing.assert_array_equal(np.isnan(y), np.isnan(x))
    np.testing.assert_allclose(y[:100, 0], butterworth(x[:100, 0], rate_hz=RATE), atol=1e-12)
    np.testing.assert_allclose(y[120:295, 0], butterworth(x[120:295, 0], rate_hz=RATE),
                               atol=1e-12)
    np.testing.assert_array_equal(y[296:, 0], x[296:, 0])
    np.testing.assert_array_equal(y[50:56, 1], x[50:56, 1])


def test_butterworth_keeps_containers_and_checks_parameters():
    t = np.arange(200) / RATE
    pos = np.stack([np.sin(2 * np.pi * t)] * 6, axis=1).reshape(200, 2, 3)
    m = Motion(pos, ("a", "b"), rate_hz=RATE)
    out = butterworth(m)
    assert isinstance(out, Motion) and out.names == m.names
    np.testing.assert_allclose(out.positions, butterworth(pos, rate_hz=RATE), atol=1e-12)
    ang = butterworth(Angles(pos[:, 0], ("x", "y", "z"), RATE), cutoff_hz=10.0)
    assert isinstance(ang, Angles)
    # axis moves the time axis of an array
    np.testing.assert_allclose(butterworth(pos.T, rate_hz=RATE, axis=-1).T, out.positions,
                               atol=1e-12)
    for kwargs, field in [({"order": 3}, "order"), ({"cutoff_hz": 50.0}, "cutoff_hz"),
                          ({"rate_hz": 50.0}, "rate_hz")]:
        with pytest.raises(InvalidInput) as err:
            butterworth(m, **kwargs)
        assert err.value.field == field
    with pytest.raises(InvalidInput, match="rate_hz"):
        butterworth(pos)


# -- lowpass ------------------------------------------------------------------------------
def _lowpass_gain(f_hz, *, cutoff_hz, order):
    t = np.arange(2000) / RATE
    y = lowpass(np.sin(2 * np.pi * f_hz * t), RATE, cutoff_hz, order=order)
    mid = slice(500, 1500)  # away from the edge transients
    basis = np.stack([np.sin(2 * np.pi * f_hz * t), np.cos(2 * np.pi * f_hz * t)], axis=1)
    (a, b), *_ = np.linalg.lstsq(basis[mid], y[mid], rcond=None)
    return np.hypot(a, b), np.arctan2(b, a)


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("f_hz", [2.0, 6.0, 10.0, 20.0])
def test_lowpass_gain_is_the_squared_butterworth_response(f_hz, order):
    gain, phase = _lowpass_gain(f_hz, cutoff_hz=6.0, order=order)
    # digital Butterworth |H|² = 1 / (1 + (tan(πf/fs) / tan(πfc/fs))^(2n)), once per pass
    ratio = np.tan(np.pi * f_hz / RATE) / np.tan(np.pi * 6.0 / RATE)
    assert gain == pytest.approx(1 / (1 + ratio ** (2 * order)), rel=1e-9)  # measured 1e-14
    assert abs(phase) < 1e-9                                             # zero lag


def test_lowpass_is_minus_6_db_at_its_cutoff_and_is_butterworths_core():
    gain, _ = _lowpass_gain(6.0, cutoff_hz=6.0, order=2)
    assert gain == pytest.approx(0.5, rel=1e-12)
    x = np.random.default_rng(4).normal(size=(300, 3))
    design = corrected_cutoff_hz(6.0, RATE, 2)
    np.testing.assert_array_equal(butterworth(x, rate_hz=RATE, cutoff_hz=6.0, order=4),
                                  lowpass(x, RATE, design, order=2))


def test_lowpass_filters_finite_runs_on_any_axis_and_takes_a_padding():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(3, 250))
    x[1, 100:110] = np.nan           # row 1: runs 0:100 and 110:250
    x[2, :] = np.nan
    x[2, 20:29] = 1.0                # 9 samples: not longer than the padding, kept
    y = lowpass(x, RATE, 8.0, axis=1)
    sos = butter(2, 8.0, fs=RATE, output="sos")
    np.testing.assert_allclose(y[0], sosfiltfilt(sos, x[0]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(y[1, :100], sosfiltfilt(sos, x[1, :100]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(y[1, 110:], sosfiltfilt(sos, x[1, 110:]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.isnan(y), np.isnan(x))
    np.testing.assert_array_equal(y[2, 20:29], x[2, 20:29])
    padded = lowpass(x[0], RATE, 8.0, padlen=200)
    np.testing.assert_allclose(padded, sosfiltfilt(sos, x[0], padlen=200), rtol=0, atol=1e-12)
    assert np.abs(padded - y[0]).max() > 1e-6     # the padding changes the ends
    for kwargs, field in [({"cutoff_hz": 50.0}, "cutoff_hz"), ({"order": 0}, "order"),
                          ({"order": 1.5}, "order"), ({"padlen": -1}, "padlen"),
                          ({"rate_hz": 0.0}, "rate_hz")]:
        args = {"rate_hz": RATE, "cutoff_hz": 8.0} | kwargs
        with pytest.raises(InvalidInput) as err:
            lowpass(x[0], args.pop("rate_hz"), args.pop("cutoff_hz"), **args)
        assert err.value.field == field


# -- runs and column groups ------------------------------------------------------------------
def test_true_runs_of_a_hand_made_mask():
    mask = np.array([1, 1, 0, 0, 1, 0, 1, 1, 1], dtype=bool)
    starts, ends = true_runs(mask)
    assert starts.tolist() == [0, 4, 6] and ends.tolist() == [2, 5, 9]
    starts, ends = true_runs(~mask)
    assert starts.tolist() == [2, 5] and ends.tolist() == [4, 6]
    assert [a.tolist() for a in true_runs(np.ones(4, bool))] == [[0], [4]]
    assert [a.tolist() for a in true_runs(np.zeros(4, bool))] == [[], []]
    assert [a.tolist() for a in true_runs(np.zeros(0, bool))] == [[], []]
    with pytest.raises(InvalidInput) as err:
        true_runs(np.ones((2, 2), bool))
    assert err.value.field == "mask"


def test_mask_groups_groups_columns_by_pattern():
    finite = np.array([[1, 0, 1, 1], [1, 0, 1, 0], [0, 0, 0, 1]], dtype=bool)
    groups = [(cols.tolist(), mask.tolist()) for cols, mask in mask_groups(finite)]
    assert groups == [([1], [False, False, False]), ([3], [True, False, True]),
                      ([0, 2], [True, True, False])]
    assert list(mask_groups(np.zeros((0, 3), bool))) == []


# -- gap filling --------------------------------------------------------------------------
def test_fill_gaps_reproduces_a_cubic_exactly_and_leaves_long_and_edge_gaps():
    t = np.arange(200) / RATE
    cubic = 0.3 - 1.2 * t + 2.5 * t**2 - 0.7 * t**3
    y = np.stack([cubic, -cubic], axis=1)
    y[[0, 1], :] = np.nan          # edge gap
    y[40:48, :] = np.nan           # 8 frames = 0.08 s: filled
    y[100:130, :] = np.nan         # 0.3 s: stays
    y[-3:, :] = np.nan             # edge gap
    res = fill_gaps(y, rate_hz=RATE, max_gap_s=0.1)
    assert np.abs(res.data[40:48, 0] - cubic[40:48]).max() < 1e-9
    assert np.abs(res.data[40:48, 1] + cubic[40:48]).max() < 1e-9
    expected = np.zeros_like(res.filled)
    expected[40:48] = True
    np.testing.assert_array_equal(res.filled, expected)
    assert res.n_filled == 16
    assert np.isnan(res.data[100:130]).all() and np.isnan(res.data[:2]).all()
    assert np.isnan(res.data[-3:]).all()


def test_fill_gaps_on_motion_with_different_gaps_per_point():
    t = np.arange(60) / RATE
    pos = np.zeros((60, 2, 3))
    pos[:, 0, 0] = 1 + t               # linear: every method is exact
    pos[:, 1, 2] = t**2
    pos[10:14, 0] = np.nan             # 4 frames
    pos[30:42, 1] = np.nan             # 12 frames: above max_gap_s=0.1 at 100 Hz
    m = Motion(pos, ("a", "b"), rate_hz=RATE)
    for method in ("cubic", "pchip", "linear"):
        res = fill_gaps(m, method=method)
        assert isinstance(res.data, Motion) and res.filled.shape == (60, 2, 3)
        np.testing.assert_allclose(res.data.positions[10:14, 0, 0], 1 + t[10:14], atol=1e-12)
        assert res.filled[10:14, 0].all() and not res.filled[:, 1].any()
        assert np.isnan(res.data.positions[30:42, 1]).all()
    with pytest.raises(InvalidInput) as err:
        fill_gaps(m, method="akima")
    assert err.value.field == "method"


# -- Kalman + RTS -------------------------------------------------------------------------
def _cv_process(rng, n, points, rate, q, v_sd=1.0):
    """Trajectories drawn from the filter's own model (white-noise acceleration)."""
    dt = 1.0 / rate
    L = np.linalg.cholesky(q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]))
    F = np.array([[1.0, dt], [0.0, 1.0]])
    x = np.zeros((n, points, 3, 2))
    x[0, ..., 1] = rng.normal(0, v_sd, (points, 3))
    w = rng.standard_normal((n, points, 3, 2)) @ L.T
    for k in range(1, n):
        x[k] = x[k - 1] @ F.T + w[k]
    return x


@pytest.mark.parametrize(("rate_hz", "rmse_ratio", "gap_m", "nis_rel"), [
    (100.0, 0.5, 0.05, 0.2),   # measured: RMSE 0.36 cm, gap 1.2 cm, NIS 3.15
    (30.0, 0.75, 0.07, None),  # seed 001's RGB-D rate: RMSE 0.60 cm, gap 3.5 cm, NIS 4.1
])
def test_kalman_smoother_on_the_twin_ankle_with_dropouts_and_a_gap(rate_hz, rmse_ratio, gap_m,
                                                                   nis_rel):
    trial = walk(rate_hz=rate_hz)
    truth = trial.motion.positions
    ankle = trial.motion.index("ankle_r")
    rng = np.random.default_rng(7)
    noise_m = 0.01
    z = truth + rng.normal(0, noise_m, truth.shape)
    z[rng.random(truth.shape[:2]) < 0.2] = np.nan             # 20 % random dropouts
    gap = slice(int(1.2 * rate_hz), int(1.5 * rate_hz))       # one 0.3 s gap (early stance)
    z[gap] = np.nan
    ks = KalmanSmoother(process_noise=2.0, measurement_noise_m=noise_m).smooth(
        replace(trial.motion, positions=z))
    err = ks.smoothed_.positions[:, ankle] - truth[:, ankle]
    first = np.flatnonzero(np.isfinite(z[:, ankle, 0]))[0]
    assert np.isfinite(err[first:]).all()                      # predicted through every gap
    outside = np.arange(len(truth)) >= first
    outside[gap] = False
    assert np.sqrt(np.mean(err[outside] ** 2)) < rmse_ratio * noise_m   # per-axis RMSE
    assert np.linalg.norm(err[gap], axis=1).max() < gap_m
    if nis_rel is not None:
        assert np.nanmean(ks.nis_[:, ankle]) == pytest.approx(3.0, rel=nis_rel)


def test_kalman_statistics_match_the_model_on_its_own_process():
    rng = np.random.default_rng(0)
    rate, q, sd = 30.0, 20.0, 0.01
    x = _cv_process(rng, 300, 40, rate, q)
    z = x[..., 0] + rng.normal(0, sd, x.shape[:3])
    z[rng.random(z.shape[:2]) < 0.2] = np.nan
    m = Motion(z, [f"p{i}" for i in range(40)], rate)
    ks = KalmanSmoother(q, sd).smooth(m)
    assert np.nanmean(ks.nis_) == pytest.approx(3.0, rel=0.05)   # χ²(3); measured 2.97
    var = np.diagonal(ks.smoothed_cov_, axis1=-2, axis2=-1)
    assert np.nanmean((ks.smoothed_.positions - x[..., 0]) ** 2 / var) == pytest.approx(
        1.0, rel=0.05)


def test_rts_equals_the_exact_gaussian_posterior():
    rng = np.random.default_rng(3)
    rate, q, sd, n = 20.0, 3.0, 0.02, 25
    x = _cv_process(rng, n, 1, rate, q)[:, 0, 0]
    z = x[:, 0] + rng.normal(0, sd, n)
    z[[0, 4, 9, 10, 11]] = np.nan
    ks = KalmanSmoother(q, sd, max_predict_s=None).smooth(
        Motion(np.repeat(z[:, None, None], 3, axis=2), ("a",), rate))
    # information form of p(states | z) from the first measurement (frame 1) on, with
    # the filter's prior: flat position, velocity N(0, 1e6)
    dt = 1 / rate
    F = np.array([[1.0, dt], [0.0, 1.0]])
    Qi = np.linalg.inv(q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]))
    m = n - 1
    J = np.zeros((2 * m, 2 * m))
    h = np.zeros(2 * m)
    J[1, 1] = 1e-6
    for j, k in enumerate(range(1, n)):
        if np.isfinite(z[k]):
            J[2 * j, 2 * j] += 1 / sd**2
            h[2 * j] += z[k] / sd**2
        if j:
            A = np.zeros((2, 2 * m))
            A[:, 2 * j:2 * j + 2] = np.eye(2)
            A[:, 2 * j - 2:2 * j] -= F
            J += A.T @ Qi @ A
    mean, cov = np.linalg.solve(J, h), np.linalg.inv(J)
    np.testing.assert_allclose(ks.smoothed_.positions[1:, 0, 0], mean[0::2], atol=1e-10)
    np.testing.assert_allclose(ks.smoothed_velocity_[1:, 0, 0], mean[1::2], atol=1e-8)
    np.testing.assert_allclose(ks.smoothed_cov_[1:, 0, 0, 0], np.diag(cov)[0::2], rtol=1e-8)
    assert np.isnan(ks.smoothed_.positions[0]).all()        # before the first detection


def test_constant_velocity_is_reproduced_exactly_without_process_noise():
    t = np.arange(90) / 30.0
    pos = np.stack([0.2 + 1.3 * t, -0.4 * t, np.full_like(t, 0.9)], axis=1)[:, None]
    z = pos.copy()
    z[[5, 6, 7, 40, 41]] = np.nan
    ks = KalmanSmoother(process_noise=0.0, measurement_noise_m=0.02).smooth(
        Motion(z, ("a",), 30.0))
    assert np.abs(ks.smoothed_.positions - pos).max() < 1e-9
    assert np.abs(ks.filtered_.positions[2:] - pos[2:]).max() < 1e-6
    np.testing.assert_allclose(ks.smoothed_velocity_[:, 0], [[1.3, -0.4, 0.0]] * 90, atol=1e-9)


def test_online_updates_match_the_batch_filter_and_respect_the_horizon():
    rng = np.random.default_rng(1)
    rate = 50.0
    z = _cv_process(rng, 120, 3, rate, 5.0)[..., 0] + rng.normal(0, 0.01, (120, 3, 3))
    z[:10, 0] = np.nan             # point 0 first seen at frame 10
    z[60:, 1] = np.nan             # point 1 lost for 1.2 s at the end
    conf = rng.uniform(0.5, 1.0, (120, 3))
    conf[30:33, 2] = 0.0           # confidence 0 = lost
    ks = KalmanSmoother(5.0, 0.01, max_predict_s=0.5)
    batch = ks.smooth(Motion(z, ("a", "b", "c"), rate), confidence=conf).filtered_.positions
    batch_nis = ks.nis_.copy()
    ks.reset(n_points=3, rate_hz=rate)
    online, online_nis = [], []
    for k in range(120):
        online.append(ks.update(z[k], conf[k]))
        online_nis.append(ks.last_nis_)
    np.testing.assert_allclose(np.stack(online), batch, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(np.stack(online_nis), batch_nis, atol=1e-12, equal_nan=True)
    assert np.isnan(batch[:10, 0]).all() and np.isfinite(batch[10:, 0]).all()
    horizon = 60 + int(0.5 * rate)  # frames 60 … 84 predicted, later ones NaN
    assert np.isfinite(batch[:horizon, 1]).all() and np.isnan(batch[horizon:, 1]).all()
    zero = z.copy()
    zero[30:33, 2] = np.nan
    ref = KalmanSmoother(5.0, 0.01).smooth(Motion(zero, ("a", "b", "c"), rate),
                                           confidence=np.where(conf > 0, conf, 1.0))
    np.testing.assert_allclose(batch, ref.filtered_.positions, atol=1e-12, equal_nan=True)


def test_kalman_rejects_bad_parameters_naming_the_field():
    m = Motion(np.zeros((5, 2, 3)), ("a", "b"), 30.0)
    for kwargs, field in [({"process_noise": -1.0}, "process_noise"),
                          ({"measurement_noise_m": [0.01, 0.0]}, "measurement_noise_m"),
                          ({"measurement_noise_m": np.ones((3, 3))}, "measurement_noise_m"),
                          ({"max_predict_s": 0.0}, "max_predict_s")]:
        with pytest.raises(InvalidInput) as err:
            KalmanSmoother(**kwargs).smooth(m)
        assert err.value.field == field
    with pytest.raises(InvalidInput) as err:
        KalmanSmoother().smooth(m, confidence=np.full((5, 2), 2.0))
    assert err.value.field == "confidence"
    with pytest.raises(InvalidInput) as err:
        KalmanSmoother().update(np.zeros((2, 3)))
    assert err.value.field == "update"
