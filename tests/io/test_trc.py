"""TRC marker files: real OpenSim / OpenCap files, round trips, quirks, malformed input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Motion
from gaitscope.errors import InvalidInput
from gaitscope.io.trc import read_trc, write_trc
from tests.conftest import shared_file
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

# file, frames, markers, metres per file unit, first and last marker names
REAL = [
    (("opensim", "subject01_static.trc"), 300, 49, 1e-3, "R.ASIS", "Top.Head"),
    (("opensim", "subject01_walk1.trc"), 151, 41, 1e-3, "R.ASIS", "Top.Head"),
    (("opencap", "walk.trc"), 222, 63, 1.0, "Neck", "L_mwrist_study"),
]


def raw_row(path: Path, row: int) -> list[str]:
    """Cells of data row ``row`` (1-based), parsed independently of the reader."""
    lines = path.read_text().splitlines()
    assert lines[5].strip() == ""  # both sources: 5 header lines, then one blank line
    return lines[5 + row].split("\t")


def synthetic(n: int = 6, rate: float = 100.0, t0: float = 0.2) -> Motion:
    rng = np.random.default_rng(7)
    pos = rng.normal(0.0, 0.8, (n, 4, 3))
    pos[n // 2, 1] = np.nan  # a missing marker
    pos[n - 1, 3, 2] = np.nan  # a single missing coordinate
    return Motion(pos, ("R.ASIS", "L.ASIS", "V Sacral", "toe_r"), rate_hz=rate, t0_s=t0)


# -- real files -----------------------------------------------------------------------------

@pytest.mark.parametrize("parts, frames, markers, unit_m, first, last", REAL)
def test_real_file_counts_rate_and_values(parts, frames, markers, unit_m, first, last):
    path = shared_file(*parts)
    m = read_trc(path)
    assert (m.n_frames, m.n_points) == (frames, markers)
    assert m.rate_hz == 60.0
    assert m.t0_s == 0.0
    assert (m.names[0], m.names[-1]) == (first, last)
    assert not np.isnan(m.positions).any()  # these files have no gaps
    # spot checks against the raw text, converted to metres by hand (exact to 1e-12 m)
    for row, marker in [(10, 3), (1, 1), (frames // 2, markers - 5), (frames, markers)]:
        cells = raw_row(path, row)
        assert int(cells[0]) == row
        xyz = [float(c) * unit_m for c in cells[2 + 3 * (marker - 1): 2 + 3 * marker]]
        np.testing.assert_allclose(m.positions[row - 1, marker - 1], xyz, rtol=0, atol=1e-12)
    # the printed Time column (3 decimals in OpenSim, 7 in OpenCap) is on the 60 Hz grid
    last_time = float(raw_row(path, frames)[1])
    assert abs(m.times_s[-1] - last_time) <= 5e-4


def test_real_names_keep_dots_and_case():
    m = read_trc(shared_file("opencap", "walk.trc"))
    assert "r.ASIS_study" in m.names and "L.PSIS_study" in m.names
    assert len(set(m.names)) == 63


@pytest.mark.parametrize("units", ["mm", "m"])
@pytest.mark.parametrize("parts", [REAL[1][0], REAL[2][0]])
def test_real_round_trip_within_1e_9_m(tmp_path, parts, units):
    original = read_trc(shared_file(*parts))
    pos = np.array(original.positions)
    pos[10:20, 4] = np.nan  # a gap, to round-trip NaN positions too
    pos[33, 0, 1] = np.nan
    m = Motion(pos, original.names, rate_hz=original.rate_hz, t0_s=original.t0_s)
    out = tmp_path / f"out_{units}.trc"
    write_trc(out, m, units=units)
    back = read_trc(out)
    assert back.names == m.names
    assert back.rate_hz == m.rate_hz and back.t0_s == m.t0_s
    np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(pos))
    np.testing.assert_allclose(back.positions, pos, rtol=0, atol=1e-9, equal_nan=True)


def test_synthetic_round_trip_with_nans_and_odd_rate(tmp_path):
    m = synthetic(n=40, rate=60000 / 1001, t0=12.345)
    for units in ("mm", "cm", "m"):
        write_trc(tmp_path / "s.trc", m, units=units)
        back = read_trc(tmp_path / "s.trc")
        assert back.rate_hz == m.rate_hz  # DataRate is written exactly (repr)
        assert back.t0_s == pytest.approx(m.t0_s, rel=1e-11)
        np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(m.positions))
        np.testing.assert_allclose(back.positions, m.positions, rtol=1e-11, atol=1e-15,
                                   equal_nan=True)


def test_written_layout(tmp_path):
    write_trc(tmp_path / "w.trc", synthetic(n=3), units="mm")
    lines = (tmp_path / "w.trc").read_text().split("\n")
    assert lines[0] == "PathFileType\t4\t(X/Y/Z)\tw.trc"
    assert lines[2].split("\t") == ["100.0", "100.0", "3", "4", "mm", "100.0", "1", "3"]
    assert lines[3].split("\t")[:6] == ["Frame#", "Time", "R.ASIS", "", "", "L.ASIS"]
    assert lines[4].split("\t")[:5] == ["", "", "X1", "Y1", "Z1"]
    assert lines[5] == ""
    assert lines[6].split("\t")[:2] == ["1", "0.2"]


def test_empty_motion_round_trip(tmp_path):
    m = Motion(np.zeros((0, 2, 3)), ("a", "b"), rate_hz=50.0)
    write_trc(tmp_path / "e.trc", m)
    back = read_trc(tmp_path / "e.trc")
    assert (back.n_frames, back.names, back.rate_hz) == (0, ("a", "b"), 50.0)


# -- tolerated quirks ---------------------------------------------------------------------

QUIRKY = (
    "PathFileType  4\t(X/Y/Z) C:\\data\\q.trc\r\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\r\n"
    "50.0  50.0  4  2  cm\t\t\r\n"
    "Frame#\tTime\tA.1\t\tB\t\t\t\t\r\n"  # too few tabs after A.1, too many after B
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\r\n"
    "1\t1.000\t1\t2\t3\t4\t5\t6\t\t\r\n"  # trailing tabs
    "2\t1.020\t\t\t\t4.5\t5.5\t6.5\r\n"  # A missing (empty cells)
    "\r\n"  # stray blank line
    "3\t1.040\t1.5\t2.5\t3.5\r\n"  # short row: B missing
    "4\t1.060\t 7 \t8\t9\t10\t11\t12\r\n"
)


def test_quirky_file_is_read(tmp_path):
    path = tmp_path / "q.trc"
    path.write_bytes(QUIRKY.encode())
    m = read_trc(path)
    assert m.names == ("A.1", "B")
    assert (m.rate_hz, m.t0_s) == (50.0, 1.0)
    expected = np.array([
        [[1, 2, 3], [4, 5, 6]],
        [[np.nan] * 3, [4.5, 5.5, 6.5]],
        [[1.5, 2.5, 3.5], [np.nan] * 3],
        [[7, 8, 9], [10, 11, 12]],
    ]) * 0.01
    np.testing.assert_allclose(m.positions, expected, rtol=1e-15, equal_nan=True)


# -- malformed ------------------------------------------------------------------------------

def _valid_text() -> str:
    return QUIRKY.replace("\r\n", "\n")


@pytest.mark.parametrize("edit, field", [
    (lambda s: s.replace("  4  2  cm", "  4  3  cm"), "NumMarkers"),
    (lambda s: s.replace("  4  2  cm", "  5  2  cm"), "NumFrames"),
    (lambda s: s.replace("  4  2  cm", "  4.5  2  cm"), "NumFrames"),
    (lambda s: s.replace("50.0  50.0", "fast  50.0"), "DataRate"),
    (lambda s: s.replace("50.0  50.0", "0  50.0"), "DataRate"),
    (lambda s: s.replace("50.0  50.0", "60.0  50.0"), "DataRate"),  # Time is at 50 Hz
    (lambda s: s.replace("\tUnits", "").replace("  cm", ""), "Units"),
    (lambda s: s.replace("  cm", "  furlong"), "Units"),
    (lambda s: s.replace("4.5\t", "4.5x\t"), "row 2"),
    (lambda s: s.replace("3\t1.040", "3\t"), "row 3"),
    (lambda s: s.replace("11\t12", "11\t12\t13"), "row 4"),
    (lambda s: s.replace("PathFileType", "PathType"), "PathFileType"),
])
def test_malformed_names_file_and_field(tmp_path, edit, field):
    path = tmp_path / "bad.trc"
    path.write_text(edit(_valid_text()))
    with pytest.raises(InvalidInput) as info:
        read_trc(path)
    assert str(path) in str(info.value)
    assert field in str(info.value)


@pytest.mark.parametrize("content", [
    b"", b'{"frames": [1, 2, 3], "markers": null}', b"\x00\xff" * 50,
    _valid_text().encode()[:60], _valid_text().encode()[:200],
])
def test_garbage_and_truncated_are_invalid_input(tmp_path, content):
    path = tmp_path / "g.trc"
    path.write_bytes(content)
    with pytest.raises(InvalidInput, match="g.trc"):
        read_trc(path)


def test_missing_file(tmp_path):
    with pytest.raises(InvalidInput, match="does not exist"):
        read_trc(tmp_path / "nope.trc")


def test_writer_refuses_bad_input_and_leaves_nothing(tmp_path):
    m = synthetic()
    with pytest.raises(InvalidInput, match="units"):
        write_trc(tmp_path / "u.trc", m, units="furlong")
    with pytest.raises(InvalidInput, match="names"):
        write_trc(tmp_path / "n.trc", m.rename({"toe_r": "toe\tr"}))
    with pytest.raises(InvalidInput, match="Motion"):
        write_trc(tmp_path / "t.trc", np.zeros((2, 1, 3)))  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="folder"):
        write_trc(tmp_path / "no" / "such.trc", m)
    assert list(tmp_path.iterdir()) == []


# -- fuzz -----------------------------------------------------------------------------------

def _valid_bytes() -> bytes:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "v.trc"
        write_trc(path, synthetic(n=5))
        return path.read_bytes()


VALID = _valid_bytes()


@fuzz_settings
@given(mutated(VALID))
def test_fuzz_mutated_trc(data):
    only_invalid_input(read_trc, data, ".trc")


@fuzz_settings
@given(mutated(_valid_text().encode()))
def test_fuzz_mutated_quirky_trc(data):
    only_invalid_input(read_trc, data, ".trc")


@fuzz_settings
@given(st.binary(max_size=2000))
def test_fuzz_random_bytes_trc(data):
    only_invalid_input(read_trc, data, ".trc")
