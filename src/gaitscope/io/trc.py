"""OpenSim / Motion Analysis TRC marker files.

Layout (tab-separated)::

    PathFileType  4  (X/Y/Z)  walk.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  ...
    60.00     60.00       151        41          mm     60.00         1                   ...
    Frame#  Time  R.ASIS  <tab>  <tab>  L.ASIS  ...
                  X1  Y1  Z1  X2  Y2  Z2  ...
    <optional blank line>
    1  0.000  617.2  1055.3  170.8  ...

What the reader tolerates, as real files do it: blanks instead of a tab on the first
line (OpenCap), header keys in any order, the values row split by blanks, trailing
tabs, ``\\r\\n`` line ends, marker-name rows with extra or missing tabs between names,
blank lines, empty cells (NaN) and data rows cut short (NaN-padded).  What it
refuses (:class:`~gaitscope.errors.InvalidInput` naming the file and the field): a
missing or non-numeric header value, ``NumMarkers`` different from the names listed,
``NumFrames`` different from the data rows, a row longer than ``2 + 3 * NumMarkers``
cells, a cell that is not a number, an empty Time, a Time column that disagrees with
``DataRate``, an unknown ``Units``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from gaitscope.data import Motion
from gaitscope.errors import InvalidInput
from gaitscope.io._text import (
    cells_to_floats,
    check_names,
    data_lines,
    finite_number,
    format_rows,
    grid_deviation,
    grid_tolerance,
    print_resolution,
    read_text,
    text_lines,
    write_lines,
)
from gaitscope.io.files import length_scale, reading

__all__ = ["read_trc", "write_trc"]

_FMT = "TRC"
_KEYS = ("DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units", "OrigDataRate",
         "OrigDataStartFrame", "OrigNumFrames")
_VALUE_FMT = "%.12g"


def read_trc(path: str | os.PathLike[str]) -> Motion:
    """Read a TRC marker file.

    The rate is ``DataRate``, not the Time column: TRC writers print Time rounded
    (OpenSim's examples: three decimals, ``0.017`` for 1/60 s), so a rate estimated
    from it would be off by up to ~1e-3 s / duration, while ``DataRate`` is the rate
    the system was set to.  The Time column is still checked against it: every
    time must lie within 0.1 frame period (or its printed rounding, up to 0.4) of
    ``t0_s + i / DataRate``, otherwise the file is refused (field ``DataRate``),
    since then the rate, the times or a dropped frame is wrong.  ``t0_s`` is the
    first Time value.

    Parameters
    ----------
    path
        The ``.trc`` file.

    Returns
    -------
    Motion
        Positions ``(NumFrames, NumMarkers, 3)`` in metres (from ``Units`` mm, cm, m
        ...), NaN for empty cells; names as in the file (``"R.ASIS"``), frame
        ``"lab"``.

    Raises
    ------
    InvalidInput
        Naming the file and the field (``"NumMarkers"``, ``"row 12"`` ...); see the
        module docstring.
    """
    with reading(path, _FMT):
        lines = text_lines(read_text(path))
        if not lines[0].strip().lower().startswith("pathfiletype"):
            raise InvalidInput(f"the first line must start with 'PathFileType', got "
                               f"{lines[0].strip()[:40]!r}", field="PathFileType")
        if len(lines) < 4:
            raise InvalidInput(f"{len(lines)} lines: the header has 5 (PathFileType, keys, "
                               "values, marker names, X1 Y1 Z1)", field="header")
        # keys row, values row; a key without a value is reported as missing
        header = dict(zip(lines[1].split(), lines[2].split(), strict=False))
        rate = _number(header, "DataRate")
        if not rate > 0:
            raise InvalidInput(f"must be > 0, got {rate!r}", field="DataRate")
        n_frames = _count(header, "NumFrames")
        n_markers = _count(header, "NumMarkers")
        scale = length_scale(_value(header, "Units"), source=path, field="Units")

        name_cells = lines[3].split("\t") if "\t" in lines[3] else lines[3].split()
        names = tuple(c.strip() for c in name_cells[2:] if c.strip())
        if len(names) != n_markers:
            raise InvalidInput(f"the header says {n_markers} markers, the name row (line 4) "
                               f"lists {len(names)}", field="NumMarkers")
        start = 5 if len(lines) > 4 and lines[4].strip()[:1] in ("X", "x") else 4
        body, numbers = data_lines(lines, start)
        if len(body) != n_frames:
            raise InvalidInput(f"the header says {n_frames} frames, found {len(body)} data "
                               "rows", field="NumFrames")
        columns = ["Frame#", "Time"] + [f"{n}.{a}" for n in names for a in "XYZ"]
        rows = [ln.rstrip().split("\t") if "\t" in ln else ln.split() for ln in body]
        values = cells_to_floats(rows, len(columns), line_numbers=numbers, columns=columns,
                                 pad=True)
        times = values[:, 1]
        if n_frames:
            missing = ~np.isfinite(times)
            if missing.any():
                k = int(np.argmax(missing))
                raise InvalidInput(f"line {numbers[k]}: Time is empty or not finite",
                                   field=f"row {k + 1}")
            _check_times(times, rate, print_resolution(r[1] for r in rows))
        with np.errstate(over="ignore"):
            positions = values[:, 2:].reshape(n_frames, n_markers, 3) * scale
        return Motion(positions, names, rate_hz=rate, t0_s=float(times[0]) if n_frames else 0.0)


def write_trc(path: str | os.PathLike[str], motion: Motion, *, units: str = "mm") -> None:
    """Write a Motion as a TRC marker file, atomically.

    Parameters
    ----------
    path
        Output ``.trc`` file (its folder must exist).
    motion
        Positions ``(frames, points, 3)`` in metres; NaN is written as an empty cell.
    units
        Length unit of the file: ``"mm"`` (OpenSim's default), ``"m"``, ``"cm"`` ...

    Notes
    -----
    Header rates are written with ``repr`` (exact), positions and times with
    ``%.12g`` (within 5e-12 relative); ``Frame#`` counts from 1.

    Raises
    ------
    InvalidInput
        Not a Motion, an unknown unit, or a name with a tab, line break or
        surrounding blanks.
    """
    if not isinstance(motion, Motion):
        raise InvalidInput(f"expected a Motion, got {type(motion).__name__}", source=path,
                           field="motion")
    scale = length_scale(units, source=path, field="units")
    check_names(motion.names, "\t\n\r", source=path)
    n, m = motion.n_frames, motion.n_points
    rate = repr(motion.rate_hz)
    head = [
        f"PathFileType\t4\t(X/Y/Z)\t{Path(path).name}",
        "\t".join(_KEYS),
        "\t".join([rate, rate, str(n), str(m), units.strip(), rate, "1", str(n)]),
        "\t".join(["Frame#", "Time", *(f"{name}\t\t" for name in motion.names)]),
        "\t".join(["", "", *(f"{a}{i}" for i in range(1, m + 1) for a in "XYZ")]),
        "",
    ]
    with np.errstate(over="ignore"):
        coords = motion.positions.reshape(n, 3 * m) / scale
    table = np.column_stack([np.arange(1, n + 1), motion.times_s, coords])
    rows = format_rows(table, ["%d"] + [_VALUE_FMT] * (1 + 3 * m), sep="\t", nan="")
    write_lines(path, head + rows)


def _value(header: dict[str, str], key: str) -> str:
    if key not in header:
        raise InvalidInput(f"missing from the header rows (lines 2-3); found "
                           f"{', '.join(list(header)[:8]) or 'nothing'}", field=key)
    return header[key]


def _number(header: dict[str, str], key: str) -> float:
    return finite_number(_value(header, key), key)


def _count(header: dict[str, str], key: str) -> int:
    value = _number(header, key)
    if value < 0 or value != int(value):
        raise InvalidInput(f"expected a whole number >= 0, got {header[key][:40]!r}", field=key)
    return int(value)


def _check_times(times: np.ndarray, rate_hz: float, resolution_s: float) -> None:
    """Refuse a Time column ``(frames,)`` off the ``DataRate`` grid (see :func:`read_trc`)."""
    k, dev = grid_deviation(times, rate_hz)
    if not dev <= grid_tolerance(rate_hz, resolution_s):
        expected = times[0] + k / rate_hz
        raise InvalidInput(f"the Time column disagrees with DataRate = {rate_hz:g} Hz: row "
                           f"{k + 1} is at {times[k]:.9g} s, expected {expected:.9g} s",
                           field="DataRate")
