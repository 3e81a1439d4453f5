"""The cohort report: one page summarising a batch's output (``gaitscope batch``).

A batch folder holds one result folder per trial, ``cohort.csv`` (one row per trial:
subject, condition, spatiotemporal parameters, GPS, quality flags) and
``failures.csv``.  A report of every trial would be hundreds of pages; the cohort
report instead shows the cohort's make-up, each condition's mean ± SD of the main
parameters with their spread as box plots, the per-trial table and the failures.  Each
trial's own report stays one command away (``gaitscope report OUT/<trial_id>``).

All numbers come from ``cohort.csv`` as the batch wrote it
(:func:`gaitscope.results.cohort.read_cohort_csv`); a corrupt file raises
:class:`~gaitscope.errors.InvalidInput` naming it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from gaitscope.errors import InvalidInput
from gaitscope.report.figures import to_data_uri
from gaitscope.report.sections import fmt
from gaitscope.results.cohort import is_cohort_dir, read_cohort_csv, read_failures
from gaitscope.results.layout import COHORT_CSV, FAILURES_CSV

__all__ = ["conditions_of", "cohort_context", "cohort_figure"]

# (label, unit, decimals, columns averaged per trial: L/R where the table has both)
MEASURES: tuple[tuple[str, str, str, int, tuple[str, ...]], ...] = (
    ("speed", "walking speed", "m/s", 2, ("speed_m_s",)),
    ("cadence", "cadence", "steps/min", 1, ("cadence_steps_min",)),
    ("stride", "stride length", "m", 3, ("stride_length_m_L", "stride_length_m_R")),
    ("stance", "stance", "% cycle", 1, ("stance_pct_L", "stance_pct_R")),
    ("gps", "Gait Profile Score", "°", 2, ("gps_deg_L", "gps_deg_R")),
)


def conditions_of(rows: list[dict[str, Any]]) -> list[str]:
    """The cohort's conditions, sorted ("—" for a trial without one)."""
    return sorted({_condition(r) for r in rows})


def _condition(row: dict[str, Any]) -> str:
    return str(row.get("condition") or "—")


def _trial_value(row: dict[str, Any], columns: tuple[str, ...]) -> float:
    """Mean of the finite values of ``columns`` in ``row`` (NaN if none)."""
    vals = [row.get(c) for c in columns]
    vals = [float(v) for v in vals if isinstance(v, int | float) and np.isfinite(v)]
    return float(np.mean(vals)) if vals else float("nan")


def cohort_figure(rows: list[dict[str, Any]], conditions: list[str]) -> Figure | None:
    """Box plots of each measure per condition (one panel per measure)."""
    panels = [(label, unit, cols) for _, label, unit, _, cols in MEASURES
              if any(np.isfinite(_trial_value(r, cols)) for r in rows)]
    if not panels or not conditions:
        return None
    fig = Figure(figsize=(3.2 * len(panels), 3.4), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (label, unit, cols) in zip(axes, panels, strict=True):
        data = [[v for r in rows if _condition(r) == c
                 if np.isfinite(v := _trial_value(r, cols))] for c in conditions]
        keep = [k for k, d in enumerate(data) if d]
        ax.boxplot([data[k] for k in keep], tick_labels=[conditions[k] for k in keep])
        ax.set_title(label, fontsize=10)
        ax.set_ylabel(unit, fontsize=9)
        ax.tick_params(axis="x", labelrotation=45, labelsize=8)
        ax.tick_params(axis="y", labelsize=8)
    return fig


def cohort_context(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """Everything the cohort template shows (the figure as a ``data:`` URI).

    Raises
    ------
    InvalidInput
        When ``folder`` holds no ``cohort.csv`` or it (or ``failures.csv``) is corrupt.
    """
    root = Path(folder)
    if not is_cohort_dir(root):
        raise InvalidInput(f"no {COHORT_CSV} (not a batch output folder)", source=root,
                           field="files")
    rows = read_cohort_csv(root / COHORT_CSV)
    for k, r in enumerate(rows, start=2):
        if not r.get("trial_id"):
            raise InvalidInput(f"line {k} has no trial_id", source=root / COHORT_CSV,
                               field="trial_id")
    failures = read_failures(root / FAILURES_CSV)
    conditions = conditions_of(rows)
    summary = []
    for c in conditions:
        group = [r for r in rows if _condition(r) == c]
        cells = []
        for _key, label, unit, dec, cols in MEASURES:
            v = np.array([_trial_value(r, cols) for r in group])
            v = v[np.isfinite(v)]
            cells.append({"label": label, "unit": unit,
                          "mean": fmt(v.mean(), dec) if len(v) else None,
                          "sd": fmt(v.std(ddof=1), dec) if len(v) > 1 else None})
        summary.append({"condition": c, "n": len(group),
                        "subjects": len({r.get("subject") for r in group}), "cells": cells})
    fig = cohort_figure(rows, conditions)
    trials = [{"trial_id": r["trial_id"], "subject": r.get("subject"),
               "condition": r.get("condition"), "pipeline": r.get("pipeline"),
               "cells": [fmt(_trial_value(r, cols), dec) for *_, dec, cols in MEASURES],
               "flags": r.get("flags") or ""} for r in rows]
    return {
        "path": str(root), "n_trials": len(rows),
        "n_subjects": len({r.get("subject") for r in rows}),
        "conditions": conditions,
        "pipelines": sorted({str(r.get("pipeline")) for r in rows}),
        "measures": [(label, unit) for _, label, unit, _, _ in MEASURES],
        "summary": summary, "trials": trials, "failures": failures,
        "figure": None if fig is None else to_data_uri(fig),
    }
