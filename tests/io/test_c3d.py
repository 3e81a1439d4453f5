"""C3D: real Vicon files against ezc3d, round trips, malformed files, native crashes."""

from __future__ import annotations

import functools
import math
import os
import selectors
import signal
import struct
import time
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Analog, Angles, Events, Motion, Subject, Trial
from gaitscope.errors import InvalidInput
from gaitscope.io import _c3d_names, _c3d_native
from gaitscope.io._c3d_layout import scan
from gaitscope.io._c3d_names import angle_components
from gaitscope.io.c3d import read_c3d, write_c3d
from tests.conftest import shared_file
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

# file → (frames, events, analog channels) as the data README and the headers state them
REAL = {
    "btk/PiG_Calibration-FlatFoot-Hole.c3d": (300, 0, 38),
    "btk/PiG_Motion-FlatFoot-Hole.c3d": (320, 10, 38),
    "btk/PiG_Motion-FlatFoot-One.c3d": (255, 8, 38),
    "biomechzoo/HC002D02.c3d": (51, 0, 24),
    "biomechzoo/HC002D06.c3d": (255, 12, 24),
    "biomechzoo/HC002D25.c3d": (237, 12, 24),
    "gaitalytics/test_small.c3d": (337, 13, 42),
}
OUTPUT_LISTS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS")


def real_path(name: str) -> Path:
    return shared_file("c3d", *name.split("/"))


@functools.cache
def _read(path: Path) -> Trial:
    return read_c3d(path)


@functools.cache
def _ezc3d(path: Path) -> dict:
    """The file as ezc3d gives it, read directly (the reference the reader must match)."""
    c = ezc3d.c3d(os.fspath(path))
    params = {g: {k: v["value"] for k, v in grp.items() if k != "__METADATA__"}
              for g, grp in c["parameters"].items()}
    labels = list(params["POINT"]["LABELS"])
    i = 2
    while f"LABELS{i}" in params["POINT"]:
        labels += params["POINT"][f"LABELS{i}"]
        i += 1
    return {"c": c, "p": params, "labels": labels, "points": c["data"]["points"]}


# --- real files ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", REAL)
def test_real_file_matches_ezc3d(name):
    path = real_path(name)
    trial, ref = _read(path), _ezc3d(path)
    p, labels, pts = ref["p"], ref["labels"], ref["points"]
    frames, n_events, n_channels = REAL[name]
    header = ref["c"]["header"]["points"]
    rate = float(p["POINT"]["RATE"][0])
    m = trial.motion

    # clock: 0-based header first frame = 1-based TRIAL:ACTUAL_START_FIELD − 1
    assert m.n_frames == frames == header["last_frame"] - header["first_frame"] + 1
    assert m.rate_hz == rate == 100.0
    assert m.t0_s * rate == pytest.approx(header["first_frame"], abs=1e-9)
    assert header["first_frame"] == p["TRIAL"]["ACTUAL_START_FIELD"][0] - 1
    assert trial.meta["header_first_frame"] == header["first_frame"] + 1

    # every label kept in meta; no model output among the markers
    assert trial.meta["labels"] == tuple(labels) and len(labels) == header["size"]
    outputs = {lab for key in OUTPUT_LISTS for lab in p["POINT"].get(key, [])}
    assert not outputs & set(m.names)
    assert len(m.names) + len(outputs) == len(labels)

    # markers: ezc3d's millimetres / 1000, NaN where ezc3d has NaN or (0, 0, 0); exact
    idx = [labels.index(lab) for lab in trial.meta["marker_labels"]]
    want = pts[:3, idx, :].transpose(2, 1, 0) / 1000.0
    want[np.all(want == 0, axis=2)] = np.nan
    np.testing.assert_allclose(m.positions, want, rtol=0, atol=1e-12)

    # PiG angles, degrees as stored (atol 1e-12 deg)
    for label in p["POINT"]["ANGLES"]:
        comps = angle_components(label)
        for axis in range(3):
            np.testing.assert_allclose(trial.angles[comps[axis]], pts[axis, labels.index(label)],
                                       rtol=0, atol=1e-12)
    # other model outputs in meta, in their units
    for label in p["POINT"].get("FORCES", []):
        np.testing.assert_array_equal(trial.meta["model_outputs"][label],
                                      pts[:3, labels.index(label)].T)
        assert trial.meta["model_output_units"][label] == p["POINT"]["FORCE_UNITS"][0] == "N"

    # analog channels: count, rate, values and names as ezc3d gives them
    a = trial.analog
    assert len(a.names) == n_channels and a.rate_hz == 1000.0 and a.n_frames == 10 * frames
    np.testing.assert_array_equal(a.values, ref["c"]["data"]["analogs"][0].T)
    assert list(a.units) == p["ANALOG"]["UNITS"]
    assert a.t0_s == m.t0_s

    # events: minutes·60 + seconds, exactly; contexts and labels mapped
    ev = trial.events
    assert len(ev) == n_events
    if n_events:
        t = np.asarray(p["EVENT"]["TIMES"], dtype=float)
        order = np.argsort(t[0] * 60 + t[1], kind="stable")
        np.testing.assert_array_equal(ev.time_s, (t[0] * 60 + t[1])[order])
        ctx = np.array(p["EVENT"]["CONTEXTS"])[order]
        lab = np.array(p["EVENT"]["LABELS"])[order]
        assert list(ev.side) == [{"Left": "L", "Right": "R"}[c] for c in ctx]
        assert list(ev.kind) == [{"Foot Strike": "heel_strike", "Foot Off": "toe_off"}[x]
                                 for x in lab]
        assert list(ev.label) == list(lab)
        # events fall on frame instants of the Motion clock (float32 times), inside the
        # recording, except one Foot Strike HC002D25 marks 37 frames before its start
        frame = (ev.time_s - m.t0_s) * rate
        np.testing.assert_allclose(frame, np.round(frame), atol=1e-3)
        inside = (frame > -1e-3) & (frame < m.n_frames - 1 + 1e-3)
        assert inside.sum() == n_events - (name == "biomechzoo/HC002D25.c3d")


