"""The kinematic walker: its ground truth agrees with its own trajectories."""

import numpy as np
import pytest

from gaitscope.sim import walk
from gaitscope.sim.walker import CYCLE_COEFFICIENTS, cycle_curve


@pytest.fixture(scope="module")
def trial():
    return walk(height_m=1.75, cadence_steps_min=110, duration_s=4.0, rate_hz=200)


def test_segment_lengths_are_constant_and_match_winter(trial):
    m = trial.motion
    for s in "lr":
        thigh = np.linalg.norm(m[f"knee_{s}"] - m[f"hip_{s}"], axis=1)
        shank = np.linalg.norm(m[f"ankle_{s}"] - m[f"knee_{s}"], axis=1)
        np.testing.assert_allclose(thigh, 0.245 * 1.75, atol=1e-12)
        np.testing.assert_allclose(shank, 0.246 * 1.75, atol=1e-12)
        assert trial.subject.bone_lengths_m[f"thigh_{s}"] == pytest.approx(0.245 * 1.75)


def test_knee_angle_from_positions_equals_generating_curve(trial):
    m = trial.motion
    thigh = m["knee_r"] - m["hip_r"]
    shank = m["ankle_r"] - m["knee_r"]
    cos = np.sum(thigh * shank, 1) / np.linalg.norm(thigh, axis=1) / np.linalg.norm(shank, axis=1)
    knee = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    np.testing.assert_allclose(knee, np.abs(trial.angles["knee_flexion_r"]), atol=1e-6)


def test_feet_stay_above_floor_and_do_not_slide_in_stance(trial):
    m = trial.motion
    for s in "lr":
        for p in ("heel", "toe"):
            xyz = m[f"{p}_{s}"]
            assert xyz[:, 2].min() > -1e-9
            contact = np.flatnonzero(np.diff(np.r_[0, (xyz[:, 2] < 0.002).astype(int), 0]))
            for a, b in contact.reshape(-1, 2):
                assert np.ptp(xyz[a:b, 0]) < 0.01  # ≤ 1 cm of slide per contact


def test_events_alternate_and_give_the_cadence(trial):
    ev = trial.events
    hs = ev.select(kind="heel_strike")
    assert list(hs.side[:4]) == ["R", "L", "R", "L"]
    step_s = np.diff(hs.time_s)
    np.testing.assert_allclose(60 / step_s, 110, rtol=1e-3)
    # a toe off follows every heel strike of the other foot before the next heel strike
    assert len(ev.select(kind="toe_off")) >= len(hs) - 1


def test_speed_is_stride_length_times_stride_rate(trial):
    hs = trial.events.times(side="R", kind="heel_strike")
    m = trial.motion
    heel_x = np.array([m["heel_r"][m.frame_at(t), 0] for t in hs])
    stride_m = np.diff(heel_x).mean()
    assert trial.meta["speed_m_s"] == pytest.approx(stride_m * 110 / 120, rel=0.02)
    assert 1.1 < trial.meta["speed_m_s"] < 1.5  # normal adult free speed range


def test_fourier_curves_reproduce_published_peaks():
    ph = np.linspace(0, 1, 1001)
    # Schwartz et al. 2008 free speed: peak knee flexion ~60° in swing near 72 % of cycle
    knee = cycle_curve("knee_flexion", ph)
    assert 55 < knee.max() < 65 and 0.65 < ph[knee.argmax()] < 0.78
    assert len(CYCLE_COEFFICIENTS["hip_flexion"]) == 17
