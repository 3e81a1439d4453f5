"""gaitscope CSV: layout, round trips, the shared rate helper, malformed input."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Angles, Motion
from gaitscope.errors import InvalidInput
from gaitscope.io._text import print_resolution, uniform_rate_hz
from gaitscope.io.csv import read_csv, write_csv
from gaitscope.io.trc import read_trc
from tests.conftest import shared_file
from tests.fuzz import fuzz_settings, mutated, only_invalid_input


def motion(n: int = 30, rate: float = 100.0, t0: float = 0.0) -> Motion:
    rng = np.random.default_rng(11)
    pos = rng.normal(0.0, 1.0, (n, 3, 3))
    pos[4:9, 0] = np.nan
    pos[n - 1, 2, 1] = np.nan
    return Motion(pos, ("R.ASIS", "knee_r", "toe l"), rate_hz=rate, t0_s=t0)


def angles(n: int = 30, rate: float = 100.0, t0: float = 0.0) -> Angles:
    rng = np.random.default_rng(12)
    deg = rng.uniform(-180, 180, (n, 2))
    deg[0, 1] = np.nan
    return Angles(deg, ("knee_flexion_r", "hip_flexion_deg"), rate_hz=rate, t0_s=t0)


# -- layout and round trips ---------------------------------------------------------------

def test_motion_layout(tmp_path):
    m = Motion(np.array([[[1.0, 2.0, np.nan]], [[0.25, -1e-7, 3.0]]]), ("R.ASIS",),
               rate_hz=50.0, t0_s=1.0)
    write_csv(tmp_path / "m.csv", m)
    assert (tmp_path / "m.csv").read_text() == (
        "time_s,R.ASIS.x,R.ASIS.y,R.ASIS.z\n1.0,1,2,\n1.02,0.25,-1e-07,3\n")


def test_angles_layout(tmp_path):
    a = Angles(np.array([[10.5, np.nan], [11.0, 1.0]]), ("knee_flexion_r", "x"), rate_hz=4.0)
    write_csv(tmp_path / "a.csv", a)
    assert (tmp_path / "a.csv").read_text() == (
        "time_s,knee_flexion_r_deg,x_deg\n0.0,10.5,\n0.25,11,1\n")


@pytest.mark.parametrize("rate, t0", [(100.0, 0.0), (60000 / 1001, 12.5), (30.0, -0.7)])
def test_motion_round_trip(tmp_path, rate, t0):
    m = motion(rate=rate, t0=t0)
    write_csv(tmp_path / "m.csv", m)
    back = read_csv(tmp_path / "m.csv")
    assert isinstance(back, Motion)
    assert back.names == m.names and back.frame == "lab"
    assert back.rate_hz == pytest.approx(rate, rel=1e-12)
    assert back.t0_s == t0
    np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(m.positions))
    np.testing.assert_allclose(back.positions, m.positions, rtol=1e-11, equal_nan=True)


def test_integer_rates_come_back_exactly(tmp_path):
    for rate in (25.0, 60.0, 100.0, 120.0, 1000.0):
        write_csv(tmp_path / "r.csv", motion(n=500, rate=rate, t0=0.3))
        assert read_csv(tmp_path / "r.csv").rate_hz == rate


def test_angles_round_trip(tmp_path):
    a = angles(rate=60.0, t0=0.5)
    write_csv(tmp_path / "a.csv", a)
    back = read_csv(tmp_path / "a.csv")
    assert isinstance(back, Angles)
    assert back.names == a.names  # "hip_flexion_deg" keeps its own suffix
    assert (back.rate_hz, back.t0_s) == (60.0, 0.5)
    np.testing.assert_allclose(back.deg, a.deg, rtol=1e-11, equal_nan=True)


def test_real_trc_through_csv(tmp_path):
    m = read_trc(shared_file("opencap", "walk.trc"))
    write_csv(tmp_path / "walk.csv", m)
    back = read_csv(tmp_path / "walk.csv")
    assert back.names == m.names and back.rate_hz == 60.0
    np.testing.assert_allclose(back.positions, m.positions, rtol=0, atol=1e-9)


def test_reads_crlf_bom_blanks_and_nan_text(tmp_path):
    path = tmp_path / "w.csv"
    path.write_bytes(b"\xef\xbb\xbftime_s, a.x ,a.y,a.z\r\n0.0,1, nan ,\r\n\r\n0.5,4,5,6\r\n")
    m = read_csv(path)
    assert m.names == ("a",) and m.rate_hz == 2.0
    np.testing.assert_array_equal(m.positions, [[[1, np.nan, np.nan]], [[4, 5, 6]]])


# -- the shared rate helper -------------------------------------------------------------------

def test_uniform_rate_snaps_to_printed_precision():
    t = np.array([float(f"{i / 60:.3f}") for i in range(200)])  # printed like OpenSim TRC
    assert uniform_rate_hz(t, resolution_s=print_resolution(f"{x:.3f}" for x in t)) == 60.0
    # without knowing the print resolution it still fits within 2x the estimate's residual
    assert uniform_rate_hz(t) == pytest.approx(60.0, rel=5e-4)
    exact = 0.1 + np.arange(100) / (60000 / 1001)
    assert uniform_rate_hz(exact) == pytest.approx(60000 / 1001, rel=1e-13)


@pytest.mark.parametrize("times, what", [
    (np.r_[np.arange(10), np.arange(11, 20)] / 100.0, "not uniformly"),  # dropped frame
    (np.r_[np.arange(10), 9, np.arange(10, 19)] / 100.0, "not uniformly"),  # repeated
    (np.arange(10)[::-1] / 100.0, "increase"),
    (np.array([0.0]), "at least 2"),
    (np.array([0.0, np.nan, 0.2]), "finite"),
])
def test_uniform_rate_refuses(times, what):
    with pytest.raises(InvalidInput, match=what):
        uniform_rate_hz(times, field="time_s")


# -- malformed ------------------------------------------------------------------------------

VALID = "time_s,a.x,a.y,a.z\n0,1,2,3\n0.1,4,5,6\n0.2,7,8,9\n"


@pytest.mark.parametrize("text, field", [
    (VALID.replace("time_s", "t"), "time_s"),
    (VALID.replace("a.z", "b.z"), "header"),
    (VALID.replace(",a.z", ""), "header"),
    (VALID.replace("5,", "5x,"), "row 2"),
    (VALID.replace("7,8,9", "7,8"), "row 3"),
    (VALID.replace("7,8,9", "7,8,9,10"), "row 3"),
    (VALID.replace("0.2,", "0.25,"), "time_s"),
    (VALID.replace("0.1,", ","), "time_s"),
    ("time_s,a.x,a.y,a.z\n0,1,2,3\n", "time_s"),  # one row: no rate
    ("time_s,a_deg,a_deg\n0,1,2\n1,3,4\n", "names"),
])
def test_malformed_names_file_and_field(tmp_path, text, field):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InvalidInput) as info:
        read_csv(path)
    assert str(path) in str(info.value)
    assert field in str(info.value)


@pytest.mark.parametrize("content", [
    b"", b"\n\n", b'{"time_s": [0, 1], "a.x": [1, 2]}', bytes(range(256)), VALID.encode()[:30],
])
def test_garbage_and_truncated_are_invalid_input(tmp_path, content):
    path = tmp_path / "g.csv"
    path.write_bytes(content)
    with pytest.raises(InvalidInput, match="g.csv"):
        read_csv(path)


def test_writer_refusals_leave_nothing(tmp_path):
    with pytest.raises(InvalidInput, match="names"):
        write_csv(tmp_path / "c.csv", motion().rename({"knee_r": "knee,r"}))
    with pytest.raises(InvalidInput, match="at least 2"):
        write_csv(tmp_path / "one.csv", motion(n=1))
    with pytest.raises(InvalidInput, match="Motion or Angles"):
        write_csv(tmp_path / "x.csv", np.zeros((3, 3)))  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []


# -- fuzz -----------------------------------------------------------------------------------

def _valid_bytes(data: Motion | Angles) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "v.csv"
        write_csv(path, data)
        return path.read_bytes()


@fuzz_settings
@given(mutated(_valid_bytes(motion(n=6))))
def test_fuzz_mutated_motion_csv(data):
    only_invalid_input(read_csv, data, ".csv")


@fuzz_settings
@given(mutated(_valid_bytes(angles(n=6))))
def test_fuzz_mutated_angles_csv(data):
    only_invalid_input(read_csv, data, ".csv")


@fuzz_settings
@given(st.binary(max_size=2000))
def test_fuzz_random_bytes_csv(data):
    only_invalid_input(read_csv, data, ".csv")
