"""Vicon exports as labs send them, built from BTK's files: a static whose PROCESSING
values are zero, a sacrum label never reconstructed, the file's own events; and the
twin cohort's walkers read in their own heading."""

from __future__ import annotations

import json

import ezc3d
import numpy as np
import pytest
from typer.testing import CliRunner

from gaitscope import io
from gaitscope.cli.app import app, main
from gaitscope.errors import InvalidInput
from gaitscope.pipelines.analyze import analyze_trial, measurements_from
from gaitscope.report.sections import model_facts
from gaitscope.results import load_result
from gaitscope.sim.cohort import cohort
from gaitscope.sim.subject_walk import static_trial
from tests.conftest import shared_file

runner = CliRunner()
BTK_STATIC = ("c3d", "btk", "PiG_Calibration-FlatFoot-Hole.c3d")
BTK_WALK = ("c3d", "btk", "PiG_Motion-FlatFoot-Hole.c3d")
PIG = dict(flat_foot=True, marker_diameter_m=0.016)         # as bench/pig_vs_vicon.py


def _zeroed(src, out):
    """``src`` rewritten with every PROCESSING number zero (as some exports leave a
    static's), by ezc3d."""
    c = ezc3d.c3d(str(src))
    proc = c["parameters"]["PROCESSING"]
    for key, p in proc.items():
        if not key.startswith("__") and isinstance(p["value"], np.ndarray) \
                and p["value"].dtype.kind == "f":
            p["value"] = np.zeros_like(p["value"])
    c.write(str(out))
    return out


@pytest.fixture(scope="module")
def btk(tmp_path_factory):
    folder = tmp_path_factory.mktemp("btk")
    walk, static = shared_file(*BTK_WALK), shared_file(*BTK_STATIC)
    return {"walk": walk, "static": static,
            "zero_static": _zeroed(static, folder / "static_zero.c3d"),
            "zero_walk": _zeroed(walk, folder / "walk_zero.c3d")}


def _rmse_to_vicon(result, walk) -> float:
    """Worst RMSE (deg) of the computed angles against Vicon's stored ones."""
    a, v = result.trial.angles, walk.angles
    return max(float(np.sqrt(np.nanmean((a[n] - v[n]) ** 2))) for n in a.names)


def test_a_static_with_zero_processing_takes_the_walks_measurements(btk):
    walk = io.read_trial(btk["walk"])
    zero = io.read_trial(btk["zero_static"])
    assert dict(zero.subject.parameters) == {}                 # zero is no measurement
    result = analyze_trial(walk, zero, **PIG)
    reference = analyze_trial(walk, io.read_trial(btk["static"]), **PIG)
    np.testing.assert_allclose(result.trial.angles.deg, reference.trial.angles.deg,
                               atol=1e-9)
    assert _rmse_to_vicon(result, walk) < 0.001              # Vicon's own PiG angles
    m = result.measurements
    assert m["leg_length_l_m"]["source"] == "walk"
    assert m["leg_length_l_m"]["value_m"] == pytest.approx(0.940)
    assert m["leg_length_l_m"]["file"].endswith("PiG_Motion-FlatFoot-Hole.c3d")
    assert m["marker_diameter_m"]["source"] == "given"
    assert m["asis_trochanter_l_m"]["source"] == "walk"      # BTK stores it (72.5 mm)


def test_with_no_measurement_anywhere_the_error_names_it_then_measure_runs(btk):
    walk, zero = io.read_trial(btk["zero_walk"]), io.read_trial(btk["zero_static"])
    with pytest.raises(InvalidInput) as e:
        analyze_trial(walk, zero, **PIG)
    assert e.value.field == "leg_length_l_m"
    assert "static_zero.c3d" in str(e.value.source) and "leg_length_l=" in str(e.value)
    given = measurements_from(["leg_length_l=940", "leg_length_r=940", "knee_width_l=110",
                               "knee_width_r=120", "ankle_width_l=70", "ankle_width_r=70",
                               "asis_trochanter_l=72.512", "asis_trochanter_r=72.512",
                               "inter_asis=227.043"])
    result = analyze_trial(walk, zero, measurements=given, **PIG)
    assert _rmse_to_vicon(result, io.read_trial(btk["walk"])) < 0.001
    assert {v["source"] for v in result.measurements.values()} == {"given"}


def _with_sacrum(trial, sacrum: np.ndarray):
    m = trial.motion
    return trial.replace(motion=m.with_points(sacrum[:, None], ["SACR"]))


def test_an_empty_sacrum_falls_back_to_the_psis_as_plug_in_gait(btk, tmp_path):
    walk = io.read_trial(btk["walk"])
    assert "SACR" not in walk.motion.names                   # BTK's walk has the PSIs
    empty = tmp_path / "empty_sacr.c3d"
    io.write(empty, _with_sacrum(walk, np.full((walk.motion.n_frames, 3), np.nan)))
    back = io.read_trial(empty)
    assert "SACR" in back.motion.names and np.isnan(back.motion["SACR"]).all()
    result = analyze_trial(back, io.read_trial(btk["static"]), **PIG)
    assert _rmse_to_vicon(result, walk) < 0.001


