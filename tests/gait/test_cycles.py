"""Gait-cycle segmentation against analytic curves."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data.angles import Angles
from gaitscope.data.events import Events
from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput
from gaitscope.gait.cycles import segment_cycles
from gaitscope.sim import walk

RATE = 100.0
STRIDE_S = 1.1


def _events(first_s: float, n: int, side: str = "L") -> Events:
    t = first_s + STRIDE_S * np.arange(n)
    return Events(t, [side] * n, ["heel_strike"] * n)


def test_sine_cycles_reproduced_exactly():
    # x(t) = sin(2π (t − t_hs) / T): every cycle is sin(2π p), p = 0 … 1, exactly at
    # the samples (heel strikes on sample instants) and within linear-interpolation
    # error between them.
    t = np.arange(0, 6.0, 1 / RATE)
    hs = 0.3
    deg = np.column_stack([np.sin(2 * np.pi * (t - hs) / STRIDE_S), 2 * t])
    angles = Angles(deg, ("a", "b"), RATE)
    cycles, start, end = segment_cycles(angles, _events(hs, 5), "L")
    assert cycles.shape == (4, 101, 2)
    np.testing.assert_allclose(start, hs + STRIDE_S * np.arange(4))
    np.testing.assert_allclose(end - start, STRIDE_S)
    p = np.linspace(0, 1, 101)
    # 1.1 s = 110 samples over 100 intervals: linear interpolation of the sine,
    # error ≤ (2π/110)²/8 = 4.1e-4
    np.testing.assert_allclose(cycles[..., 0], np.broadcast_to(np.sin(2 * np.pi * p), (4, 101)),
                               atol=4.1e-4)
    # a linear signal is reproduced to rounding
    np.testing.assert_allclose(cycles[..., 1], 2 * (start[:, None] + p * STRIDE_S), atol=1e-12)


def test_exact_when_cycle_samples_fall_on_frames():
    # a 1.0 s stride at 100 Hz puts every 1 % on a frame: exact to rounding
    t = np.arange(0, 5.0 + 1e-9, 0.01)
    angles = Angles(np.sin(2 * np.pi * t)[:, None], ("a",), 100.0)
    ev = Events(np.array([1.0, 2.0, 3.0]), ["R"] * 3, ["heel_strike"] * 3)
    cycles, _, _ = segment_cycles(angles, ev, "R")
    np.testing.assert_allclose(cycles[:, :, 0],
                               np.broadcast_to(np.sin(2 * np.pi * np.linspace(0, 1, 101)),
                                               (2, 101)), atol=1e-12)


def test_motion_cycles_and_partial_cycles_dropped():
    trial = walk(duration_s=4.0)
    m: Motion = trial.motion
    cycles, start, end = segment_cycles(m, trial.events, "R", n_points=51)
    hs = trial.events.times(side="R", kind="heel_strike")
    assert cycles.shape == (len(hs) - 1, 51, m.n_points, 3)
    # 100 % of one cycle is 0 % of the next: the same instant, the same positions
    np.testing.assert_allclose(cycles[:-1, -1], cycles[1:, 0], atol=1e-12)
    # 0 % is the heel strike: the positions interpolated at its time
    f = (start[0] - m.t0_s) * m.rate_hz
    i = int(np.floor(f))
    expect = (1 - (f - i)) * m.positions[i] + (f - i) * m.positions[i + 1]
    np.testing.assert_allclose(cycles[0, 0], expect, atol=1e-12)
    # cycles running past the data are left out
    ev = _events(3.5, 3, "L")
    cyc, s, _ = segment_cycles(m, ev, "L")
    assert cyc.shape[0] == 0 and s.shape == (0,)


def test_bad_side_raises():
    with pytest.raises(InvalidInput, match="side"):
        segment_cycles(Angles(np.zeros((10, 1)), ("a",), 100.0), _events(0.0, 2), "X")