def test_dec_float_decoding():
    """VAX F floats (processor type 85): 1.0 is stored as 80 40 00 00, −2.5 as 20 C1 00 00."""
    from gaitscope.io._c3d_layout import _Decoder

    np.testing.assert_array_equal(_Decoder("dec").floats(bytes.fromhex("8040000020c10000")),
                                  [1.0, -2.5])
    assert _Decoder("mips").f32(struct.pack(">f", 100.0), 0) == 100.0


def test_spot_values_btk():
    """RASI at frame 0 and LKneeAngles at frame 100, against ezc3d's raw numbers."""
    path = real_path("btk/PiG_Motion-FlatFoot-One.c3d")
    trial, ref = _read(path), _ezc3d(path)
    raw = ref["points"][:3, ref["labels"].index("RASI"), 0]
    np.testing.assert_allclose(trial.motion["RASI"][0], raw / 1000.0, rtol=0, atol=1e-12)
    assert 0.05 < np.linalg.norm(trial.motion["RASI"][0]) < 10.0  # metres, not mm
    knee = ref["points"][0, ref["labels"].index("LKneeAngles"), 100]
    assert trial.angles[angle_components("LKneeAngles")[0]][100] == pytest.approx(knee, abs=1e-12)
    assert trial.meta["software"] == "Vicon Nexus 1.4.116.45512"
    assert trial.meta["manufacturer"] == "Vicon"


def test_more_than_255_points_uses_labels2():
    path = real_path("biomechzoo/HC002D02.c3d")
    trial, ref = _read(path), _ezc3d(path)
    p = ref["p"]["POINT"]
    assert len(p["LABELS"]) == 255 and len(p["LABELS2"]) == 56  # ezc3d does not concatenate
    assert len(trial.meta["labels"]) == 311
    # JUG (a modeled marker) is the last point, held in LABELS2
    assert p["LABELS2"][-1] == "JUG" and "JUG" in trial.motion.names
    np.testing.assert_allclose(trial.motion["JUG"], ref["points"][:3, 310].T / 1000, atol=1e-12)
    # an angle and a power that live in LABELS2
    comp = angle_components("LOxfordTrunkAngles")[1]
    np.testing.assert_allclose(trial.angles[comp], ref["points"][1, 255], atol=1e-12)
    np.testing.assert_array_equal(trial.meta["model_outputs"]["LAnklePower"],
                                  ref["points"][:3, 259].T)


