"""Zero-lag low-pass Butterworth filter with Winter's dual-pass cutoff correction."""

from __future__ import annotations

import operator

import numpy as np
from scipy.signal import butter, sosfiltfilt

from gaitscope.data.validate import positive_finite
from gaitscope.errors import InvalidInput
from gaitscope.filters._common import Data, mask_groups, runs, unwrap

__all__ = ["butterworth", "corrected_cutoff_hz"]

_OWNER = "filters.butterworth"


def corrected_cutoff_hz(cutoff_hz: float, rate_hz: float, order: int) -> float:
    """Cutoff of the single-pass design that puts the dual pass's -3 dB point at ``cutoff_hz``.

    A digital Butterworth filter of order ``n`` has ``|H|^2 = 1 / (1 + (tan(πf/fs) /
    tan(πf_d/fs))^(2n))``; run forward and backward its power gain is ``|H|^4``, which is
    one half where ``tan(πf/fs) = C tan(πf_d/fs)`` with Winter's correction factor
    ``C = (2^(1/2) - 1)^(1/(2n))`` (Winter, *Biomechanics and Motor Control of Human
    Movement*, 4th ed., 2009, §3.4.4.4: ``C = 0.802`` for ``n = 2``).  So the design
    cutoff is ``f_d = fs/π · arctan(tan(π f_c / fs) / C)``.

    Parameters
    ----------
    cutoff_hz
        Wanted -3 dB point of the zero-lag (dual-pass) filter.
    rate_hz
        Sampling rate.
    order
        Order ``n`` of the single-pass design (half the zero-lag filter's order).
    """
    c = (np.sqrt(2.0) - 1.0) ** (1.0 / (2 * order))
    return float(rate_hz / np.pi * np.arctan(np.tan(np.pi * cutoff_hz / rate_hz) / c))


def butterworth(data: Data, /, rate_hz: float | None = None, *, cutoff_hz: float = 6.0,
                order: int = 4, axis: int = 0) -> Data:
    """Zero-lag low-pass Butterworth filter (forward and backward pass).

    ``order`` follows the biomechanics convention: it is the order of the whole
    zero-lag filter, so the default ``order=4`` is Winter's "fourth-order zero-lag
    Butterworth": a 2nd-order design run forward and backward (``sosfiltfilt``),
    rolling off at ``20·order`` dB/decade.  ``cutoff_hz`` is the -3 dB point of that
    dual-pass filter: the single-pass design cutoff is raised by Winter's correction
    (:func:`corrected_cutoff_hz`), so a sine at ``cutoff_hz`` leaves with amplitude
    ``1/√2``; without it the dual pass would be at -6 dB there.

    Missing samples are never spread: each contiguous run of finite samples is
    filtered on its own, with ``sosfiltfilt``'s odd-extension padding; runs no longer
    than the padding (``3·(2s + 1)`` samples for ``s`` second-order sections: 9 for
    the default) are returned unfiltered, and non-finite
    samples stay where they are.

    Parameters
    ----------
    data
        A :class:`~gaitscope.data.Motion` (positions ``(frames, points, 3)``), an
        :class:`~gaitscope.data.Angles` (``(frames, n)``) or an array with time on
        ``axis``.
    rate_hz
        Sampling rate; required for arrays, taken from (and checked against) a
        container.
    cutoff_hz
        -3 dB frequency of the zero-lag filter, ``0 < cutoff_hz < rate_hz / 2``.
    order
        Order of the zero-lag filter, an even number ≥ 2 (the design order is half).
    axis
        Time axis of an array (containers: must be 0).

    Returns
    -------
    Motion, Angles or numpy.ndarray
        Same type and shape as ``data``, filtered (a new object).

    Examples
    --------
    >>> t = np.arange(200) / 100.0
    >>> y = butterworth(np.sin(2 * np.pi * t), rate_hz=100.0, cutoff_hz=6.0)
    >>> y.shape
    (200,)
    """
    values, rate, _, rebuild = unwrap(data, rate_hz, axis, _OWNER)
    cutoff = positive_finite(cutoff_hz, _OWNER, "cutoff_hz")
    if cutoff >= rate / 2:
        raise InvalidInput(f"must be below the Nyquist frequency {rate / 2:g} Hz, "
                           f"got {cutoff:g}", source=_OWNER, field="cutoff_hz")
    try:
        order = operator.index(order)
    except TypeError:
        raise InvalidInput(f"expected an even integer ≥ 2, got {order!r}", source=_OWNER,
                           field="order") from None
    if order < 2 or order % 2:
        raise InvalidInput(f"expected an even integer ≥ 2 (the zero-lag order), got {order}",
                           source=_OWNER, field="order")
    return rebuild(_zero_lag(values, rate, cutoff, order // 2))


def _zero_lag(values: np.ndarray, rate_hz: float, cutoff_hz: float, design_order: int, *,
              correct: bool = True) -> np.ndarray:
    """Forward-backward Butterworth low-pass of each finite run of ``(time, columns)`` values.

    The core of :func:`butterworth`, without its checks (``0 < cutoff_hz < rate_hz / 2``
    and ``design_order ≥ 1`` are the caller's).  ``correct=False`` designs at
    ``cutoff_hz`` itself, without Winter's correction, so the dual pass is at -6 dB
    there.  Runs no longer than ``sosfiltfilt``'s default padding are left as they are.

    Returns
    -------
    numpy.ndarray
        A new ``(time, columns)`` array.
    """
    design_hz = corrected_cutoff_hz(cutoff_hz, rate_hz, design_order) if correct else cutoff_hz
    sos = butter(design_order, design_hz, fs=rate_hz, output="sos")
    padlen = 3 * (2 * len(sos) + 1)  # sosfiltfilt's default padding
    out = values.copy()
    for cols, mask in mask_groups(np.isfinite(values)):
        starts, stops = runs(mask)
        for a, b in zip(starts, stops, strict=True):
            if b - a > padlen:
                out[a:b, cols] = sosfiltfilt(sos, values[a:b, cols], axis=0, padlen=padlen)
    return out
