"""The gait check: walking or not, which strides and steps count, treadmill walks."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data import Events, Motion
from gaitscope.gait.parameters import spatiotemporal
from gaitscope.gait.strides import check_gait
from gaitscope.sim import walk
from gaitscope.sim.activities import balance_trial, on_treadmill


@pytest.fixture(scope="module")
def trial():
    return walk(duration_s=6.0)


def _with(events: Events, time_s: float, side: str, kind: str) -> Events:
    return Events(np.append(events.time_s, time_s), np.append(events.side, side),
                  np.append(events.kind, kind))


def test_every_stride_of_a_clean_walk_is_accepted(trial):
    g = check_gait(trial.motion, trial.events)
    assert g.mode == "overground" and g.reason is None
    for s in "LR":
        n_hs = len(trial.events.times(side=s, kind="heel_strike"))
        assert len(g.accepted_strides(s)) == n_hs - 1
    # the twin's walk starts and ends mid-cycle: both double supports are seen in every
    # stride but those cut by the recording's ends
    assert len(g.accepted_strides(phases=True)) >= len(g.accepted_strides()) - 2
    # overground the pelvis covers a step while the swinging foot covers a stride
    assert g.pelvis_travel_ratio == pytest.approx(0.5, abs=0.05)


def test_a_false_heel_strike_is_rejected_and_changes_nothing(trial):
    clean = spatiotemporal(trial, events=trial.events)
    l_hs = trial.events.times(side="L", kind="heel_strike")
    noisy = _with(trial.events, l_hs[1] + 0.05, "R", "heel_strike")    # both feet at once
    g = check_gait(trial.motion, noisy)
    assert any(not x.valid for x in g.strides if x.side == "R")
    st = spatiotemporal(trial, events=noisy, gait=g)
    for key in ("stride_time_s_L_mean", "stride_length_m_L_mean", "stance_pct_L_mean",
                "speed_m_s", "cadence_steps_min"):
        assert st.as_dict()[key] == pytest.approx(clean.as_dict()[key], rel=0.02), key
    assert not st.withheld


def test_a_heel_out_of_view_bounds_no_stride(trial):
    m = trial.motion
    hs = trial.events.times(side="R", kind="heel_strike")[1]
    pos = np.array(m.positions)
    f = int(round((hs - m.t0_s) * m.rate_hz))
    pos[f - 10:f + 10, m.names.index("heel_r")] = np.nan     # a marker gap at the strike
    g = check_gait(Motion(pos, m.names, m.rate_hz, t0_s=m.t0_s), trial.events)
    touching = [x for x in g.strides if x.side == "R" and np.isclose([x.start_s, x.end_s],
                                                                      hs).any()]
    assert len(touching) == 2 and all("not seen" in x.reason for x in touching)
    assert len(g.unseen) == 1


def test_standing_and_balancing_is_no_gait():
    t = balance_trial(rng=np.random.default_rng(3))
    g = check_gait(t.motion, t.events)
    assert g.mode == "none" and not g.walking and g.reason
    st = spatiotemporal(t, events=t.events, gait=g)
    assert np.isnan(list(st.as_dict().values())).all()


def test_jittery_events_while_standing_are_no_gait():
    """What a noisy detector gives on a person standing (cadence 3000 steps/min): heel
    strikes and toe offs 20 ms apart.  No step is walking."""
    t = balance_trial(rng=np.random.default_rng(4))
    times = np.arange(1.0, 6.0, 0.02)
    side = np.where(np.arange(len(times)) % 2, "L", "R")
    kind = np.where(np.arange(len(times)) % 4 < 2, "heel_strike", "toe_off")
    g = check_gait(t.motion, Events(times, side, kind))
    assert g.mode == "none"
    assert "no step of walking" in g.reason


def test_treadmill_walk_is_measured_on_the_belt(trial):
    tread = on_treadmill(trial)
    g = check_gait(tread.motion, tread.events)
    assert g.mode == "treadmill" and g.pelvis_travel_ratio < 0.1
    st = spatiotemporal(tread, events=tread.events, gait=g)
    over = spatiotemporal(trial, events=trial.events)
    # the belt's speed is measured from the standing foot: the truth within 1 %
    assert st.belt_speed_m_s == pytest.approx(tread.meta["belt_speed_m_s"], rel=0.01)
    assert st.speed_m_s == pytest.approx(tread.meta["belt_speed_m_s"], rel=0.01)
    for key in ("stride_length_m_L_mean", "step_length_m_R_mean", "stride_time_s_R_mean",
                "stance_pct_L_mean", "double_support_pct_R_mean", "cadence_steps_min"):
        assert st.as_dict()[key] == pytest.approx(over.as_dict()[key], rel=0.01), key
    # a belt speed given is used as it is
    given = spatiotemporal(tread, events=tread.events, gait=g, treadmill_speed_m_s=1.0)
    assert given.speed_m_s == 1.0
    assert any("not the belt's" in n for n in given.notes)
