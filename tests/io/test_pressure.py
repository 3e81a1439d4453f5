"""Tekscan ASCII pressure movies: the layout, its common variants, errors and round trips."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Pressure
from gaitscope.errors import InvalidInput
from gaitscope.io.pressure import (
    PRESSURE_UNITS_KPA,
    read_pressure_ascii,
    read_pressure_header,
    write_pressure_ascii,
)
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

# frame f (0-based), row r, col c holds 100*f + 10*r + c (+ 0.5 in odd columns)
ROWS, COLS, FRAMES = 3, 4, 3


def _truth(frames: int = FRAMES) -> np.ndarray:
    f, r, c = np.meshgrid(np.arange(frames), np.arange(ROWS), np.arange(COLS), indexing="ij")
    return 100.0 * f + 10 * r + c + 0.5 * (c % 2)


def _tekscan_text(*, eol: str = "\n", units: str = "KPa", spacing: str = "0.508 cm",
                  rate_line: str | None = "SECONDS_PER_FRAME 0.01", start: int = 1,
                  frames: int = FRAMES, end: int | None = None, trailing_comma: bool = False,
                  frame_suffix: str = "", blank_between: bool = True,
                  values: np.ndarray | None = None) -> str:
    v = _truth(frames) if values is None else values
    head = [
        "DATA_TYPE MOVIE",
        "VERSION Tekscan Pressure Measurement System 7.00-22I",
        "SENSOR_TYPE 3150",
        f"ROWS {ROWS}",
        f"COLS {COLS}",
        f"ROW_SPACING {spacing}",
        f"COL_SPACING {spacing}",
        "SENSEL_AREA 0.258064 cm2",
        "NOISE_THRESHOLD 3",
        *([rate_line] if rate_line else []),
        "TIME Thursday, August 19, 2010 11:09:28 AM",
        "SENSITIVITY Default",
        f"START_FRAME {start}",
        f"END_FRAME {start + frames - 1 if end is None else end}",
        f"UNITS {units}",
        "ASCII_DATA @@",
        "",
    ]
    body = []
    for i, frame in enumerate(v):
        body.append(f"Frame {start + i}{frame_suffix}")
        for row in frame:
            body.append(",".join(f"{x:g}" for x in row) + ("," if trailing_comma else ""))
        if blank_between:
            body.append("")
    return eol.join(head + body) + eol


def _write(tmp_path, text: str, name: str = "walk.asf"):
    p = tmp_path / name
    p.write_bytes(text.encode("ascii"))
    return p


# ------------------------------------------------------------------ reading


def test_reads_the_basic_layout(tmp_path):
    pr = read_pressure_ascii(_write(tmp_path, _tekscan_text()))
    assert isinstance(pr, Pressure)
    np.testing.assert_array_equal(pr.kpa, _truth())
    assert pr.rate_hz == pytest.approx(100.0, rel=1e-12)
    assert pr.pitch_m == pytest.approx((0.00508, 0.00508), rel=1e-12)
    assert pr.t0_s == 0.0
    assert pr.shape == (ROWS, COLS) and pr.n_frames == FRAMES


@pytest.mark.parametrize("variant", [
    dict(eol="\r\n"),
    dict(trailing_comma=True),
    dict(blank_between=False),
    dict(frame_suffix=", timestamp 728"),
    dict(eol="\r\n", trailing_comma=True, frame_suffix=", timestamp 10"),
])
def test_common_variants_give_the_same_values(tmp_path, variant):
    pr = read_pressure_ascii(_write(tmp_path, _tekscan_text(**variant)))
    np.testing.assert_array_equal(pr.kpa, _truth())


def test_comma_separated_header_lines(tmp_path):
    lines = []
    for ln in _tekscan_text().split("\n"):
        if ln and not ln[0].isdigit() and not ln.startswith(("TIME", "Frame")):
            ln = ",".join(ln.split()) + ","
        lines.append(ln.replace("Frame ", "Frame,"))
    text = "\n".join(lines)
    assert "ROW_SPACING,0.508,cm," in text and "Frame,2" in text
    pr = read_pressure_ascii(_write(tmp_path, text))
    np.testing.assert_array_equal(pr.kpa, _truth())
    assert pr.pitch_m == pytest.approx((0.00508, 0.00508), rel=1e-12)
    assert read_pressure_header(_write(tmp_path, text))["UNITS"] == "KPa"


def test_comma_only_and_extra_blank_lines_are_skipped(tmp_path):
    text = _tekscan_text().replace("ASCII_DATA @@\n", "ASCII_DATA @@\n,,,,\n\n\n")
    text = text.replace("\nFrame 2", "\n\n\n,,,,\nFrame 2")
    np.testing.assert_array_equal(read_pressure_ascii(_write(tmp_path, text)).kpa, _truth())


@pytest.mark.parametrize(("units", "kpa_per_unit"), [
    ("KPa", 1.0), ("kPa", 1.0), ("MPa", 1000.0), ("PSI", 6.894757293168361),
    ("mmHg", 0.133322387415), ("Pa", 1e-3), ("N/cm2", 10.0),
])
def test_pressure_units_become_kpa(tmp_path, units, kpa_per_unit):
    pr = read_pressure_ascii(_write(tmp_path, _tekscan_text(units=units)))
    np.testing.assert_allclose(pr.kpa, _truth() * kpa_per_unit, rtol=1e-15)


def test_raw_units_need_a_calibration(tmp_path):
    p = _write(tmp_path, _tekscan_text(units="raw"))
    with pytest.raises(InvalidInput, match="kpa_per_raw") as e:
        read_pressure_ascii(p)
    assert e.value.field == "UNITS" and str(p) in str(e.value)
    pr = read_pressure_ascii(p, kpa_per_raw=2.5)
    np.testing.assert_allclose(pr.kpa, _truth() * 2.5, rtol=1e-15)


def test_unknown_pressure_unit(tmp_path):
    with pytest.raises(InvalidInput, match="unknown pressure unit 'N'"):
        read_pressure_ascii(_write(tmp_path, _tekscan_text(units="N")))


@pytest.mark.parametrize(("spacing", "metres"), [
    ("0.508 cm", 0.00508), ("5.08 mm", 0.00508), ("0.2 inches", 0.00508),
    ("0.025 inches", 0.000635), ("0.2 in", 0.00508), ("0.01 m", 0.01),
])
def test_spacing_units(tmp_path, spacing, metres):
    pr = read_pressure_ascii(_write(tmp_path, _tekscan_text(spacing=spacing)))
    assert pr.pitch_m == pytest.approx((metres, metres), rel=1e-12)


def test_spacing_without_unit_or_missing(tmp_path):
    with pytest.raises(InvalidInput, match="no unit") as e:
        read_pressure_ascii(_write(tmp_path, _tekscan_text(spacing="0.508")))
    assert e.value.field == "ROW_SPACING"
    text = "\n".join(ln for ln in _tekscan_text().split("\n") if "_SPACING" not in ln)
    p = _write(tmp_path, text)
    with pytest.raises(InvalidInput, match="pitch_m="):
        read_pressure_ascii(p)
    assert read_pressure_ascii(p, pitch_m=0.005).pitch_m == (0.005, 0.005)


def test_frame_rate_keys_and_override(tmp_path):
    p = _write(tmp_path, _tekscan_text(rate_line=None))
    with pytest.raises(InvalidInput, match="rate_hz=") as e:
        read_pressure_ascii(p)
    assert e.value.field == "SECONDS_PER_FRAME" and str(p) in str(e.value)
    assert read_pressure_ascii(p, rate_hz=50).rate_hz == 50.0
    p2 = _write(tmp_path, _tekscan_text(rate_line="FRAME_RATE 120"), "b.asf")
    assert read_pressure_ascii(p2).rate_hz == 120.0
    # an explicit rate wins over the header
    assert read_pressure_ascii(_write(tmp_path, _tekscan_text(), "c.asf"), rate_hz=25).rate_hz == 25


def test_t0_from_start_frame(tmp_path):
    # Tekscan frame 1 is the start of the recording: frame 101 at 100 Hz is t = 1 s
    pr = read_pressure_ascii(_write(tmp_path, _tekscan_text(start=101)))
    assert pr.t0_s == pytest.approx(1.0, abs=1e-12)
    assert pr.times_s[-1] == pytest.approx(1.02, abs=1e-12)


def test_blank_sensels_are_nan(tmp_path):
    text = _tekscan_text().replace("\nFrame 1\n0,1.5,2,3.5\n", "\nFrame 1\nB,1.5,b,3.5\n", 1)
    pr = read_pressure_ascii(_write(tmp_path, text))
    assert np.isnan(pr.kpa[0, 0, [0, 2]]).all()
    assert np.isnan(pr.kpa).sum() == 2 and pr.kpa[0, 0, 1] == 1.5


def test_header_keeps_every_key(tmp_path):
    h = read_pressure_header(_write(tmp_path, _tekscan_text()))
    assert h["ROWS"] == "3" and h["ROW_SPACING"] == "0.508 cm"
    assert h["SENSITIVITY"] == "Default" and h["TIME"].startswith("Thursday, August 19")
    assert h["ASCII_DATA"] == "@@" and "FRAME" not in h


# ------------------------------------------------------------------ errors


def _error(tmp_path, text: str) -> InvalidInput:
    p = _write(tmp_path, text, "bad.asf")
    with pytest.raises(InvalidInput) as e:
        read_pressure_ascii(p)
    assert str(p) in str(e.value)
    return e.value


def test_ragged_row_names_frame_and_row(tmp_path):
    lines = _tekscan_text().split("\n")
    i = lines.index("Frame 2") + 3
    lines[i] = lines[i].rsplit(",", 1)[0]
    err = _error(tmp_path, "\n".join(lines))
    assert err.field == "Frame 2" and "row 3 has 3 values, expected COLS = 4" in err.message


def test_frame_with_missing_row(tmp_path):
    lines = _tekscan_text().split("\n")
    del lines[lines.index("Frame 3") + 1]
    err = _error(tmp_path, "\n".join(lines))
    assert err.field == "Frame 3" and "has 2 rows, expected ROWS = 3" in err.message


def test_frame_count_must_match_start_end(tmp_path):
    err = _error(tmp_path, _tekscan_text(end=10))
    assert err.field == "END_FRAME" and "promises 10 frames" in err.message


def test_frame_numbers_must_be_consecutive(tmp_path):
    err = _error(tmp_path, _tekscan_text().replace("Frame 2\n", "Frame 5\n"))
    assert err.field == "Frame 5" and "expected Frame 2" in err.message


def test_non_numeric_value_names_frame_row_and_column(tmp_path):
    err = _error(tmp_path, _tekscan_text().replace("\n200,", "\n2x0,"))
    assert err.field == "Frame 3" and "row 1, column 1: not a number: '2x0'" in err.message


def test_negative_value_is_rejected(tmp_path):
    err = _error(tmp_path, _tekscan_text().replace("\n110,", "\n-110,"))
    assert err.field == "Frame 2" and "≥ 0" in err.message


@pytest.mark.parametrize(("old", "new", "field"), [
    ("ROWS 3", "ROWS three", "ROWS"),
    ("COLS 4", "", "COLS"),
    ("ROWS 3", "ROWS 0", "ROWS"),
    ("SECONDS_PER_FRAME 0.01", "SECONDS_PER_FRAME 0", "SECONDS_PER_FRAME"),
    ("SECONDS_PER_FRAME 0.01", "SECONDS_PER_FRAME fast", "SECONDS_PER_FRAME"),
    ("START_FRAME 1", "START_FRAME 1.5", "START_FRAME"),
])
def test_bad_header_values_name_the_key(tmp_path, old, new, field):
    assert _error(tmp_path, _tekscan_text().replace(old, new)).field == field


def test_no_frames(tmp_path):
    text = _tekscan_text().split("Frame 1")[0]
    assert _error(tmp_path, text).field == "Frame"


def test_missing_file(tmp_path):
    with pytest.raises(InvalidInput, match="does not exist"):
        read_pressure_ascii(tmp_path / "none.asf")


# ------------------------------------------------------------------ writing


def _random_pressure(seed: int = 0, frames: int = 7) -> Pressure:
    rng = np.random.default_rng(seed)
    kpa = rng.uniform(0, 800, size=(frames, 5, 6)) ** rng.uniform(0.5, 1.5)
    kpa[rng.random(kpa.shape) < 0.3] = 0.0
    kpa[:, 0, 0] = np.nan
    return Pressure(kpa=kpa, rate_hz=120.0, pitch_m=(0.00762, 0.00508), t0_s=25 / 120.0)


@pytest.mark.parametrize("units", ["kPa", "MPa", "PSI", "mmHg"])
def test_write_read_round_trip(tmp_path, units):
    pr = _random_pressure()
    p = tmp_path / "out.asf"
    write_pressure_ascii(p, pr, units=units)
    back = read_pressure_ascii(p)
    np.testing.assert_allclose(back.kpa, pr.kpa, rtol=1e-9, atol=0)
    assert np.array_equal(np.isnan(back.kpa), np.isnan(pr.kpa))
    assert back.rate_hz == pytest.approx(pr.rate_hz, rel=1e-12)
    assert back.pitch_m == pytest.approx(pr.pitch_m, rel=1e-12)
    assert back.t0_s == pytest.approx(pr.t0_s, abs=1e-12)
    h = read_pressure_header(p)
    assert h["START_FRAME"] == "26" and h["END_FRAME"] == "32" and h["ROWS"] == "5"


def test_written_precision_controls_error(tmp_path):
    pr = _random_pressure(1)
    p = tmp_path / "out.asf"
    write_pressure_ascii(p, pr, digits=4)
    back = read_pressure_ascii(p)
    np.testing.assert_allclose(back.kpa, pr.kpa, rtol=5.1e-4, atol=0)
    assert not np.allclose(back.kpa, pr.kpa, rtol=1e-9, atol=0, equal_nan=True)


def test_written_file_is_plain_tekscan(tmp_path):
    pr = Pressure(kpa=np.arange(24.0).reshape(2, 3, 4), rate_hz=100, pitch_m=0.00508)
    p = tmp_path / "out.asf"
    write_pressure_ascii(p, pr)
    lines = p.read_text().split("\n")
    assert "ROW_SPACING 0.508 cm" in lines and "SECONDS_PER_FRAME 0.01" in lines
    assert "UNITS KPa" in lines and "START_FRAME 1" in lines
    i = lines.index("Frame 1")
    assert lines[i + 1:i + 4] == ["0,1,2,3", "4,5,6,7", "8,9,10,11"]


def test_writer_rejects_without_leaving_files(tmp_path):
    pr = Pressure(kpa=np.zeros((2, 2, 2)), rate_hz=100, pitch_m=0.005, t0_s=0.0015)
    with pytest.raises(InvalidInput, match="whole number of frames"):
        write_pressure_ascii(tmp_path / "a.asf", pr)
    ok = Pressure(kpa=np.zeros((2, 2, 2)), rate_hz=100, pitch_m=0.005)
    with pytest.raises(InvalidInput, match="unknown pressure unit"):
        write_pressure_ascii(tmp_path / "a.asf", ok, units="raw")
    with pytest.raises(InvalidInput, match="digits"):
        write_pressure_ascii(tmp_path / "a.asf", ok, digits=0)
    assert list(tmp_path.iterdir()) == []


def test_unit_table_is_consistent():
    assert PRESSURE_UNITS_KPA["psi"] == pytest.approx(6.894757, rel=1e-7)
    assert PRESSURE_UNITS_KPA["mmhg"] * 760 == pytest.approx(101.325, rel=1e-6)


# ------------------------------------------------------------------ robustness


@fuzz_settings
@given(data=st.data())
def test_fuzz_mutated_file_only_invalid_input(data):
    valid = _tekscan_text(eol="\r\n", trailing_comma=True).encode()
    only_invalid_input(read_pressure_ascii, data.draw(mutated(valid)), ".asf")


@fuzz_settings
@given(blob=st.binary(max_size=1024), with_header=st.booleans())
def test_fuzz_random_bytes_only_invalid_input(blob, with_header):
    prefix = _tekscan_text().split("Frame 2")[0].encode() if with_header else b""
    only_invalid_input(read_pressure_ascii, prefix + blob, ".asf")


@fuzz_settings
@given(data=st.data())
def test_fuzz_mutated_header_only_invalid_input(data):
    only_invalid_input(read_pressure_header,
                       data.draw(mutated(_tekscan_text().encode())), ".asf")
