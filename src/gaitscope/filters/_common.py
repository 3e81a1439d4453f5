"""Helpers shared by the filters: container unwrapping, finite runs, column grouping."""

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
    """Group the columns of a ``(time, columns)`` finiteness mask by identical pattern.

    Yields ``(columns, mask)``: the column indices sharing one pattern and that
    pattern, shape ``(time,)``, so each pattern's runs are found once (the three
    axes of a point, or points always seen together, share one).
    """
    if finite.size == 0:
        return
    patterns, inverse = np.unique(finite.T, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    for g, mask in enumerate(patterns):
        yield np.flatnonzero(inverse == g), mask


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and stop indices of the runs of ``True`` in a 1-D boolean mask."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.diff(padded)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
