"""gaitscope's own CSV layout, and the delimited-text helpers the TRC and MOT modules share.

Layout
------
One header line, then one line per frame; comma-separated, ``.`` as the decimal
point, UTF-8, ``\\n`` line ends (``\\r\\n`` is read too)::

    time_s,hip_r.x,hip_r.y,hip_r.z,knee_r.x,knee_r.y,knee_r.z     <- Motion, metres
    time_s,knee_flexion_r_deg,hip_flexion_r_deg                   <- Angles, degrees

* ``time_s`` is always the first column, in seconds.  It must be uniformly sampled:
  the rate is found from it (:func:`uniform_rate_hz`), so a file needs at least two
  frames, and ``t0_s`` is its first value.
* A :class:`~gaitscope.data.Motion` has three columns per point, ``<name>.x``,
  ``<name>.y``, ``<name>.z`` in that order; a name may itself contain dots
  (``R.ASIS.x``), the axis is what follows the last one.
* :class:`~gaitscope.data.Angles` have one column per angle, ``<name>_deg``.
* An empty cell is NaN (a ``nan`` cell is read too).  There is no quoting, so names
  may not contain commas, quotes or line breaks.
* The coordinate-frame label of a Motion is not stored; it reads back as ``"lab"``.
  A header with only ``time_s`` reads as a Motion with no points.

The writer prints times with ``repr`` (exact) and values with ``%.12g``, so a round
trip is exact in time and rate and within 5e-12 relative in every value.
"""

from __future__ import annotations

import os

import numpy as np

from gaitscope.data import Angles, Motion
from gaitscope.errors import InvalidInput
from gaitscope.io._text import (
    cells_to_floats,
    check_names,
    data_lines,
    format_rows,
    print_resolution,
    read_text,
    text_lines,
    uniform_rate_hz,
    write_lines,
)
from gaitscope.io.files import reading

__all__ = ["read_csv", "write_csv"]

_FMT = "CSV"
_AXES = ("x", "y", "z")
_VALUE_FMT = "%.12g"
_TIME_FMT = "%r"  # repr of a Python float: shortest text that reads back exactly


def read_csv(path: str | os.PathLike[str]) -> Motion | Angles:
    """Read a gaitscope CSV file (layout in the module docstring).

    Parameters
    ----------
    path
        The ``.csv`` file.

    Returns
    -------
    Motion or Angles
        A Motion (positions ``(frames, points, 3)``, metres) when the columns are
        ``<name>.x/.y/.z`` triples, Angles (``(frames, n)``, degrees) when they all
        end in ``_deg``.

    Raises
    ------
    InvalidInput
        Naming the file, and the column, row or ``time_s`` where possible.
    """
    with reading(path, _FMT):
        lines = text_lines(read_text(path))
        header = [c.strip() for c in lines[0].split(",")]
        if header[0] != "time_s":
            raise InvalidInput(f"the first column must be 'time_s', got {header[0][:40]!r}",
                               field="time_s")
        kind, names = _layout(header[1:])
        body, numbers = data_lines(lines, 1)
        values = cells_to_floats([ln.split(",") for ln in body], len(header),
                                 line_numbers=numbers, columns=header)
        resolution = print_resolution(ln.split(",", 1)[0] for ln in body)
        rate = uniform_rate_hz(values[:, 0], resolution_s=resolution, field="time_s")
        t0 = float(values[0, 0])
        if kind == "angles":
            return Angles(values[:, 1:], names, rate_hz=rate, t0_s=t0)
        return Motion(values[:, 1:].reshape(len(values), len(names), 3), names,
                      rate_hz=rate, t0_s=t0)


def write_csv(path: str | os.PathLike[str], data: Motion | Angles) -> None:
    """Write a Motion or Angles as a gaitscope CSV file, atomically.

    Parameters
    ----------
    path
        Output ``.csv`` file (its folder must exist).
    data
        A Motion (positions ``(frames, points, 3)`` written in metres) or Angles
        (``(frames, n)`` written in degrees), with at least two frames.

    Raises
    ------
    InvalidInput
        ``data`` is neither, has fewer than two frames (the rate would be lost), or a
        name contains a comma, quote or line break.
    """
    if isinstance(data, Motion):
        header = [f"{n}.{a}" for n in data.names for a in _AXES]
        values = data.positions.reshape(data.n_frames, -1)
    elif isinstance(data, Angles):
        header = [f"{n}_deg" for n in data.names]
        values = data.deg
    else:
        raise InvalidInput(f"expected a Motion or Angles, got {type(data).__name__}",
                           source=path, field="data")
    if data.n_frames < 2:
        raise InvalidInput(f"{data.n_frames} frame(s): at least 2 are needed, the rate is "
                           "stored only in the time column", source=path, field="n_frames")
    check_names(data.names, ',"\n\r', source=path)
    table = np.column_stack([data.times_s, values])
    rows = format_rows(table, [_TIME_FMT] + [_VALUE_FMT] * values.shape[1], sep=",", nan="")
    write_lines(path, [",".join(["time_s", *header]), *rows])


def _layout(columns: list[str]) -> tuple[str, tuple[str, ...]]:
    """``("angles" | "motion", names)`` from the header after ``time_s``."""
    if columns and all(c.endswith("_deg") for c in columns):
        return "angles", tuple(c[:-4] for c in columns)
    names = []
    for i in range(0, len(columns), 3):
        triple = columns[i:i + 3]
        base = triple[0].rpartition(".")[0]
        if len(triple) < 3 or triple != [f"{base}.{a}" for a in _AXES]:
            raise InvalidInput(f"columns {i + 2}-{i + 4} {triple!r} are not '<name>.x,<name>.y,"
                               "<name>.z' (Motion) and not every column ends in '_deg' (Angles)",
                               field="header")
        names.append(base)
    return "motion", tuple(names)


# -- delimited-text helpers shared by trc.py and mot.py ------------------------------------
