"""Pressure-mat movies in the Tekscan ASCII export layout (``.asf`` / ``.csv``).

The layout (Tekscan I-Scan / F-Scan / walkway "ASCII movie" export) is a header of
``KEY value [unit]`` lines followed by one block per frame::

    DATA_TYPE MOVIE
    ROWS 44
    COLS 52
    ROW_SPACING 0.508 cm
    COL_SPACING 0.508 cm
    SENSEL_AREA 0.258064 cm2
    SECONDS_PER_FRAME 0.01
    START_FRAME 1
    END_FRAME 100
    UNITS KPa
    ASCII_DATA @@

    Frame 1
    0,0,0,...            (COLS comma-separated values, ROWS lines)

Variants read (seen in public readers and example files: tassos/tekscan-analysis
``readTekscan.m``, jiwooba/HSS-TAP ``parse_tekscan*.m``, titarenko/ASF examples):

* CR-LF or LF line ends, blank lines between frames, trailing commas on rows, lines
  of commas only (skipped);
* ``Frame N, timestamp T`` frame lines (the timestamp is ignored);
* comma-separated header and frame lines (``ROWS,44``, ``ROW_SPACING,0.508,cm``,
  ``Frame,1``) as a spreadsheet re-save produces;
* ``B`` for sensels outside the sensor outline (read as NaN; written for NaN);
* spacing units ``cm``, ``mm``, ``m``, ``in``/``inch``/``inches``; pressure units
  ``KPa``, ``Pa``, ``MPa``, ``PSI``, ``mmHg``, ``bar``, ``N/cm2``, ``kg/cm2`` and
  ``raw`` (uncalibrated counts: needs ``kpa_per_raw=``; a header without ``UNITS``
  is taken as raw);
* frame rate from ``SECONDS_PER_FRAME`` or, failing that, ``FRAME_RATE`` /
  ``FRAMES_PER_SECOND`` (Hz).

Time: Tekscan numbers frames from 1, frame 1 being the start of the recording, so an
export starting at ``START_FRAME`` s has ``t0_s = (s - 1) / rate_hz``.
"""

from __future__ import annotations

import io
import math
import os
import re
from pathlib import Path

import numpy as np

from gaitscope.data import Pressure
from gaitscope.errors import InvalidInput
from gaitscope.io._text import finite_number
from gaitscope.io.files import atomic_path, existing_file, length_scale, reading

__all__ = ["read_pressure_ascii", "read_pressure_header", "write_pressure_ascii",
           "PRESSURE_UNITS_KPA"]

_FORMAT = "Tekscan ASCII pressure"

#: kPa per unit, keyed by the lower-cased unit spelling.
PRESSURE_UNITS_KPA: dict[str, float] = {
    "kpa": 1.0, "pa": 1e-3, "mpa": 1e3, "psi": 6.894757293168361,
    "mmhg": 0.133322387415, "bar": 100.0, "mbar": 0.1,
    "n/cm2": 10.0, "n/cm^2": 10.0, "kg/cm2": 98.0665, "kgf/cm2": 98.0665,
}
_WRITE_SPELLING = {"kpa": "KPa", "pa": "Pa", "mpa": "MPa", "psi": "PSI", "mmhg": "mmHg",
                   "bar": "bar", "mbar": "mbar", "n/cm2": "N/cm2", "n/cm^2": "N/cm2",
                   "kg/cm2": "kg/cm2", "kgf/cm2": "kg/cm2"}
_LENGTH_ALIASES = {"inch": "in", "inches": "in", "in.": "in"}
_RATE_KEYS_HZ = ("FRAME_RATE", "FRAMES_PER_SECOND")
_FRAME_RE = re.compile(r"frame(?:\s+|\s*,\s*)(-?\d+)\b", re.IGNORECASE)
_KEY_RE = re.compile(r"([^\s,]+)(\s*,\s*|\s*)(.*)$")
_BLANK_RE = re.compile(r"(?<![^,\s])[Bb](?![^,\s])")


def read_pressure_header(path: str | os.PathLike[str]) -> dict[str, str]:
    """The header of a Tekscan ASCII file as ``{KEY: "value [unit]"}`` (keys upper-case).

    Keeps every key (``SENSITIVITY``, ``TIME``, ``SENSOR_TYPE``,
    ``NOISE_THRESHOLD`` ...) with its value as written.
    """
    p = existing_file(path, what="pressure file")
    with reading(p, _FORMAT):
        lines, body_at = _split(p)
        return _parse_header(lines[:body_at])


