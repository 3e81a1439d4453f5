"""The analysis job end to end: real Vicon trials and the digital twin."""

import numpy as np
import pytest

from gaitscope import io
from gaitscope.pipelines.analyze import analyze_trial, write_analysis
from gaitscope.sim import walk
from tests.conftest import shared_file


@pytest.fixture(scope="module")
def hc002d06():
    static = io.read(shared_file("c3d", "biomechzoo", "HC002D02.c3d"))
    walk_ = io.read(shared_file("c3d", "biomechzoo", "HC002D06.c3d"))
    return walk_, analyze_trial(walk_, static, flat_foot=True)


def test_real_walk_angles_match_vicon_plug_in_gait(hc002d06):
    walk_, result = hc002d06
    assert result.model == "plug-in-gait"
    ours, vicon = result.trial.angles, walk_.angles
    for name in ours.names:
        rmse = np.sqrt(np.nanmean((ours[name] - vicon[name]) ** 2))
        assert rmse < 0.01, name  # measured ≤ 1e-6° on this subject (10 mm markers)


def test_real_walk_events_match_vicon(hc002d06):
    _, result = hc002d06
    ec = result.event_check
    # measured: heel strike 7.8 ms, toe off 4.4 ms median; none missed or false
    assert ec["heel_strike_median_abs_ms"] < 15 and ec["toe_off_median_abs_ms"] < 10
    assert ec["heel_strike_missed"] == ec["toe_off_missed"] == 0
    assert ec["heel_strike_false"] == ec["toe_off_false"] == 0


def test_real_walk_outputs_read_back_as_a_vicon_file(hc002d06, tmp_path):
    _, result = hc002d06
    files = write_analysis(result, tmp_path)
    assert {f.name for f in files} >= {"angles.csv", "angles.mot", "analysis.c3d",
                                       "events.csv", "parameters.json"}
    back = io.read(tmp_path / "analysis.c3d")
    assert "LKneeAngles" in back.meta["labels"] and "RFootProgressAngles" in back.meta["labels"]
    np.testing.assert_allclose(back.angles["knee_flexion_l"],
                               result.trial.angles["knee_flexion_l"], atol=1e-4)
    np.testing.assert_allclose(back.events.time_s, result.trial.events.time_s, atol=1e-6)
    assert back.motion.names == result.trial.motion.names


def test_twin_spatiotemporal_and_events_against_truth():
    truth = walk(duration_s=6.0)
    result = analyze_trial(truth)
    p = result.parameters
    assert p.speed_m_s == pytest.approx(truth.meta["speed_m_s"], rel=0.02)
    assert p.cadence_steps_min == pytest.approx(truth.meta["cadence_steps_min"], rel=0.02)
    ec = result.event_check  # detected vs the twin's true events
    assert ec["heel_strike_median_abs_ms"] < 20 and ec["toe_off_median_abs_ms"] < 20
    assert set(result.cycles) == {"L", "R"} and result.cycles["L"][0].shape[1] == 101


def test_opencap_trc_is_turned_z_up_and_renamed():
    from gaitscope.data import Trial
    from gaitscope.kinematics.frames import z_up
    from gaitscope.skeleton import pose_model_labels_to_canonical

    raw = Trial(io.read(shared_file("opencap", "walk.trc")))   # OpenSim: y up, BODY_25 names
    names = pose_model_labels_to_canonical(raw.motion.names)
    m = z_up(raw.motion.rename(dict(zip(raw.motion.names, names, strict=True))))
    assert "heel_l" in m and "mid_hip" in m
    # pelvis about 1 m above the heels, and the heels on the floor's level
    assert 0.8 < np.nanmean(m["mid_hip"][:, 2] - m["heel_l"][:, 2]) < 1.2
    result = analyze_trial(raw)
    # OpenCap's augmented markers fit its marker set: medial knee and ankle markers and
    # its own hip centres give the Plug-in-Gait model (no subject measurement needed)
    assert result.model == "plug-in-gait (medial knee and ankle markers, the file's hip " \
                           "centres)"
    assert result.marker_set["key"] == "opencap"
    assert 1.2 < result.parameters.speed_m_s < 1.8          # 5.5 m in 3.7 s
    assert 0.05 < result.parameters.per_side["L"]["step_width_m"][0] < 0.2
    # knee flexion against OpenCap's own inverse kinematics of this trial (walk.mot,
    # OpenSim knee angle, flexion positive): measured RMSE 5.9° (R), 3.8° (L)
    ik = io.read(shared_file("opencap", "walk.mot"))
    for s in "lr":
        ours, theirs = result.trial.angles[f"knee_flexion_{s}"], ik[f"knee_angle_{s}"]
        assert np.sqrt(np.nanmean((ours - theirs) ** 2)) < 7.0
        assert np.corrcoef(ours, theirs)[0, 1] > 0.97


def test_gap_filling_is_counted_and_reported(tmp_path):
    """Gaps up to ``fill_gaps_s`` are filled (cubic spline) and counted per point; the
    filled trajectory is within 1 mm of the truth; parameters.json carries the counts."""
    import json

    from gaitscope.data import Motion

    truth = walk(duration_s=4.0)
    pos = np.array(truth.motion.positions)
    k = truth.motion.names.index("ankle_l")
    pos[150:156, k] = np.nan                                  # 6 frames = 60 ms at 100 Hz
    pos[250:290, k] = np.nan                                  # 40 frames: too long
    gapped = truth.replace(motion=Motion(pos, truth.motion.names, truth.motion.rate_hz))
    result = analyze_trial(gapped, fill_gaps_s=0.1)
    assert result.gaps_filled["ankle_l"] == 6
    assert sum(result.gaps_filled.values()) == 6
    filled = result.trial.motion["ankle_l"]
    assert np.abs(filled[150:156] - truth.motion["ankle_l"][150:156]).max() < 1e-3
    assert np.isnan(filled[250:290]).all()
    write_analysis(result, tmp_path)
    doc = json.loads((tmp_path / "parameters.json").read_text())
    assert doc["gaps_filled"]["ankle_l"] == 6
    from gaitscope.report.sections import point_rows
    from gaitscope.results import load_result

    rows = {r["name"]: r for r in point_rows(load_result(tmp_path))}
    assert rows["ankle_l"]["filled"] == 6                    # the report's quality table
    assert analyze_trial(gapped).gaps_filled == {}
