"""A fitted intrinsic calibration as plain data, with its warnings (for the CLI, the
calibration report JSON and a capture's own report)."""

from __future__ import annotations

from typing import Any

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["calibration_report", "PARAMETER_NAMES", "UNCERTAINTY_SIGMAS"]

#: Names of the intrinsic parameters, in the order of OpenCV's ``stdDeviationsIntrinsics``.
PARAMETER_NAMES = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")
#: The ± values are this many standard deviations (Bouguet's toolbox reports 3 σ).
UNCERTAINTY_SIGMAS = 3.0

_ASSUMED = {"p1": "no tangential lens distortion", "cx": "the optical centre at the image "
            "centre", "k2": "a simple barrel distortion (k2 = 0)", "fy": "square pixels"}
"""What holding each parameter fixed assumes, in words (``k3 = 0`` is the default)."""


def calibration_report(result: Any, *, grid: tuple[int, int] = (8, 6),
                       min_coverage: float = 0.5, max_focal_uncertainty_pct: float = 1.0
                       ) -> dict[str, object]:
    """A plain-data summary of a calibration, for the CLI or a JSON file.

    Parameters
    ----------
    result
        A fitted :class:`~gaitscope.camera.IntrinsicCalibration`.
    grid
        ``(columns, rows)`` of equal cells a landscape image is divided into for
        coverage; a portrait image (taller than wide) is divided into ``(rows,
        columns)``, so that the cells have the same shape.
    min_coverage
        Below this fraction of covered cells the report warns.
    max_focal_uncertainty_pct
        Above this ± 3 σ of ``fx``, in % of ``fx``, the report warns.

    Returns
    -------
    dict
        ``camera``, ``size`` ``[width, height]``, ``rms_px``, ``views_used``,
        ``views_found`` (views with a board), ``views_soft`` (the used views that are
        soft), ``per_view_error_px`` (view index → RMS px), ``edge_width_px`` (view
        index → width of the board's edges, px, for the views where it was measured),
        ``rejected_views`` (index → reason), ``coverage`` (fraction of the grid's cells
        holding at least one used corner) with ``coverage_grid`` (columns, rows),
        ``parameters`` (name → value), ``uncertainty`` (name → ± value) with
        ``uncertainty_sigmas`` (3),
        ``focal_uncertainty_pct`` (± 3 σ of ``fx`` in % of ``fx``), ``fixed_parameters``
        (held fixed, :func:`~gaitscope.camera.intrinsics.fixed_parameters`) and
        ``warnings`` (a plain-language sentence naming the camera when its set is weak:
        few views, soft views used, views whose corners did not fit, poor coverage, an
        uncertain focal length; empty for a strong set).

    Raises
    ------
    InvalidInput
        If ``result`` has not been fitted, or ``grid`` is not two whole numbers ≥ 1.
    """
    if not hasattr(result, "camera_"):
        raise InvalidInput("expected a fitted IntrinsicCalibration (call calibrate first)",
                           source="calibration_report", field="result")
    try:
        gc, gr = (int(v) for v in grid)
        ok = gc >= 1 and gr >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInput(f"expected two whole numbers ≥ 1, got {grid!r}",
                           source="calibration_report", field="grid")
    cam = result.camera_
    w, h = cam.size
    if h > w:
        gc, gr = gr, gc
    pts = np.concatenate(result.corners_px_)
    col = np.clip(((pts[:, 0] + 0.5) / w * gc).astype(int), 0, gc - 1)
    row = np.clip(((pts[:, 1] + 0.5) / h * gr).astype(int), 0, gr - 1)
    cells = np.zeros((gr, gc), dtype=bool)
    cells[row, col] = True
    k1, k2, p1, p2, k3 = (float(v) for v in cam.dist)
    values = (cam.K[0, 0], cam.K[1, 1], cam.K[0, 2], cam.K[1, 2], k1, k2, p1, p2, k3)
    edge = result.edge_px_
    rep: dict[str, Any] = {
        "camera": cam.name,
        "size": [w, h],
        "rms_px": result.rms_px_,
        "views_used": int(result.used_views_.size),
        "views_found": int(result.views_found_),
        "views_soft": [int(i) for i in result.soft_views_],
        "per_view_error_px": {int(i): float(e) for i, e in
                              zip(result.used_views_, result.per_view_error_px_, strict=True)},
        "edge_width_px": {int(i): float(edge[i]) for i in np.flatnonzero(np.isfinite(edge))},
        "rejected_views": {int(i): r for i, r in result.rejected_views_.items()},
        "coverage": float(cells.mean()),
        "coverage_grid": [gc, gr],
        "parameters": {k: float(v) for k, v in zip(PARAMETER_NAMES, values, strict=True)},
        "uncertainty": dict(result.uncertainty_),
        "uncertainty_sigmas": UNCERTAINTY_SIGMAS,
        "focal_uncertainty_pct": 100.0 * result.uncertainty_["fx"] / float(cam.K[0, 0]),
        "fixed_parameters": list(result.fixed_),
    }
    rep["warnings"] = _warnings(rep, result, min_coverage, max_focal_uncertainty_pct)
    return rep


def _warnings(rep: dict[str, Any], result: Any, min_coverage: float,
              max_focal_pct: float) -> list[str]:
    """One sentence naming the camera and what makes its set weak; none for a strong set."""
    used, found, total = rep["views_used"], rep["views_found"], len(result.edge_px_)
    issues, advice = [], False
    if used < result.min_views:
        issues.append(f"{used} board view{'s' * (used != 1)} used ({result.min_views} or "
                      f"more recommended; the board was found in {found} of {total})")
        assumed = [text for k, text in _ASSUMED.items() if k in result.fixed_]
        if assumed:
            issues.append(f"assuming {', '.join(assumed)}")
        advice = True
    soft = rep["views_soft"]
    if soft:
        worst = float(np.nanmax(result.edge_ratio_[soft]))
        issues.append(f"{len(soft)} of the {used} views soft (blurred edges up to "
                      f"{worst:.1f}× as wide as the sharpest view's)")
    misfit = [i for i, r in rep["rejected_views"].items() if r.startswith("reprojection")]
    if misfit:
        issues.append(f"view{'s' * (len(misfit) != 1)} {', '.join(map(str, misfit))} left "
                      "out (the corners did not fit)")
    if rep["coverage"] < min_coverage:
        issues.append(f"the board covered {100 * rep['coverage']:.0f} % of the image "
                      "(distortion near its edges is extrapolated)")
        advice = True
    pct = rep["focal_uncertainty_pct"]
    if pct > max_focal_pct:
        issues.append("an uncertain focal length")
    if not issues:
        return []
    return [f"{rep['camera']}: weak calibration set: {'; '.join(issues)}; focal length ± "
            f"{pct:.2f} % (3 σ)"
            + (". More photos of the board (sharp, tilted, reaching the image's edges) "
               "would strengthen it" if advice else "")]
