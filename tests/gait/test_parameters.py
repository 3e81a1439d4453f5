"""Spatiotemporal parameters and bone lengths against the twin's truth."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data.events import Events
from gaitscope.errors import InvalidInput
from gaitscope.gait.events import ZeniEvents
from gaitscope.gait.parameters import bone_lengths, spatiotemporal, symmetry_index
from gaitscope.sim import simulate_walk, walk
from gaitscope.skeleton import pig_label


@pytest.fixture(scope="module")
def trial():
    return walk(duration_s=6.0)


def test_speed_cadence_stance_against_truth(trial):
    st = spatiotemporal(trial)
    truth_cadence = trial.meta["cadence_steps_min"]
    truth_speed = trial.meta["speed_m_s"]
    assert st.cadence_steps_min == pytest.approx(truth_cadence, rel=0.01)
    assert st.speed_m_s == pytest.approx(truth_speed, rel=0.01)
    for s in "LR":
        p = st.per_side[s]
        assert p["cadence_steps_min"][0] == pytest.approx(truth_cadence, rel=0.01)
        assert p["stride_time_s"][0] == pytest.approx(120.0 / truth_cadence, rel=0.01)
        # the twin: toe off at 60 % of each side's cycle, the sides half a cycle apart
        assert p["stance_pct"][0] == pytest.approx(60.0, abs=2.0)
        assert p["swing_pct"][0] == pytest.approx(40.0, abs=2.0)
        assert p["double_support_pct"][0] == pytest.approx(20.0, abs=2.0)
        assert p["step_length_m"][0] == pytest.approx(p["stride_length_m"][0] / 2, rel=0.01)
        assert 0.05 < p["step_width_m"][0] < 0.2
    # a symmetric walk: every symmetry index near 0 %
    assert abs(st.symmetry_index_pct["stride_time_s"]) < 1e-6
    assert abs(st.symmetry_index_pct["step_length_m"]) < 1.0
    flat = st.as_dict()
    assert flat["stance_pct_L_mean"] == st.per_side["L"]["stance_pct"][0]


def test_with_detected_events_and_diagonal_walk():
    trial = simulate_walk(heading_rad=np.radians(-50.0), duration_s=6.0)
    ev = ZeniEvents().detect(trial).events_
    st = spatiotemporal(trial, events=ev)
    assert st.cadence_steps_min == pytest.approx(trial.meta["cadence_steps_min"], rel=0.01)
    assert st.speed_m_s == pytest.approx(trial.meta["speed_m_s"], rel=0.01)


def test_symmetry_index_formula():
    # Robinson 1987: 100 (R − L) / (0.5 (R + L))
    assert symmetry_index(1.1, 0.9) == pytest.approx(20.0)
    assert symmetry_index(1.0, 1.0) == 0.0


def test_needs_events(trial):
    with pytest.raises(InvalidInput, match="events"):
        spatiotemporal(trial.replace(events=Events.empty()))


def test_bone_lengths_constant_on_twin(trial):
    lengths = bone_lengths(trial.motion)
    assert {"thigh_l", "shank_r", "foot_l", "pelvis_width", "trunk"} <= set(lengths)
    for mean, sd in lengths.values():
        assert sd < 1e-6 and mean > 0
    assert lengths["thigh_l"][0] == pytest.approx(lengths["thigh_r"][0], abs=1e-9)
    # PiG labels (LHEE, LTOE) are mapped: the foot segment is still found
    pig = trial.motion.rename({n: pig_label(n) for n in trial.motion.names})
    assert bone_lengths(pig)["foot_l"][0] == pytest.approx(lengths["foot_l"][0])
    # a segment whose points are absent is left out
    assert "thigh_l" not in bone_lengths(trial.motion.select(["heel_l", "toe_l"]))