@pytest.mark.parametrize("name", ["btk/PiG_Motion-FlatFoot-Hole.c3d", "biomechzoo/HC002D06.c3d",
                                  "gaitalytics/test_small.c3d"])
def test_subject_from_processing(name):
    path = real_path(name)
    trial, proc = _read(path), _ezc3d(path)["p"]["PROCESSING"]
    s = trial.subject
    assert s.id == _ezc3d(path)["p"]["SUBJECTS"]["NAMES"][0]
    assert s.mass_kg == pytest.approx(proc["Bodymass"][0], rel=1e-12)
    assert s.height_m == pytest.approx(proc["Height"][0] / 1000, rel=1e-12)
    for theirs, ours in [("LLegLength", "leg_length_l_m"), ("RKneeWidth", "knee_width_r_m"),
                         ("LAnkleWidth", "ankle_width_l_m"), ("InterAsisDistance", "inter_asis_m"),
                         ("LAsisTrocanterDistance", "asis_trochanter_l_m")]:
        mm = proc[theirs][0]
        if mm > 0:
            assert s.parameters[ours] == pytest.approx(mm / 1000, rel=1e-12)
        else:  # gaitalytics stores 0 for an unmeasured ASIS–trochanter distance
            assert ours not in s.parameters


def test_btk_repeated_processing_takes_last_nonzero():
    """The BTK static trial holds PROCESSING twice: measured values, then all zeros.

    ezc3d keeps the last (zero) copy; the reader takes the last non-zero one, which
    equals what the walking trial of the same subject (one copy only) stores.
    """
    static_path = real_path("btk/PiG_Calibration-FlatFoot-Hole.c3d")
    static = _read(static_path)
    assert _ezc3d(static_path)["p"]["PROCESSING"]["Bodymass"][0] == 0.0
    walk_path = real_path("btk/PiG_Motion-FlatFoot-Hole.c3d")
    walk, proc = _read(walk_path).subject, _ezc3d(walk_path)["p"]["PROCESSING"]
    assert static.subject.id == walk.id == "ANTO_M"
    assert static.subject.mass_kg == walk.mass_kg == proc["Bodymass"][0] == 66.5
    assert static.subject.height_m == walk.height_m == pytest.approx(1.79, abs=1e-12)
    assert dict(static.subject.parameters) == pytest.approx(dict(walk.parameters), abs=1e-12)
    assert walk.parameters["knee_width_r_m"] == pytest.approx(0.120, abs=1e-12)
    assert walk.parameters["inter_asis_m"] == pytest.approx(0.227043, abs=1e-9)
    # the README: "RASI has a 9-frame gap" (residual −1 in the file → NaN)
    assert np.isnan(static.motion["RASI"]).all(axis=1).sum() == 9
    assert len(static.events) == 0


def test_isolated_and_direct_reads_agree():
    path = real_path("btk/PiG_Motion-FlatFoot-One.c3d")
    a, b = _read(path), read_c3d(path, isolate=False)
    np.testing.assert_array_equal(a.motion.positions, b.motion.positions)
    np.testing.assert_array_equal(a.angles.deg, b.angles.deg)
    np.testing.assert_array_equal(a.analog.values, b.analog.values)
    np.testing.assert_array_equal(a.events.time_s, b.events.time_s)


