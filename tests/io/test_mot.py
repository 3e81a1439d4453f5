"""OpenSim MOT / STO files: real IK results, round trips, units, malformed input."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Angles
from gaitscope.errors import InvalidInput
from gaitscope.io.mot import (
    MotTable,
    is_translation,
    read_mot,
    read_mot_table,
    write_mot,
    write_mot_table,
)
from tests.conftest import shared_file
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

IK = ("opensim", "subject01_walk1_ik.mot")
OPENCAP = ("opencap", "walk.mot")


def raw_table(path: Path) -> tuple[list[str], list[list[str]]]:
    """Labels and data cells after ``endheader``, parsed independently of the reader."""
    lines = path.read_text().splitlines()
    end = lines.index("endheader")
    return lines[end + 1].split("\t"), [ln.split() for ln in lines[end + 2:] if ln.strip()]


# -- real files -----------------------------------------------------------------------------

@pytest.mark.parametrize("parts, rows, cols, t0, t_end", [
    (IK, 211, 24, 0.5, 4.0),
    (OPENCAP, 222, 42, 0.0, 3.6833333),
])
def test_real_table_counts_and_values(parts, rows, cols, t0, t_end):
    path = shared_file(*parts)
    table = read_mot_table(path)
    labels, cells = raw_table(path)
    assert (table.n_rows, len(table.names) + 1) == (rows, cols)
    assert table.names == tuple(labels[1:])
    assert table.title == "Coordinates" and table.in_degrees is True
    assert dict(table.header) == {"version": "1"}
    assert table.time_s[0] == t0 and table.time_s[-1] == t_end
    for row, label in [(10, "knee_angle_r"), (1, "pelvis_tx"), (rows, "lumbar_rotation"),
                       (rows // 2, labels[-1])]:
        j = labels.index(label)
        assert table[label][row - 1] == float(cells[row - 1][j])  # exact: same decimal text


@pytest.mark.parametrize("parts, n_angles, dropped", [
    (IK, 20, {"pelvis_tx", "pelvis_ty", "pelvis_tz"}),
    (OPENCAP, 32, {"pelvis_tx", "pelvis_ty", "pelvis_tz", "sh_tx_r", "sh_ty_r", "sh_tz_r",
                   "sh_tx_l", "sh_ty_l", "sh_tz_l"}),
])
def test_real_angles(parts, n_angles, dropped):
    path = shared_file(*parts)
    angles = read_mot(path)
    labels, cells = raw_table(path)
    assert len(angles.names) == n_angles
    assert set(labels[1:]) - set(angles.names) == dropped
    # times printed to 1e-8 (OpenSim) or 1e-7 (OpenCap): the rate snaps to exactly 60 Hz
    assert angles.rate_hz == 60.0
    assert angles.t0_s == float(cells[0][0])
    times = np.array([float(r[0]) for r in cells])
    np.testing.assert_allclose(angles.times_s, times, rtol=0, atol=1e-7)
    for row, name in [(10, "knee_angle_r"), (100, "hip_flexion_l"), (1, "pelvis_tilt")]:
        assert angles[name][row - 1] == float(cells[row - 1][labels.index(name)])


@pytest.mark.parametrize("parts", [IK, OPENCAP])
def test_real_round_trips(tmp_path, parts):
    path = shared_file(*parts)
    table = read_mot_table(path)
    write_mot_table(tmp_path / "t.mot", table)
    back = read_mot_table(tmp_path / "t.mot")
    assert (back.names, back.title, back.in_degrees) == (table.names, table.title, True)
    assert dict(back.header) == dict(table.header)
    np.testing.assert_array_equal(back.time_s, table.time_s)  # repr: exact
    np.testing.assert_allclose(back.values, table.values, rtol=1e-11, atol=1e-14)

    angles = read_mot(path)
    write_mot(tmp_path / "a.mot", angles)
    again = read_mot(tmp_path / "a.mot")
    assert again.names == angles.names
    assert (again.rate_hz, again.t0_s) == (angles.rate_hz, angles.t0_s)
    np.testing.assert_allclose(again.deg, angles.deg, rtol=1e-11, atol=1e-14)


# -- synthetic --------------------------------------------------------------------------------

def test_radians_are_converted_and_translations_dropped(tmp_path):
    t = 0.1 + np.arange(5) / 120
    rad = np.linspace(-1.0, 1.0, 10).reshape(5, 2)
    values = np.column_stack([rad[:, 0], [0.9, 0.91, 0.92, 0.93, 0.94], rad[:, 1]])
    values[3, 2] = np.nan
    table = MotTable(("hip_flexion_r", "pelvis_ty", "knee_angle_r"), values, t,
                     in_degrees=False, header={"DataType": "double"}, title="IK radians")
    write_mot_table(tmp_path / "r.mot", table)
    angles = read_mot(tmp_path / "r.mot")
    assert angles.names == ("hip_flexion_r", "knee_angle_r")
    assert angles.rate_hz == 120.0 and angles.t0_s == 0.1
    expected = np.rad2deg(values[:, [0, 2]])
    np.testing.assert_allclose(angles.deg, expected, rtol=1e-11, equal_nan=True)
    back = read_mot_table(tmp_path / "r.mot")
    assert back.in_degrees is False and back.title == "IK radians"
    assert dict(back.header) == {"version": "1", "DataType": "double"}
    np.testing.assert_allclose(back.values, values, rtol=1e-11, equal_nan=True)


def test_angles_round_trip_with_nans(tmp_path):
    rng = np.random.default_rng(3)
    deg = rng.uniform(-90, 90, (50, 3))
    deg[5:9, 1] = np.nan
    a = Angles(deg, ("knee_flexion_r", "hip_flexion_r", "ankle_dorsiflexion_r"),
               rate_hz=60000 / 1001, t0_s=3.25)
    write_mot(tmp_path / "a.mot", a)
    back = read_mot(tmp_path / "a.mot")
    assert back.names == a.names
    assert back.rate_hz == pytest.approx(a.rate_hz, rel=1e-12)
    assert back.t0_s == a.t0_s
    np.testing.assert_allclose(back.deg, deg, rtol=1e-11, equal_nan=True)


@pytest.mark.parametrize("name, translation", [
    ("pelvis_tx", True), ("sh_ty_r", True), ("knee_tz_l", True), ("tx", True),
    ("knee_angle_r", False), ("pelvis_tilt", False), ("ankle_txr", False),
])
def test_is_translation(name, translation):
    assert is_translation(name) is translation


def test_legacy_header_and_missing_in_degrees(tmp_path):
    text = "walk\nnr=3\nnc=3\nendheader\ntime a b\n0 1 2\n0.5 3 4\n1.0 5 nan\n"
    path = tmp_path / "old.sto"
    path.write_text(text)
    table = read_mot_table(path)
    assert table.in_degrees is None and table.title == "walk"
    np.testing.assert_array_equal(table.values, [[1, 2], [3, 4], [5, np.nan]])
    with pytest.raises(InvalidInput, match="inDegrees"):
        read_mot(path)


# -- malformed ------------------------------------------------------------------------------

VALID = ("Coordinates\r\nversion=1\r\nnRows=4\r\nnColumns=3\r\ninDegrees=yes\r\nendheader\r\n"
         "time\tknee_angle_r\tpelvis_tx\t\r\n"
         "0.00\t1.5\t0.1\r\n0.01\t2.5\t0.2\r\n0.02\t3.5\t0.3\r\n0.03\t4.5\t0.4\r\n")


def test_valid_sample_reads():
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "v.mot"
        path.write_text(VALID)
        a = read_mot(path)
    assert a.names == ("knee_angle_r",) and a.rate_hz == 100.0
    np.testing.assert_array_equal(a.deg[:, 0], [1.5, 2.5, 3.5, 4.5])


@pytest.mark.parametrize("edit, field", [
    (lambda s: s.replace("nRows=4", "nRows=5"), "nRows"),
    (lambda s: s.replace("nRows=4", "nRows=four"), "nRows"),
    (lambda s: s.replace("nColumns=3", "nColumns=4"), "nColumns"),
    (lambda s: s.replace("endheader", "end"), "endheader"),
    (lambda s: s.replace("inDegrees=yes", "inDegrees=maybe"), "inDegrees"),
    (lambda s: s.replace("inDegrees=yes\r\n", ""), "inDegrees"),
    (lambda s: s.replace("time\t", "t\t"), "time"),
    (lambda s: s.replace("2.5", "2,5"), "row 2"),
    (lambda s: s.replace("\t3.5", "\t3.5\t9"), "row 3"),
    (lambda s: s.replace("\t0.4", ""), "row 4"),
    (lambda s: s.replace("0.02\t", "0.025\t"), "time"),  # not uniform
    (lambda s: s.replace("0.02\t", "nan\t"), "time"),
    (lambda s: s.split("0.00\t")[0].replace("nRows=4", "nRows=0"), "time"),  # no rows
])
def test_malformed_names_file_and_field(tmp_path, edit, field):
    path = tmp_path / "bad.mot"
    path.write_text(edit(VALID))
    with pytest.raises(InvalidInput) as info:
        read_mot(path)
    assert str(path) in str(info.value)
    assert field in str(info.value)


@pytest.mark.parametrize("content", [
    b"", b'{"time": [0, 1], "knee": [1, 2]}', b"\x89PNG\r\n\x1a\n" + bytes(range(256)),
    VALID.encode()[:50], VALID.encode()[:120],
])
def test_garbage_and_truncated_are_invalid_input(tmp_path, content):
    path = tmp_path / "g.mot"
    path.write_bytes(content)
    with pytest.raises(InvalidInput, match="g.mot"):
        read_mot(path)


def test_table_validation_and_writer_refusals(tmp_path):
    with pytest.raises(InvalidInput, match="time_s"):
        MotTable(("a",), np.zeros((3, 1)), np.zeros(2))
    with pytest.raises(InvalidInput, match="names"):
        MotTable(("time",), np.zeros((2, 1)), np.zeros(2))
    with pytest.raises(InvalidInput, match="header"):
        MotTable(("a",), np.zeros((2, 1)), np.zeros(2), header={"nRows": "2"})
    with pytest.raises(InvalidInput, match="title"):
        MotTable(("a",), np.zeros((2, 1)), np.zeros(2), title="endheader")
    a = Angles(np.zeros((3, 1)), ("pelvis_tx",), rate_hz=10.0)
    with pytest.raises(InvalidInput, match="translation"):
        write_mot(tmp_path / "x.mot", a)
    with pytest.raises(InvalidInput, match="MotTable"):
        write_mot_table(tmp_path / "y.mot", a)  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []


# -- fuzz -----------------------------------------------------------------------------------

def _read_both(path: Path) -> None:
    read_mot_table(path)
    read_mot(path)


@fuzz_settings
@given(mutated(VALID.encode()))
def test_fuzz_mutated_mot(data):
    only_invalid_input(_read_both, data, ".mot")


@fuzz_settings
@given(st.binary(max_size=2000))
def test_fuzz_random_bytes_mot(data):
    only_invalid_input(_read_both, data, ".mot")
