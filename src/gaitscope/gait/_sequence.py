"""Which of a trial's candidate events are steps: prominence and the order of gait.

Zeni's signals (heel and toe relative to the pelvis) swing by about a step length each
stride; on noisy markers (video-derived keypoints, a marker lost for a few frames)
they also wobble, and a wobble can be a local extremum.  The checks here keep the
candidates that behave like steps:

1. an extremum's prominence is at least ``relative_prominence`` × the median
   prominence of that foot's extrema of the same kind (a step moves the foot by a
   step length; a wobble by a fraction of it);
2. a foot's successive heel strikes are at least ``min_stride_fraction`` × its median
   stride apart (of two that are closer, the less prominent goes);
3. the two feet take turns: between two heel strikes of one foot there is one of the
   other unless one was lost, and a step (one foot's heel strike to the other's) is at
   least ``min_step_fraction`` × the median stride;
4. each foot leaves the floor once between its heel strikes: of two toe offs between
   the same heel strikes the more prominent stays.

Candidates are ``(frames, prominences)`` arrays per side; a check keeps positions in
order and only ever removes.
"""

from __future__ import annotations

import numpy as np

from gaitscope.gait._signals import SIDES_LR

Candidates = dict[str, tuple[np.ndarray, np.ndarray]]


def extrema(x: np.ndarray, *, distance: int, prominence: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """Interior local maxima of ``x``: sub-frame (parabolic) positions and prominences.

    Returns
    -------
    frames, prominences
        Each ``(extrema,)``; prominences in the units of ``x``.
    """
    from scipy.signal import find_peaks  # slow to import: on use

    idx, props = find_peaks(x, distance=max(1, distance), prominence=prominence)
    keep = (idx > 0) & (idx < len(x) - 1)
    idx, prom = idx[keep], props["prominences"][keep]
    a, b, c = x[idx - 1], x[idx], x[idx + 1]
    den = a - 2 * b + c
    delta = np.where(np.abs(den) > 1e-15, 0.5 * (a - c) / np.where(den == 0, 1, den), 0.0)
    return idx + np.clip(delta, -0.5, 0.5), np.asarray(prom, float)


def _prominent(c: tuple[np.ndarray, np.ndarray], fraction: float
               ) -> tuple[np.ndarray, np.ndarray]:
    f, p = c
    if len(p) < 2:
        return f, p
    keep = p >= fraction * np.median(p)
    return f[keep], p[keep]


def _spaced(c: tuple[np.ndarray, np.ndarray], min_gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Drop the less prominent of any two candidates closer than ``min_gap`` frames."""
    f, p = list(c[0]), list(c[1])
    k = 1
    while k < len(f):
        if f[k] - f[k - 1] < min_gap:
            drop = k if p[k] < p[k - 1] else k - 1
            del f[drop], p[drop]
            k = max(1, k - 1)
        else:
            k += 1
    return np.asarray(f, float), np.asarray(p, float)


def _median_stride(hs: Candidates) -> float:
    gaps = np.concatenate([np.diff(hs[s][0]) for s in SIDES_LR])
    return float(np.median(gaps)) if len(gaps) else float("nan")


def _alternate(hs: Candidates, min_step: float) -> Candidates:
    """Drop the less prominent heel strike of any step shorter than ``min_step`` frames."""
    f = np.concatenate([hs[s][0] for s in SIDES_LR])
    p = np.concatenate([hs[s][1] for s in SIDES_LR])
    side = np.array([s for s in SIDES_LR for _ in hs[s][0]], dtype=object)
    order = np.argsort(f)
    f, p, side = list(f[order]), list(p[order]), list(side[order])
    k = 1
    while k < len(f):
        if side[k] != side[k - 1] and f[k] - f[k - 1] < min_step:
            drop = k if p[k] < p[k - 1] else k - 1
            del f[drop], p[drop], side[drop]
            k = max(1, k - 1)
        else:
            k += 1
    f_arr, p_arr, s_arr = np.asarray(f, float), np.asarray(p, float), np.asarray(side, object)
    return {s: (f_arr[s_arr == s], p_arr[s_arr == s]) for s in SIDES_LR}


def _one_toe_off_per_stride(to: tuple[np.ndarray, np.ndarray], hs_frames: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray]:
    f, p = to
    if not len(f) or not len(hs_frames):
        return f, p
    slot = np.searchsorted(hs_frames, f)         # which inter-heel-strike interval
    keep = np.zeros(len(f), bool)
    for k in np.unique(slot):
        members = np.flatnonzero(slot == k)
        keep[members[np.argmax(p[members])]] = True
    return f[keep], p[keep]


def clean(hs: Candidates, to: Candidates, *, relative_prominence: float,
          min_stride_fraction: float, min_step_fraction: float
          ) -> tuple[Candidates, Candidates]:
    """The candidates that behave like steps (module notes, checks 1–4).

    Parameters
    ----------
    hs, to
        ``{"L": (frames, prominences), "R": ...}`` heel-strike and toe-off candidates.
    relative_prominence, min_stride_fraction, min_step_fraction
        The thresholds of checks 1–3 (0 turns a check off).

    Returns
    -------
    hs, to
        The kept candidates, same layout.
    """
    hs = {s: _prominent(hs[s], relative_prominence) for s in SIDES_LR}
    to = {s: _prominent(to[s], relative_prominence) for s in SIDES_LR}
    stride = _median_stride(hs)
    if np.isfinite(stride):
        hs = {s: _spaced(hs[s], min_stride_fraction * stride) for s in SIDES_LR}
        hs = _alternate(hs, min_step_fraction * stride)
    to = {s: _one_toe_off_per_stride(to[s], hs[s][0]) for s in SIDES_LR}
    return hs, to
