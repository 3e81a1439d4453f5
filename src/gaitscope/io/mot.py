"""OpenSim storage / motion files (``.mot``, ``.sto``).

Layout::

    Coordinates                 <- title (first line, when it has no '=')
    version=1
    nRows=211                   <- data rows
    nColumns=24                 <- columns, time included
    inDegrees=yes
    <free text, blank lines>
    endheader
    time  pelvis_tilt  pelvis_list  ...     <- labels, tab-separated
    0.50000000  4.76281529  0.40342044 ...  <- values, tabs or blanks

:func:`read_mot_table` / :func:`write_mot_table` keep every column;
:func:`read_mot` / :func:`write_mot` map a coordinate file (an inverse-kinematics
result) onto :class:`~gaitscope.data.Angles`.

What the reader tolerates: any title, free-text header lines, the legacy keys
``nr``/``nc``, keys in any case, a missing ``nRows``/``nColumns``, ``\\r\\n`` line
ends, blank lines, trailing tabs after the labels, ``nan`` cells.  What it refuses
(:class:`~gaitscope.errors.InvalidInput` naming the file and the field): no
``endheader``, no labels, no ``time`` column, ``nRows``/``nColumns`` present but
different from the table, a row with another number of cells than labels, a cell
that is not a number, a non-finite time, ``inDegrees`` other than yes/no.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from gaitscope.data import Angles
from gaitscope.data.validate import (
    ReadOnlyDict,
    check_size,
    frozen_array,
    names_tuple,
    set_frozen,
)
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

__all__ = ["MotTable", "is_translation", "read_mot", "read_mot_table", "write_mot",
           "write_mot_table"]

_FMT = "MOT"
# Header keys the table's shape and ``in_degrees`` define (lower case, legacy aliases).
_DERIVED = {"nrows": "nRows", "nr": "nRows", "ncolumns": "nColumns", "nc": "nColumns",
            "indegrees": "inDegrees"}
_TRANSLATION = re.compile(r"(?:^|_)t[xyz](?:_|$)")
_VALUE_FMT = "%.12g"
_TIME_FMT = "%r"


def is_translation(name: str) -> bool:
    """Whether coordinate ``name`` is a translation (metres), not a rotation.

    OpenSim names translational coordinates with a ``tx``/``ty``/``tz`` token:
    ``pelvis_tx``, ``knee_ty_r``, and OpenCap's shoulder ``sh_tx_r``.
    """
    return bool(_TRANSLATION.search(name))


@dataclass(frozen=True, eq=False)
class MotTable:
    """An OpenSim storage table: a time column and named value columns.

    Parameters
    ----------
    names
        Column labels, time excluded, unique.
    values
        Shape ``(rows, len(names))``; NaN where missing.  Units as in the file
        (rotations in degrees or radians per ``in_degrees``, translations in metres).
    time_s
        Shape ``(rows,)``, seconds, finite.
    in_degrees
        The header's ``inDegrees`` (``None`` when the file does not say).
    header
        Other ``key=value`` header lines (``version`` ...), as strings; ``nRows``,
        ``nColumns`` and ``inDegrees`` are derived from the table and not kept here.
    title
        The first header line (OpenSim's storage name).
    """

    names: tuple[str, ...]
    values: np.ndarray
    time_s: np.ndarray
    in_degrees: bool | None = None
    header: Mapping[str, str] = field(default_factory=dict)
    title: str = "Coordinates"

    def __post_init__(self) -> None:
        owner = "MotTable"
        names = names_tuple(self.names, owner)
        if any(n.lower() == "time" for n in names):
            raise InvalidInput("'time' is the time column, not a value column", source=owner,
                               field="names")
        values = frozen_array(self.values, owner, "values", ndim=2)
        time_s = frozen_array(self.time_s, owner, "time_s", ndim=1)
        check_size(values, 1, len(names), owner, "values", "names")
        check_size(values, 0, len(time_s), owner, "values", "time_s")
        if np.isnan(time_s).any():
            raise InvalidInput("times must be finite", source=owner, field="time_s")
        if self.in_degrees not in (None, True, False):
            raise InvalidInput(f"must be True, False or None, got {self.in_degrees!r}",
                               source=owner, field="in_degrees")
        header = {}
        for key, value in dict(self.header).items():
            if (not isinstance(key, str) or not key.strip() or "=" in key
                    or key.strip().lower() in _DERIVED or not isinstance(value, str)
                    or _has_break(key + value)):
                raise InvalidInput(f"cannot hold {key!r}={value!r} (a derived key, '=' in the "
                                   "key, or a line break)", source=owner, field="header")
            header[key.strip()] = value.strip()
        if (not isinstance(self.title, str) or "=" in self.title or _has_break(self.title)
                or self.title.strip().lower() == "endheader"):
            raise InvalidInput(f"must be one line without '=' (and not 'endheader'), got "
                               f"{self.title!r}", source=owner, field="title")
        set_frozen(self, "names", names)
        set_frozen(self, "values", values)
        set_frozen(self, "time_s", time_s)
        set_frozen(self, "in_degrees", None if self.in_degrees is None else bool(self.in_degrees))
        set_frozen(self, "header", ReadOnlyDict(header))
        set_frozen(self, "title", self.title.strip())

    @property
    def n_rows(self) -> int:
        return self.values.shape[0]

    def __repr__(self) -> str:
        return f"MotTable({self.title!r}, {self.n_rows} rows × {len(self.names)} columns)"

    def __getitem__(self, name: str) -> np.ndarray:
        """One column, shape ``(rows,)``."""
        if name not in self.names:
            raise InvalidInput(f"no column named {name!r}", source="MotTable", field="names")
        return self.values[:, self.names.index(name)]


def read_mot_table(path: str | os.PathLike[str]) -> MotTable:
    """Read an OpenSim ``.mot`` / ``.sto`` file, every column kept.

    Parameters
    ----------
    path
        The file.

    Returns
    -------
    MotTable
        Values ``(nRows, nColumns - 1)``, time ``(nRows,)``; times need not be uniform.

    Raises
    ------
    InvalidInput
        Naming the file and the field; see the module docstring.
    """
    with reading(path, _FMT):
        return _parse(path)[0]


def read_mot(path: str | os.PathLike[str]) -> Angles:
    """Read an OpenSim coordinate file (e.g. an IK result) as joint angles.

    Rotational coordinates become :class:`~gaitscope.data.Angles` in degrees
    (converted when ``inDegrees=no``), named as in the file (``knee_angle_r``).
    Translational coordinates (:func:`is_translation`: ``pelvis_tx``, ``sh_ty_r`` ...)
    are metres, not angles, and are left out; use :func:`read_mot_table` for them.
    The rate comes from the time column (:func:`~gaitscope.io.csv.uniform_rate_hz`:
    uniform within 0.1 sample period, snapped to ``60.0`` when the printed times
    fit it), ``t0_s`` is its first value.

    Parameters
    ----------
    path
        The ``.mot`` file.

    Returns
    -------
    Angles
        Shape ``(nRows, rotational columns)``, degrees.

    Raises
    ------
    InvalidInput
        As :func:`read_mot_table`; also a missing ``inDegrees``, fewer than two
        rows, or times not uniformly sampled (field ``time``).
    """
    with reading(path, _FMT):
        table, resolution = _parse(path)
        if table.in_degrees is None:
            raise InvalidInput("missing: the units of the rotational columns are unknown",
                               field="inDegrees")
        rate = uniform_rate_hz(table.time_s, resolution_s=resolution, field="time")
        keep = [i for i, n in enumerate(table.names) if not is_translation(n)]
        deg = table.values[:, keep]
        if not table.in_degrees:
            with np.errstate(over="ignore"):
                deg = np.rad2deg(deg)
        return Angles(deg, tuple(table.names[i] for i in keep), rate_hz=rate,
                      t0_s=float(table.time_s[0]))


def write_mot_table(path: str | os.PathLike[str], table: MotTable) -> None:
    """Write a :class:`MotTable` as an OpenSim storage file, atomically.

    ``nRows``, ``nColumns`` and ``inDegrees`` come from the table; ``version=1``
    is written unless ``table.header`` has a version.  Times are written with
    ``repr`` (exact), values with ``%.12g`` (within 5e-12 relative), NaN as ``nan``.

    Parameters
    ----------
    path
        Output file (its folder must exist).
    table
        Values ``(rows, cols)`` and time ``(rows,)``.

    Raises
    ------
    InvalidInput
        Not a MotTable, or a label with a tab, line break or surrounding blanks.
    """
    if not isinstance(table, MotTable):
        raise InvalidInput(f"expected a MotTable, got {type(table).__name__}", source=path,
                           field="table")
    check_names(table.names, "\t\n\r", source=path)
    header = dict(table.header)
    head = [table.title, f"version={header.pop('version', '1')}",
            f"nRows={table.n_rows}", f"nColumns={len(table.names) + 1}"]
    if table.in_degrees is not None:
        head.append(f"inDegrees={'yes' if table.in_degrees else 'no'}")
    head += [f"{k}={v}" for k, v in header.items()]
    head += ["endheader", "\t".join(["time", *table.names])]
    data = np.column_stack([table.time_s, table.values])
    rows = format_rows(data, [_TIME_FMT] + [_VALUE_FMT] * len(table.names), sep="\t",
                       nan="nan")
    write_lines(path, head + rows)


def write_mot(path: str | os.PathLike[str], angles: Angles) -> None:
    """Write Angles as an OpenSim coordinate file (``inDegrees=yes``), atomically.

    Parameters
    ----------
    path
        Output ``.mot`` file.
    angles
        Shape ``(frames, n)``, degrees; times ``t0_s + i / rate_hz``.

    Raises
    ------
    InvalidInput
        Not Angles, or a name :func:`read_mot` would take for a translation.
    """
    if not isinstance(angles, Angles):
        raise InvalidInput(f"expected Angles, got {type(angles).__name__}", source=path,
                           field="angles")
    bad = [n for n in angles.names if is_translation(n)]
    if bad:
        raise InvalidInput(f"{bad[0]!r} reads back as a translational coordinate and would be "
                           "dropped by read_mot; rename it", source=path, field="names")
    write_mot_table(path, MotTable(angles.names, angles.deg, angles.times_s, in_degrees=True))


def _has_break(text: str) -> bool:
    return "\n" in text or "\r" in text


def _parse(path: str | os.PathLike[str]) -> tuple[MotTable, float]:
    """The table in ``path`` and the printed resolution of its times (s)."""
    lines = text_lines(read_text(path))
    end = next((i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader"), None)
    if end is None:
        raise InvalidInput("no 'endheader' line", field="endheader")
    head = lines[:end]
    title = ""
    if head and "=" not in head[0]:
        title, head = head[0].strip(), head[1:]
    pairs = dict(ln.split("=", 1) for ln in head if "=" in ln)
    pairs = {k.strip(): v.strip() for k, v in pairs.items() if k.strip()}
    derived = {_DERIVED[k.lower()]: v for k, v in pairs.items() if k.lower() in _DERIVED}
    header = {k: v for k, v in pairs.items() if k.lower() not in _DERIVED}

    body, numbers = data_lines(lines, end + 1)
    if not body:
        raise InvalidInput("no column labels after 'endheader'", field="labels")
    labels = [c.strip() for c in (body[0].split("\t") if "\t" in body[0] else body[0].split())]
    while labels and not labels[-1]:
        labels.pop()
    n_cols = _count(derived, "nColumns")
    if n_cols is not None and n_cols != len(labels):
        raise InvalidInput(f"the header says nColumns={n_cols}, the label row (line "
                           f"{numbers[0]}) has {len(labels)}", field="nColumns")
    times = [i for i, label in enumerate(labels) if label.lower() == "time"]
    if len(times) != 1:
        raise InvalidInput(f"expected one 'time' column, found {len(times)}", field="time")
    ti = times[0]
    rows = [ln.split() for ln in body[1:]]
    n_rows = _count(derived, "nRows")
    if n_rows is not None and n_rows != len(rows):
        raise InvalidInput(f"the header says nRows={n_rows}, the table has {len(rows)} data "
                           "rows", field="nRows")
    values = cells_to_floats(rows, len(labels), line_numbers=numbers[1:], columns=labels)
    time_s = values[:, ti]
    if not np.isfinite(time_s).all():
        k = int(np.argmax(~np.isfinite(time_s)))
        raise InvalidInput(f"line {numbers[k + 1]}: time is not finite", field="time")
    table = MotTable(names=tuple(labels[:ti] + labels[ti + 1:]),
                     values=np.delete(values, ti, axis=1), time_s=time_s,
                     in_degrees=_yes_no(derived.get("inDegrees")), header=header, title=title)
    return table, print_resolution(r[ti] for r in rows)


def _count(derived: dict[str, str], key: str) -> int | None:
    if key not in derived:
        return None
    text = derived[key]
    try:
        value = float(text)
    except ValueError:
        raise InvalidInput(f"expected a whole number, got {text[:40]!r}", field=key) from None
    if not math.isfinite(value) or value < 0 or value != int(value):
        raise InvalidInput(f"expected a whole number >= 0, got {text[:40]!r}", field=key)
    return int(value)


def _yes_no(text: str | None) -> bool | None:
    if text is None:
        return None
    key = text.strip().lower()
    if key in ("yes", "true", "1"):
        return True
    if key in ("no", "false", "0"):
        return False
    raise InvalidInput(f"expected yes or no, got {text[:40]!r}", field="inDegrees")