def read_pressure_ascii(path: str | os.PathLike[str], *, rate_hz: float | None = None,
                        pitch_m: float | tuple[float, float] | None = None,
                        kpa_per_raw: float | None = None) -> Pressure:
    """Read a Tekscan ASCII pressure movie.

    Parameters
    ----------
    path
        The exported text file.
    rate_hz
        Frame rate; overrides the header (required when the header has none).
    pitch_m
        Sensel spacing ``(row, col)`` or one number, metres; overrides
        ``ROW_SPACING`` / ``COL_SPACING`` (required when the header has none).
    kpa_per_raw
        Calibration for ``UNITS raw`` files (or files without ``UNITS``): kPa per
        raw count.  Ignored for calibrated units.

    Returns
    -------
    Pressure
        ``kpa`` of shape ``(frames, ROWS, COLS)``, ``pitch_m = (ROW_SPACING,
        COL_SPACING)``, ``t0_s = (START_FRAME - 1) / rate_hz``.

    Raises
    ------
    InvalidInput
        Naming the file and the key or ``Frame N``: missing/invalid header keys,
        unknown units, a frame with the wrong number of rows or a row with the wrong
        number of values, frame numbers that are not ``START_FRAME..END_FRAME``,
        non-numeric, infinite or negative values.
    """
    p = existing_file(path, what="pressure file")
    with reading(p, _FORMAT):
        lines, body_at = _split(p)
        header = _parse_header(lines[:body_at])
        n_rows = _whole(header, "ROWS", minimum=1)
        n_cols = _whole(header, "COLS", minimum=1)
        rate = _rate(header, rate_hz)
        pitch = _pitch(header, pitch_m, p)
        factor = _kpa_factor(header, kpa_per_raw)
        labels, values = _parse_body(lines[body_at:], n_rows, n_cols, header)
        start = labels[0]
        kpa = values * factor
        return Pressure(kpa=kpa, rate_hz=rate, pitch_m=pitch, t0_s=(start - 1) / rate)


def write_pressure_ascii(path: str | os.PathLike[str], pressure: Pressure, *,
                         units: str = "kPa", digits: int = 12) -> None:
    """Write a :class:`~gaitscope.data.Pressure` as a Tekscan ASCII movie, atomically.

    Spacings are written in cm, ``SECONDS_PER_FRAME`` as ``1 / rate_hz``,
    ``START_FRAME = t0_s * rate_hz + 1`` and NaN sensels as ``B``.

    Parameters
    ----------
    path
        Output file; its folder must exist.
    pressure
        The frames, shape ``(frames, rows, cols)`` kPa.
    units
        Pressure unit of the values (see :data:`PRESSURE_UNITS_KPA`; not ``raw``).
    digits
        Significant digits per value (``%.{digits}g``): reading back is exact to
        about ``5 * 10**-digits`` relative.

    Raises
    ------
    InvalidInput
        Unknown ``units``, ``digits`` outside 1..17, no frames, or a ``t0_s`` that is
        not a whole number of frame periods (Tekscan frame numbers are integers).
    """
    where = "write_pressure_ascii"
    key = str(units).strip().lower()
    if key not in PRESSURE_UNITS_KPA:
        raise InvalidInput(f"unknown pressure unit {units!r} (expected one of "
                           f"{', '.join(sorted(set(_WRITE_SPELLING.values())))})",
                           source=where, field="units")
    if not isinstance(digits, int) or not 1 <= digits <= 17:
        raise InvalidInput(f"expected an integer in 1..17, got {digits!r}", source=where,
                           field="digits")
    if not isinstance(pressure, Pressure):
        raise InvalidInput(f"expected a Pressure, got {type(pressure).__name__}",
                           source=where, field="pressure")
    n, n_rows, n_cols = pressure.kpa.shape
    if n == 0 or n_rows == 0 or n_cols == 0:
        raise InvalidInput(f"nothing to write: kpa has shape {pressure.kpa.shape}",
                           source=where, field="pressure")
    start_f = pressure.t0_s * pressure.rate_hz + 1
    start = round(start_f)
    if abs(start_f - start) > 1e-6:
        raise InvalidInput(f"t0_s = {pressure.t0_s!r} s is not a whole number of frames at "
                           f"{pressure.rate_hz:g} Hz", source=where, field="t0_s")
    row_cm, col_cm = (p * 100.0 for p in pressure.pitch_m)
    head = [
        "DATA_TYPE MOVIE",
        "VERSION gaitscope",
        f"ROWS {n_rows}",
        f"COLS {n_cols}",
        f"ROW_SPACING {row_cm!r} cm",
        f"COL_SPACING {col_cm!r} cm",
        f"SENSEL_AREA {row_cm * col_cm!r} cm2",
        f"SECONDS_PER_FRAME {1.0 / pressure.rate_hz!r}",
        f"START_FRAME {start}",
        f"END_FRAME {start + n - 1}",
        f"UNITS {_WRITE_SPELLING[key]}",
        "ASCII_DATA @@",
        "",
    ]
    values = pressure.kpa / PRESSURE_UNITS_KPA[key]
    row_fmt = ",".join([f"%.{digits}g"] * n_cols)
    has_nan = bool(np.isnan(values).any())
    out = io.StringIO()
    out.write("\n".join(head) + "\n")
    for i, frame in enumerate(values):
        text = "\n".join(row_fmt % tuple(r) for r in frame.tolist())
        if has_nan:
            text = text.replace("nan", "B")
        out.write(f"Frame {start + i}\n{text}\n\n")
    with atomic_path(path) as tmp:
        Path(tmp).write_text(out.getvalue(), encoding="ascii", newline="\n")


