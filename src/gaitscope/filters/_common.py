"""Helpers shared by the filters: container unwrapping, runs of True, column grouping.

:func:`true_runs` and :func:`mask_groups` are public (re-exported by
:mod:`gaitscope.filters`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any, NamedTuple, TypeVar

import numpy as np

from gaitscope.data.angles import Angles
from gaitscope.data.motion import Motion
from gaitscope.data.validate import positive_finite
from gaitscope.errors import InvalidInput

Data = TypeVar("Data", Motion, Angles, np.ndarray)


class Unwrapped(NamedTuple):
    """Values as ``(time, columns)``, rate, the ``(time, ...)`` shape, a rebuilder."""

    values: np.ndarray
    rate_hz: float
    shape: tuple[int, ...]
    rebuild: Callable[[np.ndarray], Any]


def unwrap(data: Data, rate_hz: float | None, axis: int, owner: str) -> Unwrapped:
    """The values of ``data`` as ``(time, columns)`` floats, its rate and a rebuilder.

    Motion and Angles carry their own rate (time is axis 0, ``axis`` must be 0);
    a ``rate_hz`` given with them must agree.  Arrays need ``rate_hz`` and may have
    their time axis anywhere.  The rebuilder turns a ``(time, columns)`` result back
    into the type and shape of ``data``.
    """
    if isinstance(data, Motion | Angles):
        if axis != 0:
            raise InvalidInput(f"time is axis 0 of a {type(data).__name__}, got axis={axis}",
                               source=owner, field="axis")
        own = data.rate_hz
        if rate_hz is not None and not np.isclose(positive_finite(rate_hz, owner, "rate_hz"),
                                                  own, rtol=1e-9):
            raise InvalidInput(f"{type(data).__name__} is sampled at {own:g} Hz, "
                               f"got rate_hz={rate_hz!r}", source=owner, field="rate_hz")
        values = data.positions if isinstance(data, Motion) else data.deg
        shape = values.shape

        def rebuild(out: np.ndarray) -> Data:
            field = "positions" if isinstance(data, Motion) else "deg"
            return replace(data, **{field: out.reshape(shape)})

        return Unwrapped(_columns(values).astype(float), own, shape, rebuild)
    if rate_hz is None:
        raise InvalidInput("needed for a plain array", source=owner, field="rate_hz")
    rate = positive_finite(rate_hz, owner, "rate_hz")
    try:
        arr = np.asarray(data, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"cannot be read as float: {exc}", source=owner,
                           field="data") from None
    if arr.ndim == 0:
        raise InvalidInput("expected an array with a time axis, got a scalar", source=owner,
                           field="data")
    if not -arr.ndim <= axis < arr.ndim:
        raise InvalidInput(f"out of range for shape {arr.shape}", source=owner, field="axis")
    moved = np.moveaxis(arr, axis, 0)
    shape = moved.shape

    def rebuild_array(out: np.ndarray) -> np.ndarray:
        return np.moveaxis(out.reshape(shape), 0, axis)

    return Unwrapped(_columns(moved).copy(), rate, shape, rebuild_array)


def _columns(values: np.ndarray) -> np.ndarray:
    """``(time, ...)`` → ``(time, columns)`` (also for zero-size arrays)."""
    return values.reshape(values.shape[0], int(np.prod(values.shape[1:], dtype=int)))


def mask_groups(finite: np.ndarray) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Group the columns of a ``(time, columns)`` boolean mask by identical pattern.

    Each distinct column pattern is yielded once, so its runs are found once (the
    three axes of a point, or points always seen together, share one).

    Parameters
    ----------
    finite
        Boolean mask ``(time, columns)``, typically ``np.isfinite(values)``.

    Yields
    ------
    columns : numpy.ndarray
        Indices ``(k,)`` of the columns sharing one pattern, increasing.
    mask : numpy.ndarray
        That pattern, ``(time,)`` bool.  Nothing is yielded for an empty mask.

    Examples
    --------
    >>> m = np.array([[True, False, True], [False, False, False]])
    >>> [(c.tolist(), p.tolist()) for c, p in mask_groups(m)]
    [([1], [False, False]), ([0, 2], [True, False])]
    """
    finite = np.asarray(finite, dtype=bool)
    if finite.ndim != 2:
        raise InvalidInput(f"expected a (time, columns) mask, got shape {finite.shape}",
                           source="filters.mask_groups", field="finite")
    if finite.size == 0:
        return
    patterns, inverse = np.unique(finite.T, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    for g, mask in enumerate(patterns):
        yield np.flatnonzero(inverse == g), mask


def true_runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end indices of the runs of ``True`` in a 1-D mask.

    Run ``k`` is ``mask[starts[k]:ends[k]]``: ``starts`` is inclusive, ``ends``
    exclusive, so ``ends - starts`` are the run lengths.

    Parameters
    ----------
    mask
        Shape ``(n,)``, read as bool.

    Returns
    -------
    starts, ends : numpy.ndarray
        Integer arrays ``(runs,)``, increasing; empty when ``mask`` has no ``True``.

    Examples
    --------
    >>> true_runs(np.array([True, True, False, True]))
    (array([0, 3]), array([2, 4]))
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 1:
        raise InvalidInput(f"expected a 1-D mask, got shape {m.shape}",
                           source="filters.true_runs", field="mask")
    padded = np.concatenate([[False], m, [False]])
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return edges[::2], edges[1::2]
