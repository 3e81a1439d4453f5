"""Spline filling of short gaps in trajectories and angle curves."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Literal

import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.filters._common import Data, mask_groups, true_runs, unwrap

__all__ = ["GapFill", "fill_gaps"]

_OWNER = "filters.fill_gaps"
_METHODS = ("cubic", "pchip", "linear")


@dataclass(frozen=True, eq=False)
class GapFill(Generic[Data]):
    """Result of :func:`fill_gaps`.

    Parameters
    ----------
    data
        The input with its short interior gaps filled (same type and shape).
    filled
        Boolean mask of the samples that were filled, the shape of the input's values
        (``(frames, points, 3)`` for a Motion, ``(frames, n)`` for Angles).
    """

    data: Data
    filled: np.ndarray

    @property
    def n_filled(self) -> int:
        """Number of filled samples (values, not frames)."""
        return int(self.filled.sum())


def fill_gaps(data: Data, /, *, max_gap_s: float = 0.1, rate_hz: float | None = None,
              method: Literal["cubic", "pchip", "linear"] = "cubic") -> GapFill[Data]:
    """Fill interior gaps of at most ``max_gap_s`` by spline interpolation over time.

    A gap is a run of non-finite samples with finite samples on both sides; it is
    filled when it has at most ``floor(max_gap_s · rate_hz)`` missing samples (0.1 s at
    100 Hz: 10 frames).  Longer gaps and gaps at either end stay NaN.  Each stretch of
    data joined by fillable gaps gets its own spline through all its finite samples,
    so a long gap cuts the spline and data across it do not interact.

    Parameters
    ----------
    data
        A :class:`~gaitscope.data.Motion`, :class:`~gaitscope.data.Angles` or an array
        with time on axis 0, shape ``(frames, ...)``.
    max_gap_s
        Longest gap filled, seconds (≥ 0; 0 fills nothing).
    rate_hz
        Sampling rate; required for arrays, taken from (and checked against) a
        container.
    method
        ``"cubic"``: not-a-knot cubic spline (:class:`scipy.interpolate.CubicSpline`;
        reproduces cubic polynomials exactly); ``"pchip"``: shape-preserving
        piecewise-cubic Hermite (no overshoot); ``"linear"``.

    Returns
    -------
    GapFill
        ``data`` (same type and shape as the input) and the ``filled`` mask.

    Examples
    --------
    >>> y = np.array([0.0, 1.0, np.nan, 27.0, 64.0, np.nan, np.nan])
    >>> fill_gaps(y, rate_hz=10.0, max_gap_s=0.1).data
    array([ 0.,  1.,  8., 27., 64., nan, nan])
    """
    values, rate, shape, rebuild = unwrap(data, rate_hz, 0, _OWNER)
    try:
        max_gap = float(max_gap_s)
    except (TypeError, ValueError):
        max_gap = np.nan
    if not np.isfinite(max_gap) or max_gap < 0:
        raise InvalidInput(f"expected a finite number ≥ 0, got {max_gap_s!r}", source=_OWNER,
                           field="max_gap_s")
    if method not in _METHODS:
        raise InvalidInput(f"expected one of {', '.join(_METHODS)}, got {method!r}",
                           source=_OWNER, field="method")
    max_frames = int(np.floor(max_gap * rate + 1e-9))
    out = values.copy()
    filled = np.zeros(values.shape, dtype=bool)
    t = np.arange(values.shape[0], dtype=float)
    for cols, mask in mask_groups(np.isfinite(values)):
        starts, stops = true_runs(~mask)
        interior = (starts > 0) & (stops < mask.size)
        short = interior & (stops - starts <= max_frames)
        if not short.any():
            continue
        gap_mask = np.zeros(mask.size, dtype=bool)
        for a, b in zip(starts[short], stops[short], strict=True):
            gap_mask[a:b] = True
        # stretches of data joined by fillable gaps: finite or short-gap samples
        for a, b in zip(*true_runs(mask | gap_mask), strict=True):
            inside = gap_mask[a:b]
            if not inside.any():
                continue
            known = mask[a:b]
            tk, yk = t[a:b][known], values[a:b][known][:, cols]
            tq = t[a:b][inside]
            rows = np.arange(a, b)[inside]
            out[np.ix_(rows, cols)] = _interpolator(method, tk, yk)(tq)
            filled[np.ix_(rows, cols)] = True
    return GapFill(rebuild(out), filled.reshape(shape))


def _interpolator(method: str, t: np.ndarray, y: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    # scipy.interpolate takes ~1 s to import: on use, so that the command line starts quickly
    from scipy.interpolate import CubicSpline, PchipInterpolator, make_interp_spline

    if method == "cubic" and t.size >= 3:
        return CubicSpline(t, y, axis=0, bc_type="not-a-knot")
    if method == "pchip" and t.size >= 3:
        return PchipInterpolator(t, y, axis=0)
    return make_interp_spline(t, y, k=1, axis=0)  # linear (or only two samples)