# --------------------------------------------------------------------------- helpers


def _split(path: Path) -> tuple[list[str], int]:
    """The file's lines (any line ending) and the index of the first ``Frame`` line."""
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    lines = text.splitlines()
    body_at = next((i for i, ln in enumerate(lines) if _FRAME_RE.match(ln.strip())),
                   len(lines))
    return lines, body_at


def _parse_header(lines: list[str]) -> dict[str, str]:
    """``{KEY: value}`` from ``KEY value`` lines; blank and comma-only lines skipped."""
    header: dict[str, str] = {}
    for line in lines:
        s = line.strip(" \t,")
        m = _KEY_RE.match(s)
        if m is None:
            continue
        key, sep, value = m.groups()
        if "," in sep:  # CSV-style header line: ROW_SPACING,0.508,cm
            value = " ".join(t.strip() for t in value.split(",") if t.strip())
        header[key.upper()] = value.strip()
    return header


def _number(header: dict[str, str], key: str) -> tuple[float, str]:
    """The leading number of a header value and the unit after it."""
    value, unit = (header[key].split(None, 1) + [""])[:2]
    return finite_number(value, key, shown=header[key]), unit.strip()


def _whole(header: dict[str, str], key: str, *, minimum: int | None = None) -> int:
    if key not in header:
        raise InvalidInput("missing from the header", field=key)
    value = (header[key].split(None, 1) + [""])[0]
    try:
        n = int(value)
    except ValueError:
        raise InvalidInput(f"expected a whole number, got {header[key]!r}", field=key) from None
    if minimum is not None and n < minimum:
        raise InvalidInput(f"must be ≥ {minimum}, got {n}", field=key)
    return n


def _positive(x: object, key: str) -> float:
    """``x`` as a finite float > 0, else :class:`InvalidInput` naming ``key``."""
    try:
        f = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {x!r}", field=key) from None
    if not (math.isfinite(f) and f > 0):
        raise InvalidInput(f"must be finite and > 0, got {f!r}", field=key)
    return f


def _rate(header: dict[str, str], rate_hz: float | None) -> float:
    if rate_hz is not None:
        return _positive(rate_hz, "rate_hz")
    if "SECONDS_PER_FRAME" in header:
        return 1.0 / _positive(_number(header, "SECONDS_PER_FRAME")[0], "SECONDS_PER_FRAME")
    for key in _RATE_KEYS_HZ:
        if key in header:
            return _positive(_number(header, key)[0], key)
    raise InvalidInput("no frame rate in the header (SECONDS_PER_FRAME, FRAME_RATE or "
                       "FRAMES_PER_SECOND); pass rate_hz=", field="SECONDS_PER_FRAME")


def _spacing(header: dict[str, str], key: str, source: Path) -> float:
    x, unit = _number(header, key)
    if not unit:
        raise InvalidInput(f"spacing {header[key]!r} has no unit (cm, mm, in)", field=key)
    unit = _LENGTH_ALIASES.get(unit.lower(), unit)
    return _positive(x, key) * length_scale(unit, source=source, field=key)


def _pitch(header: dict[str, str], pitch_m: float | tuple[float, float] | None,
           source: Path) -> float | tuple[float, float]:
    if pitch_m is not None:
        return pitch_m  # validated by Pressure
    have = [k for k in ("ROW_SPACING", "COL_SPACING") if k in header]
    if not have:
        raise InvalidInput("no sensel spacing in the header (ROW_SPACING, COL_SPACING); "
                           "pass pitch_m=", field="ROW_SPACING")
    row = _spacing(header, have[0], source)
    col = _spacing(header, have[-1], source)
    return (row, col)


def _kpa_factor(header: dict[str, str], kpa_per_raw: float | None) -> float:
    unit = header.get("UNITS", "raw").strip()
    key = unit.lower()
    if key == "raw" or key == "":
        if kpa_per_raw is None:
            raise InvalidInput("values are uncalibrated raw counts; pass kpa_per_raw= to "
                               "convert them to kPa", field="UNITS")
        return _positive(kpa_per_raw, "kpa_per_raw")
    if key not in PRESSURE_UNITS_KPA:
        raise InvalidInput(f"unknown pressure unit {unit!r} (expected KPa, Pa, MPa, PSI, "
                           "mmHg, bar, N/cm2, kg/cm2 or raw)", field="UNITS")
    return PRESSURE_UNITS_KPA[key]


