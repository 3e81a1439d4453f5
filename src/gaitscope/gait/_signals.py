"""Kinematic signals shared by the event detectors: foot points, progression, peaks."""

from __future__ import annotations

import numpy as np

from gaitscope.data.events import Events
from gaitscope.data.motion import Motion
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.filters import lowpass
from gaitscope.gait._pelvis import pelvis_point
from gaitscope.skeleton import canonical_names

SIDES_LR = ("L", "R")


# --- shared helpers -------------------------------------------------------------------
def _motion_of(data: Trial | Motion, owner: str) -> Motion:
    motion = data.motion if isinstance(data, Trial) else data
    if not isinstance(motion, Motion):
        raise InvalidInput(f"expected a Trial or Motion, got {type(data).__name__}",
                           source=owner, field="data")
    return motion.rename(dict(zip(motion.names, canonical_names(motion.names), strict=True)))


def _fill(x: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN runs along axis 0 (ends held), shape kept."""
    x = np.array(x, dtype=float)
    flat = x.reshape(x.shape[0], -1)
    t = np.arange(x.shape[0])
    for j in range(flat.shape[1]):
        ok = np.isfinite(flat[:, j])
        if ok.sum() >= 2 and not ok.all():
            flat[:, j] = np.interp(t, t[ok], flat[ok, j])
    return flat.reshape(x.shape)


def _lowpass(x: np.ndarray, rate_hz: float, cutoff_hz: float | None) -> np.ndarray:
    """Zero-lag Butterworth low-pass along axis 0 (NaN gaps bridged first), shape kept.

    2nd order run forwards and backwards (4th order overall), designed at ``cutoff_hz``
    itself (:func:`~gaitscope.filters.lowpass`): unlike
    :func:`~gaitscope.filters.butterworth` there is no Winter correction,
    so the dual pass is at -6 dB there (the detectors' defaults and tested tolerances
    assume this).  ``cutoff_hz=None``, a cut-off at or above Nyquist, or fewer than 16
    frames leave ``x`` unfiltered; so does a point seen in fewer than two frames.
    """
    x = _fill(x)
    if cutoff_hz is None or cutoff_hz >= 0.5 * rate_hz or x.shape[0] < 16:
        return x
    return lowpass(x, rate_hz, cutoff_hz, order=2)


def foot_points(data: Trial | Motion) -> dict[str, np.ndarray]:
    """Heel, toe and pelvis reference trajectories.

    Parameters
    ----------
    data
        A Trial or Motion with ``heel_l/r`` and ``toe_l/r`` (PiG ``LHEE``/``LTOE``...)
        and pelvis markers (:func:`~gaitscope.gait._pelvis.pelvis_point`: the
        sacrum, PSIS, hips or ASIS, whichever each frame shows).

    Returns
    -------
    dict
        ``heel_L, toe_L, heel_R, toe_R, pelvis`` → ``(frames, 3)`` metres (NaN kept).
    """
    m = _motion_of(data, "gait.events")
    out: dict[str, np.ndarray] = {}
    for s in SIDES_LR:
        for part in ("heel", "toe"):
            name = f"{part}_{s.lower()}"
            if name not in m:
                raise InvalidInput(f"needs marker {name!r} (PiG {s}{part[:3].upper()}); "
                                   f"have {', '.join(m.names[:12])}...", source="gait.events",
                                   field="names")
            out[f"{part}_{s}"] = m[name]
    pelvis = pelvis_point(m)
    if pelvis is None:
        raise InvalidInput("needs a pelvis point: sacrum/SACR, PSIS, hip or ASIS markers",
                           source="gait.events", field="names")
    out["pelvis"] = pelvis
    return out


def progression_xy(pelvis_m: np.ndarray, rate_hz: float, *, window_s: float = 1.0
                   ) -> np.ndarray:
    """Walking direction in the floor plane, frame by frame.

    The pelvis' horizontal velocity averaged over a centred ``window_s`` (about one
    stride, so the pelvis' side-to-side sway cancels); frames where the pelvis barely
    moves take the whole trial's mean direction.

    Parameters
    ----------
    pelvis_m
        Shape ``(frames, 3)``, metres.
    rate_hz
        Sampling rate.
    window_s
        Averaging window, seconds.

    Returns
    -------
    numpy.ndarray
        Shape ``(frames, 2)``: unit vectors (x, y).
    """
    p = _fill(np.asarray(pelvis_m, float)[:, :2])
    if not np.isfinite(p).all():
        raise InvalidInput("the pelvis point is missing in (almost) every frame",
                           source="gait.events", field="pelvis")
    v = np.gradient(p, axis=0) * rate_hz
    w = max(1, int(round(window_s * rate_hz)))
    kernel = np.ones(w) / w
    vs = np.column_stack([np.convolve(np.pad(v[:, k], (w // 2, w - 1 - w // 2), mode="edge"),
                                      kernel, mode="valid") for k in range(2)])
    total = p[-1] - p[0]
    norm_total = np.linalg.norm(total)
    mean_dir = total / norm_total if norm_total > 1e-9 else np.array([1.0, 0.0])
    speed = np.linalg.norm(vs, axis=1)
    u = np.where(speed[:, None] > 0.1, vs / np.maximum(speed, 1e-12)[:, None], mean_dir)
    return u


def _peaks(x: np.ndarray, *, distance: int, prominence: float) -> np.ndarray:
    """Interior local maxima of ``x`` with sub-frame (parabolic) positions, in frames."""
    # scipy.signal takes seconds to import (scipy ≥ 1.15): on use, so that the command
    # line starts quickly
    from scipy.signal import find_peaks

    idx, _ = find_peaks(x, distance=max(1, distance), prominence=prominence)
    idx = idx[(idx > 0) & (idx < len(x) - 1)]
    a, b, c = x[idx - 1], x[idx], x[idx + 1]
    den = a - 2 * b + c
    delta = np.where(np.abs(den) > 1e-15, 0.5 * (a - c) / np.where(den == 0, 1, den), 0.0)
    return idx + np.clip(delta, -0.5, 0.5)


def _events(times: dict[tuple[str, str], np.ndarray]) -> Events:
    t, side, kind = [], [], []
    for (s, k), ts in times.items():
        t += list(ts)
        side += [s] * len(ts)
        kind += [k] * len(ts)
    return Events(np.asarray(t, float), np.asarray(side, dtype=object),
                  np.asarray(kind, dtype=object))


# --- Zeni 2008 ------------------------------------------------------------------------
