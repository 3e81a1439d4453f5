"""Time-axis behaviour shared by every sampled container (time is axis 0 or 1)."""

from __future__ import annotations

import numpy as np

from gaitscope.errors import InvalidInput


class TimeAxis:
    """Mixin: ``rate_hz``, ``t0_s`` and a time axis of ``n_frames`` samples.

    Subclasses define ``n_frames``.  Sample ``i`` is at ``t0_s + i / rate_hz``.
    """

    rate_hz: float
    t0_s: float

    @property
    def n_frames(self) -> int:  # pragma: no cover - overridden
        raise NotImplementedError

    @property
    def times_s(self) -> np.ndarray:
        """Sample times, shape ``(frames,)``, in seconds."""
        return self.t0_s + np.arange(self.n_frames) / self.rate_hz

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample, in seconds."""
        return max(self.n_frames - 1, 0) / self.rate_hz

    def frame_at(self, time_s: float) -> int:
        """Index of the sample nearest to ``time_s`` (clipped to the recording)."""
        i = int(round((time_s - self.t0_s) * self.rate_hz))
        return min(max(i, 0), max(self.n_frames - 1, 0))


def resample_linear(values: np.ndarray, times_s: np.ndarray, new_times_s: np.ndarray,
                    axis: int = 0) -> np.ndarray:
    """Linearly interpolate ``values`` sampled at ``times_s`` onto ``new_times_s``.

    Vectorised over every other axis.  A new sample next to a NaN neighbour is NaN
    (gaps are not bridged; gap filling belongs to :mod:`gaitscope.filters`).  Times
    outside ``[times_s[0], times_s[-1]]`` give NaN.

    Parameters
    ----------
    values
        Array with the time axis at ``axis``.
    times_s
        Increasing sample times, shape ``(n,)``.
    new_times_s
        Target times, shape ``(m,)``.
    """
    v = np.moveaxis(np.asarray(values, dtype=float), axis, 0)
    t = np.asarray(times_s, dtype=float)
    tn = np.asarray(new_times_s, dtype=float)
    if v.shape[0] != t.shape[0]:
        raise InvalidInput(f"{v.shape[0]} samples but {t.shape[0]} times", field="times_s")
    if t.shape[0] == 0:
        return np.moveaxis(np.full((tn.shape[0],) + v.shape[1:], np.nan), 0, axis)
    if t.shape[0] == 1:
        out = np.where((tn == t[0]).reshape((-1,) + (1,) * (v.ndim - 1)), v[:1], np.nan)
        return np.moveaxis(out, 0, axis)
    i = np.clip(np.searchsorted(t, tn, side="right") - 1, 0, t.shape[0] - 2)
    w = np.clip((tn - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    shape = (-1,) + (1,) * (v.ndim - 1)
    w = w.reshape(shape)
    lo, hi = v[i], v[i + 1]
    # exact hits keep their sample even when the neighbour is NaN
    out = np.where(w == 0, lo, np.where(w == 1, hi, lo * (1 - w) + hi * w))
    eps = 1e-9 * (t[-1] - t[0])
    outside = ((tn < t[0] - eps) | (tn > t[-1] + eps)).reshape(shape)
    out = np.where(outside, np.nan, out)
    return np.moveaxis(out, 0, axis)
