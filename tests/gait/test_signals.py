"""The event detectors' low-pass: an uncorrected zero-lag Butterworth over bridged gaps."""

import numpy as np
import pytest
from scipy import signal

from gaitscope.gait._signals import _fill, _lowpass

RATE = 100.0


def test_lowpass_is_minus_6_db_at_the_cutoff_without_winters_correction():
    t = np.arange(2000) / RATE
    y = _lowpass(np.sin(2 * np.pi * 12.0 * t), RATE, 12.0)
    mid = slice(500, 1500)                        # away from the edge transients
    basis = np.stack([np.sin(2 * np.pi * 12.0 * t), np.cos(2 * np.pi * 12.0 * t)], axis=1)
    (a, b), *_ = np.linalg.lstsq(basis[mid], y[mid], rcond=None)
    assert np.hypot(a, b) == pytest.approx(0.5, rel=1e-6)   # |H|² = 1/2 per pass
    assert abs(np.arctan2(b, a)) < 1e-6                       # zero lag


def test_lowpass_equals_scipy_filtfilt_over_the_bridged_gaps():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(200, 4, 3)).cumsum(axis=0)
    x[0, 0] = x[60:75, 1] = x[150:, 2, 1] = np.nan
    sos = signal.butter(2, 7.0 / (0.5 * RATE), output="sos")
    expected = signal.sosfiltfilt(sos, _fill(x), axis=0)
    y = _lowpass(x, RATE, 7.0)
    assert y.shape == x.shape
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("frames", "cutoff_hz"), [(200, None), (200, 50.0), (15, 6.0)])
def test_lowpass_leaves_short_or_unfilterable_signals_only_bridged(frames, cutoff_hz):
    x = np.random.default_rng(2).normal(size=(frames, 3))
    x[5:8, 1] = np.nan
    y = _lowpass(x, RATE, cutoff_hz)
    np.testing.assert_array_equal(y, _fill(x))
    np.testing.assert_allclose(y[5:8, 1], np.linspace(x[4, 1], x[8, 1], 5)[1:4], atol=1e-12)