def test_the_sacrum_falls_back_frame_by_frame(btk):
    walk = io.read_trial(btk["walk"])
    m = walk.motion
    psi = (m["LPSI"] + m["RPSI"]) / 2
    sacr = psi + [0.0, 0.0, 0.03]                             # 3 cm above the PSIs
    half = m.n_frames // 2
    sacr[half:] = np.nan
    result = analyze_trial(_with_sacrum(walk, sacr), io.read_trial(btk["static"]), **PIG)
    ours, vicon = result.trial.angles["pelvis_tilt_l"], walk.angles["pelvis_tilt_l"]
    np.testing.assert_allclose(ours[half:], vicon[half:], atol=1e-3)   # the PSIs there
    # where SACR is seen, the pelvis tilts forward by about atan(3 cm / ~16 cm) ≈ 10°
    seen = np.isfinite(ours[:half]) & np.isfinite(vicon[:half])
    assert 5.0 < np.mean(ours[:half][seen] - vicon[:half][seen]) < 15.0


def test_the_files_events_kept_detected_compared(btk):
    walk = io.read_trial(shared_file("c3d", "biomechzoo", "HC002D06.c3d"))
    static = io.read_trial(shared_file("c3d", "biomechzoo", "HC002D02.c3d"))
    both = analyze_trial(walk, static, flat_foot=True, events="both")
    kept = both.trial.events.select(kind="heel_strike")
    np.testing.assert_array_equal(kept.time_s, walk.events.select(kind="heel_strike").time_s)
    assert both.events_used == "file"
    # the detected ones against them, as in the quality table: measured 7.8 / 4.4 ms
    assert both.event_check["heel_strike_median_abs_ms"] < 15
    assert both.event_check["toe_off_median_abs_ms"] < 10
    file = analyze_trial(walk, static, flat_foot=True, events="file")
    assert file.events_used == "file" and file.event_check == {}
    np.testing.assert_array_equal(file.trial.events.time_s, walk.events.time_s)
    detect = analyze_trial(walk, static, flat_foot=True)
    assert detect.events_used == "detected" and detect.event_check
    assert not np.array_equal(detect.trial.events.time_s, walk.events.time_s)
    no_events = walk.replace(events=None)
    for source in ("file", "both"):
        with pytest.raises(InvalidInput) as e:
            analyze_trial(no_events, static, flat_foot=True, events=source)
        assert e.value.field == "events" and "HC002D06" in str(e.value.source)


def test_the_command_line_and_report_say_where_each_measurement_came_from(btk, tmp_path,
                                                                          capsys):
    out = tmp_path / "analysis"
    r = runner.invoke(app, ["analyze", str(btk["walk"]), "--static", str(btk["zero_static"]),
                            "--flat-foot", "--marker-diameter-mm", "16", "--events", "both",
                            "--out", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads((out / "parameters.json").read_text())
    assert doc["measurements"]["knee_width_r_m"]["source"] == "walk"
    assert doc["measurements"]["knee_width_r_m"]["value_m"] == pytest.approx(0.120)
    assert doc["progression"]["method"] == "lab_axis" and doc["events_used"] == "file"
    assert doc["marker_set"]["key"] == "pig"
    facts = dict(model_facts(load_result(out).analysis))
    assert facts["knee width (right)"].startswith("120.0 mm: the walking trial's")
    assert "PiG_Motion-FlatFoot-Hole.c3d" in facts["knee width (right)"]
    assert facts["marker diameter"].startswith("16.0 mm: given")
    with pytest.raises(SystemExit) as e:
        main(["analyze", str(btk["zero_walk"]), "--static", str(btk["zero_static"]),
              "--out", str(tmp_path / "no")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "leg length (left)" in err and "leg_length_l=" in err
    assert "Traceback" not in err and not (tmp_path / "no").exists()


def test_a_diagonal_walk_is_read_in_its_heading():
    """The twin cohort walks its room's diagonal (34°); read along the lab axis, pelvis
    rotation took the heading (−33°) and normal walkers scored GPS 17°."""
    item = next(iter(cohort(1, ("normal",), 1, seed=0)))
    static = static_trial(item.body, rate_hz=item.trial.motion.rate_hz)
    own = analyze_trial(item.trial, static)
    assert own.progression["method"] == "heading"
    assert own.progression["heading_deg"] == pytest.approx(33.7, abs=1.0)
    lab = analyze_trial(item.trial, static, progression="lab")
    for s in "LR":
        # measured 2.1° / 2.0° (L / R) in the walk's heading, 17° along the lab axis
        assert own.gps[s][0] < 6.0 and lab.gps[s][0] > 12.0
        truth = item.trial.angles[f"pelvis_rotation_{s.lower()}"]
        ours = own.trial.angles[f"pelvis_rotation_{s.lower()}"]
        assert abs(np.nanmean(ours - truth)) < 2.0               # not the heading's 34°
        assert abs(np.nanmean(lab.trial.angles[f"pelvis_rotation_{s.lower()}"] - truth)) > 25
