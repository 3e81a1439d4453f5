"""A batch's tables: the cohort table (one row per trial, CSV and Parquet) and the
failure list.

Columns: :data:`ID_COLUMNS` (``trial_id``, ``subject``, ``condition``, ``pipeline``,
``model``), then the gait numbers every analysing pipeline gives
(:data:`GAIT_COLUMNS`: counts, speed, cadence, per-side stride/step length, stride
time, stance, double support, step width and GPS), then pipeline-specific quality
columns (reprojection, coverage, camera lost %, walkway bone lengths …) in name
order, and last ``flags`` (``;``-separated quality flags, e.g. ``few_cycles_L``).
Missing numbers are empty in the CSV and null in Parquet; units are in the names.

Parquet is written with pyarrow (the ``[dist]`` extra); no pandas.  The failure
list (:data:`~gaitscope.results.layout.FAILURES_CSV`) has one ``trial_id, source,
error`` row per failed trial.
"""

from __future__ import annotations

import csv
import io as _stdio
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from gaitscope.errors import InvalidInput, MissingDependency
from gaitscope.io.files import atomic_path, atomic_text, reading
from gaitscope.results.layout import COHORT_CSV, COHORT_PARQUET, FAILURES_CSV

__all__ = ["ID_COLUMNS", "GAIT_COLUMNS", "INT_COLUMNS", "FAILURE_COLUMNS", "cohort_columns",
           "cohort_table", "write_cohort_table", "read_cohort_csv", "is_cohort_dir",
           "write_failures", "read_failures"]

ID_COLUMNS = ("trial_id", "subject", "condition", "pipeline", "model")
"""Text columns naming the trial."""

GAIT_COLUMNS = (
    "n_events", "n_cycles_L", "n_cycles_R", "speed_m_s", "cadence_steps_min",
    *(f"{m}_{s}" for m in ("stride_length_m", "step_length_m", "stride_time_s",
                           "stance_pct", "double_support_pct", "step_width_m")
      for s in "LR"),
    "gps_deg_L", "gps_deg_R",
)
"""Gait columns, in this order (per side: mean over the trial's strides)."""

INT_COLUMNS = frozenset({"n_events", "n_cycles_L", "n_cycles_R"})
"""Integer columns; every other non-text column is float64."""

_TEXT = frozenset({*ID_COLUMNS, "flags"})


def cohort_columns(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """Column order of a table of ``rows`` (module notes)."""
    keys: set[str] = set()
    for r in rows:
        keys.update(r)
    fixed = [*ID_COLUMNS, *GAIT_COLUMNS]
    extra = sorted(keys - set(fixed) - {"flags"})
    return [*fixed, *extra, "flags"]


def cohort_table(rows: Iterable[Mapping[str, Any]]) -> tuple[list[str], list[dict[str, Any]]]:
    """Columns and rows (sorted by ``trial_id``, every column filled, ``None`` = missing).

    Parameters
    ----------
    rows
        Summary rows, e.g. ``[o.row for o in result.outcomes if o.row]``.
    """
    rows = [dict(r) for r in rows]
    cols = cohort_columns(rows)
    out = []
    for r in sorted(rows, key=lambda r: str(r.get("trial_id", ""))):
        full = {}
        for c in cols:
            v = r.get(c)
            if c in _TEXT:
                v = "" if v is None else str(v)
            elif v is not None:
                v = int(v) if c in INT_COLUMNS else float(v)
                if isinstance(v, float) and v != v:          # NaN is missing
                    v = None
            full[c] = v
        out.append(full)
    return cols, out


def _csv_text(cols: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    buf = _stdio.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow(["" if r[c] is None else (repr(r[c]) if isinstance(r[c], float) else r[c])
                    for c in cols])
    return buf.getvalue()


def write_cohort_table(rows: Iterable[Mapping[str, Any]], out_dir: str | os.PathLike[str]
                       ) -> list[Path]:
    """Write ``out_dir/cohort.csv`` and ``cohort.parquet``, each atomically.

    Floats are written in full precision (``repr``), so the CSV and the Parquet file
    hold the same numbers.

    Parameters
    ----------
    rows
        Summary rows (:func:`cohort_table`).
    out_dir
        Folder to write into (created).

    Returns
    -------
    list of Path
        ``[csv_path, parquet_path]``.

    Raises
    ------
    MissingDependency
        Without pyarrow (the ``[dist]`` extra).
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - the [dist] extra is missing
        raise MissingDependency("pyarrow", "dist") from None
    cols, table_rows = cohort_table(rows)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, pq_path = out / COHORT_CSV, out / COHORT_PARQUET
    atomic_text(csv_path, _csv_text(cols, table_rows))
    types = {c: pa.string() if c in _TEXT else pa.int64() if c in INT_COLUMNS
             else pa.float64() for c in cols}
    table = pa.table({c: pa.array([r[c] for r in table_rows], type=types[c]) for c in cols})
    with atomic_path(pq_path) as tmp:
        pq.write_table(table, tmp)
    return [csv_path, pq_path]


def read_cohort_csv(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a cohort CSV written by :func:`write_cohort_table`.

    Parameters
    ----------
    path
        The ``cohort.csv`` file.

    Returns
    -------
    list of dict
        One dict per row, typed as written: text, int (:data:`INT_COLUMNS`), float;
        empty numbers → ``None``.

    Raises
    ------
    InvalidInput
        Naming the file (and the column) when it is unreadable or a number is not one.
    """
    with reading(path, "cohort CSV"), open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    out = []
    for line, r in enumerate(rows, start=2):
        typed: dict[str, Any] = {}
        for c, v in r.items():
            if c is None or v is None:
                raise InvalidInput(f"line {line} does not have one value per column",
                                   source=path, field="rows")
            if c in _TEXT:
                typed[c] = v
            elif v == "":
                typed[c] = None
            else:
                try:
                    typed[c] = int(v) if c in INT_COLUMNS else float(v)
                except ValueError:
                    raise InvalidInput(f"line {line}: expected a number, got {v!r}",
                                       source=path, field=c) from None
        out.append(typed)
    return out


def is_cohort_dir(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a batch's output folder (it holds ``cohort.csv``)."""
    return (Path(path) / COHORT_CSV).is_file()


FAILURE_COLUMNS = ("trial_id", "source", "error")
"""The columns of the failure list."""


def write_failures(failed: Iterable[Mapping[str, str]], out_dir: str | os.PathLike[str]
                   ) -> Path:
    """Write ``out_dir/failures.csv`` (a header only when nothing failed), atomically.

    Parameters
    ----------
    failed
        ``{"trial_id", "source", "error"}`` per failed trial (sorted by ``trial_id``).
    out_dir
        The batch's output folder.
    """
    buf = _stdio.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(FAILURE_COLUMNS)
    for f in sorted(failed, key=lambda f: f["trial_id"]):
        w.writerow([f[c] for c in FAILURE_COLUMNS])
    return atomic_text(Path(out_dir) / FAILURES_CSV, buf.getvalue())


def read_failures(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Rows of a failure list (none when the file is absent).

    Raises
    ------
    InvalidInput
        Naming the file when it is unreadable or lacks the columns.
    """
    path = Path(path)
    if not path.is_file():
        return []
    with reading(path, "failure list"), open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if rows and not {"trial_id", "error"} <= set(rows[0]):
        raise InvalidInput(f"expected columns {', '.join(FAILURE_COLUMNS)}", source=path,
                           field="columns")
    return [{c: r.get(c) or "" for c in FAILURE_COLUMNS} for r in rows]
