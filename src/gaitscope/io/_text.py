"""Text-table helpers shared by the TRC, MOT and CSV readers and writers.

Decoding, line splitting, vectorised cell parsing with precise errors, sample-rate
recovery from a printed time column, and row formatting.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_path, existing_file

__all__ = ["read_text", "text_lines", "data_lines", "cells_to_floats", "print_resolution",
           "grid_deviation", "grid_tolerance", "uniform_rate_hz", "check_names", "format_rows",
           "write_lines"]


def read_text(path: str | os.PathLike[str]) -> str:
    """The text of ``path``: UTF-8 (a BOM is dropped), else Latin-1 (Windows tools)."""
    data = existing_file(path).read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def finite_number(text: str, field: str, *, shown: str | None = None) -> float:
    """``text`` as a finite float; otherwise InvalidInput naming ``field`` and showing
    ``shown`` (default: ``text``, cut to 40 characters)."""
    shown = text[:40] if shown is None else shown
    try:
        value = float(text)
    except ValueError:
        raise InvalidInput(f"expected a number, got {shown!r}", field=field) from None
    if not math.isfinite(value):
        raise InvalidInput(f"must be finite, got {shown!r}", field=field)
    return value


def text_lines(text: str) -> list[str]:
    """Lines of ``text``, split at ``\\n``, ``\\r\\n`` or ``\\r`` only; at least one."""
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def data_lines(lines: list[str], start: int) -> tuple[list[str], list[int]]:
    """The non-blank lines from index ``start`` on, and their 1-based line numbers."""
    kept = [(i + 1, ln) for i, ln in enumerate(lines[start:], start) if ln.strip()]
    return [ln for _, ln in kept], [i for i, _ in kept]


def cells_to_floats(rows: list[list[str]], width: int, *, line_numbers: Sequence[int],
                    columns: Sequence[str], pad: bool = False) -> np.ndarray:
    """Convert rows of text cells to floats; a blank cell is NaN.

    Parameters
    ----------
    rows
        One list of cells per data row.
    width
        Number of columns expected.
    line_numbers
        File line number of each row (for messages).
    columns
        Name of each column (for messages), length ``width``.
    pad
        Accept rows shorter than ``width`` and pad them with NaN (longer rows are
        always an error).

    Returns
    -------
    numpy.ndarray
        Shape ``(rows, width)``.

    Raises
    ------
    InvalidInput
        ``field="row k"`` (1-based data row) for a row of the wrong length or a cell
        that is not a number.
    """
    lengths = [len(r) for r in rows]
    for k, n in enumerate(lengths):
        if n > width or (n < width and not pad):
            raise InvalidInput(f"line {line_numbers[k]} has {n} cells, expected "
                               f"{'at most ' if pad else ''}{width}", field=f"row {k + 1}")
    if pad:
        rows = [r if len(r) == width else r + [""] * (width - len(r)) for r in rows]
    try:  # fast path: float() accepts surrounding blanks, only '' needs replacing
        flat = [float(c or "nan") for r in rows for c in r]
    except ValueError:
        flat = []
        for k, r in enumerate(rows):
            for j, c in enumerate(r):
                try:
                    flat.append(float(c.strip() or "nan"))
                except ValueError:
                    raise InvalidInput(f"line {line_numbers[k]}: {columns[j]} is not a number: "
                                       f"{c.strip()[:40]!r}", field=f"row {k + 1}") from None
    return np.array(flat, dtype=np.float64).reshape(len(rows), width)


def print_resolution(cells: Iterable[str]) -> float:
    """Half a unit of the last decimal printed in ``cells`` (0 when one uses an exponent).

    ``["0.500", "0.517"]`` → 0.0005 s: how far a printed time may be from the true one.
    """
    decimals = 0
    for cell in cells:
        c = cell.strip().lower()
        if "e" in c:
            return 0.0
        dot = c.find(".")
        if dot >= 0:
            decimals = max(decimals, len(c) - dot - 1)
    return 0.5 * 10.0 ** -decimals


def grid_deviation(times_s: np.ndarray, rate_hz: float) -> tuple[int, float]:
    """Row and size of the largest ``|t_i - (t_0 + i / rate_hz)|``, times shape ``(n,)``."""
    with np.errstate(all="ignore"):
        dev = np.abs(times_s - (times_s[0] + np.arange(len(times_s)) / rate_hz))
    k = int(np.argmax(dev))
    return k, float(dev[k])


def grid_tolerance(rate_hz: float, resolution_s: float) -> float:
    """How far (s) a time may be off its uniform grid: 0.1 period, or the printed rounding
    up to 0.4 period (a dropped or repeated frame is half a period off or more)."""
    return max(0.1, min(resolution_s * rate_hz, 0.4)) / rate_hz


def uniform_rate_hz(times_s: np.ndarray, *, resolution_s: float = 0.0,
                    field: str = "time") -> float:
    """Sampling rate of a uniformly sampled time column.

    The estimate is ``(n - 1) / (t[-1] - t[0])``.  Every time must lie within
    :func:`grid_tolerance` of the grid ``t[0] + i / rate``.
    The rate is then snapped to the value with the fewest decimals (60.0 rather than
    60.0000002) that fits the times as well as the estimate, i.e. within
    ``max(2 * deviation of the estimate, resolution_s)`` plus rounding: files print
    times to a few decimals, and an exactly written time column gives back exactly
    the rate that wrote it.

    Parameters
    ----------
    times_s
        Shape ``(n,)``, seconds.
    resolution_s
        How far the printed times may be from the true ones (:func:`print_resolution`).
    field
        Name of the time column, for errors.

    Raises
    ------
    InvalidInput
        Fewer than two times, a non-finite time, or times not uniformly sampled.
    """
    t = np.asarray(times_s, dtype=np.float64)
    n = len(t)
    if n < 2:
        raise InvalidInput(f"{n} row(s): at least 2 are needed to find the sampling rate",
                           field=field)
    bad = ~np.isfinite(t)
    if bad.any():
        raise InvalidInput(f"row {int(np.argmax(bad)) + 1} has no finite time", field=field)
    with np.errstate(all="ignore"):
        rate = float((n - 1) / (t[-1] - t[0]))
    if not (math.isfinite(rate) and rate > 0):
        raise InvalidInput(f"time must increase from the first row ({t[0]:.9g} s) to the last "
                           f"({t[-1]:.9g} s)", field=field)
    k, dev = grid_deviation(t, rate)
    if not dev <= grid_tolerance(rate, resolution_s):
        raise InvalidInput(f"not uniformly sampled: row {k + 1} (t = {t[k]:.9g} s) is "
                           f"{dev * rate:.2g} sample periods off the {rate:.9g} Hz grid",
                           field=field)
    slack = max(2.0 * dev, resolution_s) + 8 * np.finfo(float).eps * max(abs(t[0]), abs(t[-1]))
    for decimals in range(10):
        candidate = round(rate, decimals)
        if candidate > 0 and grid_deviation(t, candidate)[1] <= slack:
            return candidate
    return rate


def check_names(names: Iterable[str], forbidden: str, *, source: str | os.PathLike[str]
                ) -> None:
    """Refuse names a text format cannot hold: ``forbidden`` characters, outer blanks."""
    for name in names:
        if any(ch in name for ch in forbidden) or name != name.strip():
            raise InvalidInput(f"name {name!r} cannot be written: it has surrounding blanks or "
                               f"one of {forbidden!r}", source=source, field="names")


def format_rows(table: np.ndarray, formats: Sequence[str], *, sep: str, nan: str) -> list[str]:
    """One text line per row of ``table`` ``(rows, cols)``, cells ``formats[j] % value``.

    NaN cells are printed as ``nan`` (e.g. ``""`` for an empty cell).
    """
    row_format = sep.join(formats)
    lines = [row_format % tuple(row) for row in table.tolist()]
    if nan != "nan" and np.isnan(table).any():
        lines = [ln.replace("nan", nan) for ln in lines]
    return lines


def write_lines(path: str | os.PathLike[str], lines: list[str]) -> None:
    """Write ``lines`` (``\\n``-terminated, UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")