# --- round trips --------------------------------------------------------------------------
def assert_same_trial(a: Trial, b: Trial) -> None:
    """``b`` (written and read back) carries ``a``: markers < 1e-6 m, events exact."""
    assert b.motion.names == a.motion.names
    assert b.motion.rate_hz == pytest.approx(a.motion.rate_hz, rel=1e-7)
    assert b.motion.t0_s == pytest.approx(a.motion.t0_s, abs=1e-12)
    np.testing.assert_array_equal(np.isnan(b.motion.positions), np.isnan(a.motion.positions))
    np.testing.assert_allclose(b.motion.positions, a.motion.positions, rtol=0, atol=1e-6)
    if a.events is None:
        assert b.events is None
    else:
        np.testing.assert_array_equal(b.events.time_s, a.events.time_s)
        assert list(b.events.side) == list(a.events.side)
        assert list(b.events.kind) == list(a.events.kind)
    if a.angles is not None:
        for name in a.angles.names:
            np.testing.assert_allclose(b.angles[name], a.angles[name], rtol=1e-7, atol=1e-5)
    if a.subject is not None:
        assert b.subject.id == a.subject.id
        for attr in ("mass_kg", "height_m"):
            x, y = getattr(a.subject, attr), getattr(b.subject, attr)
            assert (math.isnan(x) and math.isnan(y)) or y == pytest.approx(x, rel=1e-7)
        assert b.subject.parameters.keys() == a.subject.parameters.keys()
        for k, v in a.subject.parameters.items():
            assert b.subject.parameters[k] == pytest.approx(v, rel=1e-7)
    if a.analog is not None:
        assert b.analog.names == a.analog.names and b.analog.units == a.analog.units
        assert b.analog.rate_hz == pytest.approx(a.analog.rate_hz, rel=1e-7)
        np.testing.assert_allclose(b.analog.values, a.analog.values, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("name", REAL)
def test_real_round_trip(tmp_path, name):
    a = _read(real_path(name))
    out = tmp_path / "back.c3d"
    write_c3d(out, a)
    b = read_c3d(out)
    assert_same_trial(a, b)
    # C3D → C3D of a C3D: float32 values come back bit for bit
    np.testing.assert_array_equal(b.motion.positions, a.motion.positions)
    np.testing.assert_array_equal(b.angles.deg, a.angles.deg)
    assert b.angles.names == a.angles.names
    assert b.meta["header_first_frame"] == a.meta["header_first_frame"]
    assert b.meta["model_outputs"].keys() == a.meta["model_outputs"].keys()
    for k, v in a.meta["model_outputs"].items():
        np.testing.assert_array_equal(b.meta["model_outputs"][k], v)
        assert b.meta["model_output_units"][k] == a.meta["model_output_units"][k]
    if len(a.events):
        assert list(b.events.label) == list(a.events.label)


def synthetic_trial(frames: int = 40, rate: float = 50.0, first: int = 75) -> Trial:
    """Two markers on known paths (one with a gap), two angle triples, events, analog."""
    t = first / rate + np.arange(frames) / rate
    pos = np.zeros((frames, 3, 3))
    pos[:, 0] = np.c_[0.1 + 1.2 * t, 0.05 * np.sin(2 * np.pi * t), np.full(frames, 0.95)]
    pos[:, 1] = np.c_[-2.5 + t, np.cos(t), 0.08 + 0.01 * t]
    pos[:, 2] = [3.0, -4.0, 0.5]
    pos[10:15, 1] = np.nan
    motion = Motion(pos, ("RASI", "RHEE", "lab_origin_marker"), rate_hz=rate, t0_s=first / rate)
    names = [*angle_components("LKneeAngles"), "Custom_x", "Custom_y", "Custom_z"]
    deg = np.c_[60 * np.sin(t), 5 * np.cos(t), -3 * t, t, 2 * t, 3 * t]
    deg[5, 1] = np.nan
    angles = Angles(deg, names, rate_hz=rate, t0_s=first / rate)
    times = np.array([1.56, 1.9, 2.0, 2.12345], dtype=np.float32).astype(float)  # C3D: float32
    events = Events(times, np.array(["L", "R", "", "L"], object),
                    np.array(["heel_strike", "toe_off", "general", "heel_strike"], object))
    analog = Analog(np.sin(np.arange(frames * 4)[:, None] * [0.1, 0.2]), ("Fz1", "EMG 1"),
                    ("N", "V"), rate_hz=4 * rate, t0_s=first / rate)
    subject = Subject("S01", height_m=1.71, mass_kg=64.2,
                      parameters={"leg_length_l_m": 0.91, "knee_width_r_m": 0.105})
    return Trial(motion, events=events, angles=angles, analog=analog, subject=subject)


def test_synthetic_round_trip(tmp_path):
    a = synthetic_trial()
    out = tmp_path / "synthetic.c3d"
    write_c3d(out, a)
    b = read_c3d(out)
    assert_same_trial(a, b)
    assert b.meta["header_first_frame"] == 76  # 1-based in the file: frame 75 → 76
    assert b.motion.t0_s == 1.5
    # the events' labels follow Vicon: Foot Strike / Foot Off / General
    assert list(b.events.label) == ["Foot Strike", "Foot Off", "General", "Foot Strike"]
    assert np.isnan(b.angles["Custom_y"]).sum() == 0 and np.isnan(b.angles.deg[5, 1])
    # exactly what the file holds, read by ezc3d: mm, 1-based first frame, (2, n) TIMES
    c = ezc3d.c3d(os.fspath(out))
    assert c["parameters"]["POINT"]["UNITS"]["value"] == ["mm"]
    assert c["parameters"]["POINT"]["ANGLES"]["value"] == ["LKneeAngles", "Custom"]
    np.testing.assert_allclose(c["data"]["points"][:3, 2, 0], [3000, -4000, 500], atol=1e-4)
    assert c["parameters"]["TRIAL"]["ACTUAL_START_FIELD"]["value"][0] == 76
    assert c["parameters"]["EVENT"]["TIMES"]["value"].shape == (2, 4)
    assert c["parameters"]["PROCESSING"]["LLegLength"]["value"][0] == pytest.approx(910, abs=1e-3)


def test_partial_angle_triple_and_missing_skeleton(tmp_path, monkeypatch):
    """One PiG component alone is written with NaN partners; no PiG mapping → _x/_y/_z."""
    monkeypatch.setattr(_c3d_names, "PIG_ANGLE_COMPONENTS", {})   # no canonical names
    assert angle_components("LKneeAngles") == ("LKneeAngles_x", "LKneeAngles_y", "LKneeAngles_z")
    m = Motion(np.ones((5, 1, 3)), ("M",), rate_hz=10.0)
    a = Angles(np.arange(5.0)[:, None], ("LKneeAngles_x",), rate_hz=10.0)
    write_c3d(tmp_path / "p.c3d", Trial(m, angles=a))
    b = read_c3d(tmp_path / "p.c3d").angles
    assert b.names == ("LKneeAngles_x", "LKneeAngles_y", "LKneeAngles_z")
    np.testing.assert_array_equal(b["LKneeAngles_x"], np.arange(5.0))
    assert np.isnan(b["LKneeAngles_y"]).all()


def test_pig_component_names_from_skeleton(monkeypatch):
    monkeypatch.setattr(_c3d_names, "PIG_ANGLE_COMPONENTS",
                        {"LKneeAngles": ("knee_flexion_l", "knee_varus_l", "knee_rotation_l")})
    trial = read_c3d(real_path("btk/PiG_Motion-FlatFoot-One.c3d"))
    ref = _ezc3d(real_path("btk/PiG_Motion-FlatFoot-One.c3d"))
    i = ref["labels"].index("LKneeAngles")
    np.testing.assert_allclose(trial.angles["knee_varus_l"], ref["points"][1, i], atol=1e-12)
    assert "LHipAngles_x" in trial.angles  # a label the mapping lacks


def _edit(src: Path, dst: Path, **params) -> None:
    """Rewrite ``src`` with ezc3d, replacing some parameters ``GROUP__NAME=value``."""
    c = ezc3d.c3d(os.fspath(src))
    for key, value in params.items():
        group, name = key.split("__")
        c.add_parameter(group, name, value)
    c.write(os.fspath(dst))


def test_flat_event_times_prefix_and_radians(tmp_path):
    """EVENT:TIMES as 2n numbers, 'Subject:' label prefixes and angles stored in radians."""
    a = synthetic_trial()
    write_c3d(tmp_path / "a.c3d", a)
    t = a.events.time_s
    flat = np.ravel(np.c_[np.zeros_like(t), t])  # [m0, s0, m1, s1 …]
    _edit(tmp_path / "a.c3d", tmp_path / "b.c3d", EVENT__TIMES=flat,
          POINT__LABELS=["S01:RASI", "S01:RHEE", "S01:lab_origin_marker", "S01:LKneeAngles",
                         "S01:Custom"],
          POINT__ANGLES=["S01:LKneeAngles", "S01:Custom"], POINT__ANGLE_UNITS=["rad"])
    assert scan((tmp_path / "b.c3d").read_bytes()).get("EVENT", "TIMES").dims == (8,)
    b = read_c3d(tmp_path / "b.c3d")
    np.testing.assert_array_equal(b.events.time_s, t)
    assert list(b.events.kind) == list(a.events.kind)
    assert b.motion.names == a.motion.names
    assert b.meta["labels"][:2] == ("S01:RASI", "S01:RHEE")
    np.testing.assert_allclose(b.angles.deg, np.rad2deg(a.angles.deg.astype(np.float32)),
                               rtol=1e-6, equal_nan=True)


def test_event_times_minutes_and_seconds(tmp_path):
    """float32 seconds are kept bit for bit (minutes 0); others split into whole minutes."""
    f32 = np.array([0.25, 75.2, 3599.99], dtype=np.float32).astype(float)
    other = np.array([61.2345678901, 3600.123456789])
    t = np.r_[f32, other]
    m = Motion(np.ones((4000, 1, 3)), ("M",), rate_hz=1.0)
    ev = Events(t, np.array(["L"] * 5, object), np.array(["heel_strike"] * 5, object))
    write_c3d(tmp_path / "e.c3d", Trial(m, events=ev))
    back = read_c3d(tmp_path / "e.c3d").events.time_s  # sorted: 0.25, 61.2…, 75.2, 3599.99, 3600.1…
    np.testing.assert_array_equal(back[[0, 2, 3]], f32)
    np.testing.assert_allclose(back[[1, 4]], other, rtol=0, atol=3e-6)  # float32 of the seconds
    times = ezc3d.c3d(os.fspath(tmp_path / "e.c3d"))["parameters"]["EVENT"]["TIMES"]["value"]
    np.testing.assert_array_equal(times[0], [0, 1, 0, 0, 60])


def test_write_rejects_what_c3d_cannot_hold(tmp_path):
    a = synthetic_trial()
    out = tmp_path / "x.c3d"
    bad = [
        (a.replace(motion=Motion(a.motion.positions, a.motion.names, 50.0, t0_s=1.501)),
         "motion.t0_s"),
        (a.replace(angles=Angles(a.angles.deg, [f"a{i}" for i in range(6)], 50.0, t0_s=1.5)),
         "angles.names"),
        (a.replace(analog=Analog(np.zeros((41, 1)), ("x",), ("V",), rate_hz=200.0, t0_s=1.5)),
         "analog"),
        (a.replace(motion=a.motion.rename({"RASI": "Custom"})), "names"),
        (a.replace(events=Events(np.arange(256) / 100, ["L"] * 256, ["toe_off"] * 256)),
         "events"),  # C3D parameter dimensions are single bytes
    ]
    out.write_bytes(b"old")
    for trial, field in bad:
        with pytest.raises(InvalidInput) as err:
            write_c3d(out, trial)
        assert err.value.field == field and str(out) in str(err.value)
    assert out.read_bytes() == b"old"  # the old file is untouched, nothing half-written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.c3d"]


def test_more_than_255_markers_round_trip(tmp_path):
    pos = np.random.default_rng(1).uniform(-3, 3, (4, 300, 3))
    m = Motion(pos, [f"M{i}" for i in range(300)], rate_hz=120.0, t0_s=0.5)
    write_c3d(tmp_path / "many.c3d", Trial(m))
    assert scan((tmp_path / "many.c3d").read_bytes()).get("POINT", "LABELS2").dims == (4, 45)
    b = read_c3d(tmp_path / "many.c3d").motion
    assert b.names == m.names and b.t0_s == 0.5
    np.testing.assert_allclose(b.positions, pos, rtol=0, atol=1e-6)


def test_write_other_suffix(tmp_path):
    out = tmp_path / "trial.C3D"
    write_c3d(out, synthetic_trial())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.C3D"]
    assert read_c3d(out).motion.n_frames == 40


# --- malformed files ----------------------------------------------------------------------
@functools.cache
def small_c3d() -> bytes:
    """A small valid C3D (3 markers, 2 angle labels, 4 events, 2 analog channels × 4)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "small.c3d"
        write_c3d(path, synthetic_trial(frames=8))
        return path.read_bytes()


def _expect_invalid(tmp_path: Path, data: bytes, field: str | None = None) -> InvalidInput:
    path = tmp_path / "bad.c3d"
    path.write_bytes(data)
    with pytest.raises(InvalidInput) as err:
        read_c3d(path)
    assert str(path) in str(err.value)
    if field is not None:
        assert err.value.field == field, str(err.value)
    return err.value


def test_malformed_files(tmp_path):
    valid = small_c3d()
    _expect_invalid(tmp_path, valid[: len(valid) - 300], "data")  # truncated data section
    _expect_invalid(tmp_path, valid[:700], "parameters:n_blocks")  # cut in the parameters
    _expect_invalid(tmp_path, bytes(512) + valid[512:], "header:key")  # zeroed header
    _expect_invalid(tmp_path, b"", "header")
    _expect_invalid(tmp_path, b"this is not a c3d file\n" * 50, "header:key")
    _expect_invalid(tmp_path, np.random.default_rng(0).bytes(5000))
    bad_proc = bytearray(valid)
    bad_proc[512 + 3] = 99
    _expect_invalid(tmp_path, bytes(bad_proc), "parameters:processor_type")
    bad_rate = bytearray(valid)
    bad_rate[20:24] = struct.pack("<f", float("nan"))
    _expect_invalid(tmp_path, bytes(bad_rate), "header:frame_rate")
    backwards = bytearray(valid)
    backwards[6:8] = struct.pack("<H", 200)  # first frame after the last
    _expect_invalid(tmp_path, bytes(backwards), "header:last_frame")
    with pytest.raises(InvalidInput, match="does not exist"):
        read_c3d(tmp_path / "missing.c3d")


def _short_analog_scale(valid: bytes) -> bytes:
    """``ANALOG:SCALE`` with 0 entries, as the ``c3d`` package writes it: segfaults ezc3d.

    The record loses its values (its offset shrinks to match, as ezc3d checks) and the
    parameter section is padded back to its length so the data section does not move.
    """
    data = bytearray(valid)
    i = data.index(b"SCALE", 600)  # POINT:SCALE (a scalar) comes first; ANALOG's is 1-D
    while not (data[i + 7] == 4 and data[i + 8] == 1):
        i = data.index(b"SCALE", i + 1)
    n = data[i + 9]
    offset = struct.unpack_from("<h", data, i + 5)[0]
    struct.pack_into("<h", data, i + 5, offset - 4 * n)
    data[i + 9] = 0
    del data[i + 10:i + 10 + 4 * n]
    end = (data[0] - 1 + data[512 + 2]) * 512 - 4 * n  # the zero padding of the section
    data[end:end] = bytes(4 * n)
    return bytes(data)


def test_segfaulting_file_is_caught(tmp_path):
    """ezc3d 1.7.2 dies with SIGSEGV on a short ANALOG:SCALE; neither path kills us."""
    path = tmp_path / "short_scale.c3d"
    path.write_bytes(_short_analog_scale(small_c3d()))
    err = _expect_invalid(tmp_path, path.read_bytes(), "ANALOG:SCALE")  # caught by the checks
    assert "0 entries for 2 channels" in str(err)
    with pytest.raises(InvalidInput, match=r"crashed on this file \(signal 11\)") as err:
        _c3d_native.load(os.fspath(path), isolate=True)  # the native read itself, isolated
    assert str(path) in str(err.value)


def test_native_crash_is_invalid_input(tmp_path, monkeypatch):
    path = tmp_path / "ok.c3d"
    path.write_bytes(small_c3d())
    monkeypatch.setattr(_c3d_native, "extract", lambda p: os.kill(os.getpid(), signal.SIGSEGV))
    with pytest.raises(InvalidInput, match=r"crashed on this file \(signal 11\)") as err:
        read_c3d(path)
    assert str(path) in str(err.value)


def test_native_hang_and_error(tmp_path, monkeypatch):
    path = tmp_path / "ok.c3d"
    path.write_bytes(small_c3d())
    monkeypatch.setattr(_c3d_native, "extract", lambda p: time.sleep(30))
    t = time.monotonic()
    with pytest.raises(InvalidInput, match="did not finish within 0.5 s"):
        read_c3d(path, timeout_s=0.5)
    assert time.monotonic() - t < 5

    def fail(p):
        raise RuntimeError("ezc3d said no")

    monkeypatch.setattr(_c3d_native, "extract", fail)
    for isolate in (True, False):
        with pytest.raises(InvalidInput, match="ezc3d said no") as err:
            read_c3d(path, isolate=isolate)
        assert str(path) in str(err.value)


def _frames_of(path: str) -> int:
    return read_c3d(path).motion.n_frames


def test_worker_reused_replaced_and_fork_safe(tmp_path, monkeypatch):
    """One warm worker serves every read; a crash or a fork of this process gets a new one."""
    import multiprocessing

    path = tmp_path / "ok.c3d"
    path.write_bytes(small_c3d())
    read_c3d(path)
    pid = _c3d_native._STATE.worker.pid
    assert read_c3d(path).motion.n_frames == 8 and _c3d_native._STATE.worker.pid == pid
    # a daemonic pool worker (fork) may not start multiprocessing children; os.fork works
    with multiprocessing.get_context("fork").Pool(1) as pool:
        assert pool.apply(_frames_of, (os.fspath(path),)) == 8
    assert _c3d_native._STATE.worker.pid == pid  # the parent's worker was left alone
    # the worker keeps none of our other descriptors: closing a pipe here really closes it
    _c3d_native.shutdown()
    r, w = os.pipe()
    read_c3d(path)
    pid = _c3d_native._STATE.worker.pid
    os.close(w)
    with selectors.DefaultSelector() as sel:
        sel.register(r, selectors.EVENT_READ)
        assert sel.select(5.0) and os.read(r, 1) == b""  # end of file, not a held-open pipe
    os.close(r)
    with monkeypatch.context() as mp:
        mp.setattr(_c3d_native, "extract", lambda p: os.kill(os.getpid(), signal.SIGKILL))
        with pytest.raises(InvalidInput, match="signal 9"):
            read_c3d(path)
    assert read_c3d(path).motion.n_frames == 8 and _c3d_native._STATE.worker.pid != pid


@fuzz_settings
@given(data=mutated(small_c3d()))
def test_fuzz_mutated(data):
    only_invalid_input(read_c3d, data, ".c3d")


@st.composite
def flipped(draw: st.DrawFn, valid: bytes) -> bytes:
    """``valid`` with a few bytes of its header or parameter section overwritten.

    The length and block layout stay intact, so most cases pass the layout checks
    and reach the native reader: this exercises the process isolation.
    """
    data = bytearray(valid)
    end = (data[0] - 1 + data[512 + 2]) * 512
    for _ in range(draw(st.integers(1, 4))):
        data[draw(st.integers(0, end - 1))] = draw(st.integers(0, 255))
    return bytes(data)


@fuzz_settings
@given(data=flipped(small_c3d()))
def test_fuzz_flipped_parameters(data):
    only_invalid_input(read_c3d, data, ".c3d")


@fuzz_settings
@given(data=st.binary(max_size=4096))
def test_fuzz_random_bytes(data):
    only_invalid_input(read_c3d, data, ".c3d")


@fuzz_settings
@given(body=st.binary(min_size=0, max_size=3000), blocks=st.integers(0, 8),
       proc=st.sampled_from([84, 85, 86]))
def test_fuzz_plausible_header(body, blocks, proc):
    """Random parameter sections behind a well-formed start, to reach the record parser."""
    head = bytearray(small_c3d()[:512])
    section = bytearray(body.ljust(4, b"\0"))
    section[2:4] = bytes([blocks, proc])
    only_invalid_input(read_c3d, bytes(head + section), ".c3d")


def test_a_relative_path_is_read_from_the_current_folder(tmp_path, monkeypatch):
    """The isolated reader's worker keeps the folder it was started in: a relative path
    given after a change of folder is the current folder's file, not the worker's."""
    from gaitscope import io
    from gaitscope.sim import walk

    trial = walk(duration_s=1.0)
    (tmp_path / "a").mkdir()
    io.write(tmp_path / "a" / "walk.c3d", trial)
    io.read(tmp_path / "a" / "walk.c3d")                  # the worker starts here
    monkeypatch.chdir(tmp_path / "a")
    back = io.read("walk.c3d")
    assert back.motion.n_frames == trial.motion.n_frames
