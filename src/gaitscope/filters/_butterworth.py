"""Zero-lag low-pass Butterworth filters.

- :func:`lowpass`: the plain forward-backward filter of an array, designed at the
  cutoff itself (-6 dB there), NaN-aware by finite runs;
- :func:`butterworth`: the biomechanics convention on top of it (zero-lag order,
  Winter's dual-pass cutoff correction, containers kept).
"""

from __future__ import annotations

import operator

import numpy as np

from gaitscope.data.validate import positive_finite
from gaitscope.errors import InvalidInput
from gaitscope.filters._common import Data, mask_groups, true_runs, unwrap

__all__ = ["butterworth", "corrected_cutoff_hz", "lowpass"]

_OWNER = "filters.butterworth"
_LOWPASS = "filters.lowpass"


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
    order = _whole(order, _OWNER, "order", "an even integer ≥ 2")
    if order < 2 or order % 2:
        raise InvalidInput(f"expected an even integer ≥ 2 (the zero-lag order), got {order}",
                           source=_OWNER, field="order")
    design_hz = corrected_cutoff_hz(cutoff, rate, order // 2)
    return rebuild(lowpass(values, rate, design_hz, order=order // 2))


def lowpass(values: np.ndarray, rate_hz: float, cutoff_hz: float, *, order: int = 2,
            axis: int = 0, padlen: int | None = None) -> np.ndarray:
    """Zero-lag low-pass: a Butterworth design run forward and backward (``sosfiltfilt``).

    The digital Butterworth low-pass of order ``n = order`` designed at ``cutoff_hz``
    has ``|H(f)|² = 1 / (1 + (tan(πf/fs) / tan(πf_c/fs))^(2n))``; run forward and
    backward the phase cancels and the amplitude gain is ``|H(f)|²``, so a sine at
    ``cutoff_hz`` leaves with amplitude ``1/2`` (-6 dB).  No cutoff correction is
    applied: :func:`butterworth` adds Winter's to put -3 dB at the cutoff.

    Missing samples are never spread: each contiguous run of finite samples of each
    column is filtered on its own (columns with the same pattern together), with odd
    extension of ``padlen`` samples at its ends; runs no longer than ``padlen`` are
    returned unfiltered, and non-finite samples stay where they are.

    Parameters
    ----------
    values
        Samples with time on ``axis``, any shape ``(..., time, ...)``.
    rate_hz
        Sampling rate ``fs``.
    cutoff_hz
        Design cutoff ``f_c`` of the single pass, ``0 < cutoff_hz < rate_hz / 2``.
    order
        Order ``n ≥ 1`` of the single-pass design (the zero-lag filter rolls off at
        ``40·n`` dB/decade).
    axis
        Time axis of ``values``.
    padlen
        Odd-extension samples at each end of a run; ``None``: ``3·(2s + 1)`` for the
        ``s = ⌈n/2⌉`` second-order sections of the design (9 for ``n ≤ 2``).

    Returns
    -------
    numpy.ndarray
        Float array of the shape of ``values``, filtered (a new array).

    Examples
    --------
    >>> t = np.arange(1000) / 100.0
    >>> y = lowpass(np.sin(2 * np.pi * 5.0 * t), 100.0, 5.0)
    >>> round(float(np.abs(y[300:700]).max()), 3)
    0.5
    """
    rate = positive_finite(rate_hz, _LOWPASS, "rate_hz")
    cutoff = positive_finite(cutoff_hz, _LOWPASS, "cutoff_hz")
    if cutoff >= rate / 2:
        raise InvalidInput(f"must be below the Nyquist frequency {rate / 2:g} Hz, "
                           f"got {cutoff:g}", source=_LOWPASS, field="cutoff_hz")
    order = _whole(order, _LOWPASS, "order", "an integer ≥ 1")
    if order < 1:
        raise InvalidInput(f"expected an integer ≥ 1, got {order}", source=_LOWPASS,
                           field="order")
    columns, _, _, rebuild = unwrap(values, rate, axis, _LOWPASS)
    # scipy.signal takes seconds to import (scipy ≥ 1.15): on use, so that the command
    # line starts quickly
    from scipy.signal import butter, sosfiltfilt

    sos = butter(order, cutoff, fs=rate, output="sos")
    if padlen is None:
        padlen = 3 * (2 * len(sos) + 1)  # sosfiltfilt's default for full sections
    else:
        padlen = _whole(padlen, _LOWPASS, "padlen", "an integer ≥ 0")
        if padlen < 0:
            raise InvalidInput(f"expected an integer ≥ 0, got {padlen}", source=_LOWPASS,
                               field="padlen")
    out = columns.copy()
    for cols, mask in mask_groups(np.isfinite(columns)):
        for a, b in zip(*true_runs(mask), strict=True):
            if b - a > padlen:
                out[a:b, cols] = sosfiltfilt(sos, columns[a:b, cols], axis=0, padlen=padlen)
    return rebuild(out)


def _whole(value: object, owner: str, field: str, expected: str) -> int:
    """``value`` as an ``int`` (``operator.index``), else :class:`InvalidInput`."""
    try:
        return operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise InvalidInput(f"expected {expected}, got {value!r}", source=owner,
                           field=field) from None