def _parse_body(lines: list[str], n_rows: int, n_cols: int,
                header: dict[str, str]) -> tuple[list[int], np.ndarray]:
    """Frame numbers and values ``(frames, n_rows, n_cols)`` (file units) of the body."""
    labels: list[int] = []
    starts: list[int] = []
    rows: list[str] = []
    for line in lines:
        s = line.strip()
        if not s:
            continue
        if s[0] in "Ff":
            m = _FRAME_RE.match(s)
            if m:
                labels.append(int(m.group(1)))
                starts.append(len(rows))
                continue
        s = s.rstrip(", \t")
        if s:
            rows.append(s)
    if not labels:
        raise InvalidInput("no 'Frame N' blocks after the header", field="Frame")
    _check_frame_numbers(labels, header)
    bounds = np.asarray(starts + [len(rows)])
    per_frame = np.diff(bounds)
    bad = np.flatnonzero(per_frame != n_rows)
    if bad.size:
        i = int(bad[0])
        raise InvalidInput(f"has {per_frame[i]} rows, expected ROWS = {n_rows}",
                           field=f"Frame {labels[i]}")
    rows = [_blanks_to_nan(r) if "B" in r or "b" in r else r for r in rows]
    try:  # a list of lines parses faster than a StringIO
        flat = np.loadtxt(rows, delimiter=",", dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        _locate_bad_row(rows, n_rows, n_cols, labels)
        raise
    if flat.shape[1] != n_cols:
        _locate_bad_row(rows, n_rows, n_cols, labels)
        raise InvalidInput(f"rows have {flat.shape[1]} values, expected COLS = {n_cols}",
                           field="COLS")
    values = flat.reshape(len(labels), n_rows, n_cols)
    bad_mask = np.isinf(values) | (values < 0)
    if bad_mask.any():
        f, r, c = (int(v) for v in np.argwhere(bad_mask)[0])
        raise InvalidInput(f"row {r + 1}, column {c + 1}: pressure must be finite and ≥ 0, "
                           f"got {values[f, r, c]!r}", field=f"Frame {labels[f]}")
    return labels, values


def _blanks_to_nan(row: str) -> str:
    """Replace the ``B`` / ``b`` tokens of one comma-separated row by ``nan``."""
    t = f",{row},"
    for token in (",B,", ",b,"):  # twice: neighbouring tokens share a comma
        t = t.replace(token, ",nan,").replace(token, ",nan,")
    if "B" in t or "b" in t:  # tokens with spaces around them: the slower regex
        t = _BLANK_RE.sub("nan", t)
    return t[1:-1]


def _check_frame_numbers(labels: list[int], header: dict[str, str]) -> None:
    start = _whole(header, "START_FRAME") if "START_FRAME" in header else labels[0]
    end = _whole(header, "END_FRAME") if "END_FRAME" in header else labels[-1]
    expected = end - start + 1
    if len(labels) != expected:
        raise InvalidInput(f"the header promises {expected} frames (START_FRAME {start} .. "
                           f"END_FRAME {end}) but the file holds {len(labels)}",
                           field="END_FRAME")
    got = np.asarray(labels)
    bad = np.flatnonzero(got != start + np.arange(len(labels)))
    if bad.size:
        i = int(bad[0])
        raise InvalidInput(f"expected Frame {start + i} here (frames must run "
                           f"START_FRAME..END_FRAME in order)", field=f"Frame {labels[i]}")


def _locate_bad_row(rows: list[str], n_rows: int, n_cols: int, labels: list[int]) -> None:
    """Raise :class:`InvalidInput` naming the first ragged row or unreadable value.

    Only called once the fast vectorised parse has failed.
    """
    counts = np.fromiter((r.count(",") for r in rows), dtype=np.int64, count=len(rows)) + 1
    bad = np.flatnonzero(counts != n_cols)
    if bad.size:
        j = int(bad[0])
        raise InvalidInput(f"row {j % n_rows + 1} has {counts[j]} values, expected "
                           f"COLS = {n_cols}", field=f"Frame {labels[j // n_rows]}")
    for j, row in enumerate(rows):
        for c, token in enumerate(row.split(",")):
            try:
                float(token)
            except ValueError:
                raise InvalidInput(f"row {j % n_rows + 1}, column {c + 1}: not a number: "
                                   f"{token.strip()[:40]!r}",
                                   field=f"Frame {labels[j // n_rows]}") from None
