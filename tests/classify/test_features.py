"""Cycle segmentation, cycle stacking and angle histograms against analytic truth."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.classify.features import (
    AngleHistogram,
    angle_histograms,
    gait_cycles,
    split_cycles,
    stack_cycles,
)
from gaitscope.data import Angles, Events
from gaitscope.errors import InvalidInput


def _events(hs_l, hs_r=()):
    t = np.r_[hs_l, hs_r]
    side = ["L"] * len(hs_l) + ["R"] * len(hs_r)
    return Events(t, np.array(side, dtype=object), np.array(["heel_strike"] * len(t), dtype=object))


def test_constant_angle_fills_its_one_bin():
    # 37 bins over [-π, π]: 0 rad lies in bin floor(18.5) = 18; π/2 in floor(27.75) = 27
    X = np.zeros((2, 10, 2))
    X[:, :, 1] = np.pi / 2
    X[1, 7:] = np.nan  # padding rows are not counted
    H = angle_histograms(X, n_bins=37).reshape(2, 2, 37)
    expected = np.zeros((2, 37))
    expected[0, 18] = expected[1, 27] = 1.0
    np.testing.assert_allclose(H[0], expected, atol=1e-15)
    np.testing.assert_allclose(H[1], expected, atol=1e-15)


def test_uniform_angles_give_uniform_histogram():
    # one value at each bin centre: every bin gets exactly 1/37; ends clip into the end bins
    centres = -np.pi + (np.arange(37) + 0.5) * 2 * np.pi / 37
    X = centres[None, :, None]
    np.testing.assert_allclose(angle_histograms(X), np.full((1, 37), 1 / 37), atol=1e-15)
    ends = angle_histograms(np.array([[[-4.0], [4.0]]]))
    assert ends[0, 0] == 0.5 and ends[0, 36] == 0.5


def test_histogram_transformer_checks_width():
    tr = AngleHistogram(n_bins=5).fit(np.zeros((1, 3, 4)))
    assert tr.transform(np.zeros((2, 3, 4))).shape == (2, 20)
    with pytest.raises(InvalidInput, match="expected"):
        tr.transform(np.zeros((2, 3, 5)))


def test_stack_and_split_round_trip_exactly():
    rng = np.random.default_rng(0)
    samples = [[rng.normal(size=(5, 3)), rng.normal(size=(7, 3))], [rng.normal(size=(4, 3))]]
    X = stack_cycles(samples)
    assert X.shape == (2, 5 + 1 + 7 + 1, 3)
    for s, x in zip(samples, X, strict=True):
        back = split_cycles(x)
        assert len(back) == len(s)
        for a, b in zip(s, back, strict=True):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(InvalidInput, match="finite"):
        stack_cycles([[np.full((3, 3), np.nan)]])


def test_cycles_cut_at_heel_strikes_in_radians():
    rate = 100.0
    t = np.arange(400) / rate
    deg = np.column_stack([t * 10.0, -t])  # known ramps
    ang = Angles(deg, ("a", "b"), rate)
    ev = _events([0.5, 1.5, 2.5], [1.0, 2.0, 2.05])  # R: 2.0 → 2.05 too short, dropped
    cycles = gait_cycles(ang, ev)
    assert [len(c) for c in cycles] == [101, 101, 101]  # L 0.5–1.5, R 1.0–2.0, L 1.5–2.5
    np.testing.assert_allclose(cycles[0][:, 0], np.radians(10 * t[50:151]), atol=1e-12)
    np.testing.assert_allclose(cycles[1][0], np.radians(deg[100]), atol=1e-12)


def test_cycle_gaps_are_interpolated_or_dropped():
    rate = 100.0
    t = np.arange(300) / rate
    deg = np.column_stack([t * 10.0, t * 5.0])
    deg[60:65, 0] = np.nan  # 5 % of the first cycle: linearly interpolated
    deg[150:190, 1] = np.nan  # 40 % of the second: dropped (max_missing = 0.2)
    cycles = gait_cycles(Angles(deg, ("a", "b"), rate), _events([0.5, 1.5, 2.5]))
    assert len(cycles) == 1
    np.testing.assert_allclose(cycles[0][:, 0], np.radians(10 * t[50:151]), atol=1e-12)
