"""Validation helpers shared by the containers of :mod:`gaitscope.data`.

Each helper raises :class:`~gaitscope.errors.InvalidInput` naming the container
(``owner``) and the field, with what was expected and what was found.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from gaitscope.errors import InvalidInput


def frozen_array(
    value: object,
    owner: str,
    field: str,
    *,
    ndim: int,
    last: Sequence[int | None] = (),
    dtype: type = np.float64,
) -> np.ndarray:
    """Copy ``value`` into a read-only array and check its rank and trailing sizes.

    Parameters
    ----------
    value
        Anything :func:`numpy.asarray` accepts.
    ndim
        Required number of dimensions.
    last
        Required sizes of the trailing dimensions (``None`` = any), e.g. ``(3,)``
        for ``(frames, points, 3)``.
    """
    try:
        arr = np.array(value, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"cannot be read as {np.dtype(dtype).name}: {exc}",
                           source=owner, field=field) from None
    if arr.ndim != ndim:
        raise InvalidInput(f"expected {ndim} dimensions, got shape {arr.shape}",
                           source=owner, field=field)
    for axis, size in zip(range(ndim - len(last), ndim), last, strict=True):
        if size is not None and arr.shape[axis] != size:
            raise InvalidInput(f"expected size {size} on axis {axis}, got shape {arr.shape}",
                               source=owner, field=field)
    if arr.dtype.kind == "f" and np.isinf(arr).any():
        raise InvalidInput("contains infinite values (use NaN for missing data)",
                           source=owner, field=field)
    arr.setflags(write=False)
    return arr


def check_size(arr: np.ndarray, axis: int, size: int, owner: str, field: str, what: str) -> None:
    """Require ``arr.shape[axis] == size``; ``what`` says where ``size`` comes from."""
    if arr.shape[axis] != size:
        raise InvalidInput(f"axis {axis} has {arr.shape[axis]} entries but {what} has {size}",
                           source=owner, field=field)


def names_tuple(names: Iterable[object], owner: str, field: str = "names") -> tuple[str, ...]:
    """Return ``names`` as a tuple of non-empty, unique strings."""
    if isinstance(names, str):
        raise InvalidInput("expected a sequence of names, got a single string",
                           source=owner, field=field)
    out = tuple(names)
    for n in out:
        if not isinstance(n, str) or not n:
            raise InvalidInput(f"every name must be a non-empty string, got {n!r}",
                               source=owner, field=field)
    if len(set(out)) != len(out):
        seen: set[str] = set()
        dupes = sorted({n for n in out if n in seen or seen.add(n)})
        raise InvalidInput(f"names must be unique; repeated: {', '.join(dupes)}",
                           source=owner, field=field)
    return out


def positive_finite(value: object, owner: str, field: str) -> float:
    """Return ``value`` as a float that is finite and > 0."""
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=owner, field=field) from None
    if not math.isfinite(out) or out <= 0:
        raise InvalidInput(f"must be finite and > 0, got {out!r}", source=owner, field=field)
    return out


def finite(value: object, owner: str, field: str) -> float:
    """Return ``value`` as a finite float."""
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=owner, field=field) from None
    if not math.isfinite(out):
        raise InvalidInput(f"must be finite, got {out!r}", source=owner, field=field)
    return out


def positive_or_nan(value: object, owner: str, field: str) -> float:
    """Return ``value`` as a float that is > 0 and finite, or NaN (unknown)."""
    if value is None:
        return math.nan
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=owner, field=field) from None
    if math.isnan(out):
        return out
    if not math.isfinite(out) or out <= 0:
        raise InvalidInput(f"must be > 0 (or NaN if unknown), got {out!r}",
                           source=owner, field=field)
    return out


def set_frozen(obj: object, name: str, value: object) -> None:
    """Assign a normalised field inside a frozen dataclass's ``__post_init__``."""
    object.__setattr__(obj, name, value)


class ReadOnlyDict(dict):
    """A dict that refuses changes after construction, and still pickles.

    (``types.MappingProxyType`` cannot be pickled, which would keep containers out
    of process pools and Dask workers.)
    """

    def _refuse(self, *args, **kwargs):
        raise TypeError("this mapping is read-only")

    __setitem__ = __delitem__ = __ior__ = _refuse
    update = pop = popitem = clear = setdefault = _refuse

    def __reduce__(self):
        return (ReadOnlyDict, (dict(self),))

    def __repr__(self) -> str:
        return f"ReadOnlyDict({dict.__repr__(self)})"


def rigid_pose(R: object, t: object, owner: str, *, atol: float = 1e-6
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(R (3, 3), t (3,))`` as float arrays, checked: ``R`` a proper rotation (R Rᵀ = I
    within ``atol``, det = +1), ``t`` three finite numbers."""
    R = np.asarray(R, dtype=float)
    t = np.asarray(t, dtype=float).reshape(-1)
    if R.shape != (3, 3) or not np.isfinite(R).all() \
            or not np.allclose(R @ R.T, np.eye(3), atol=atol) or np.linalg.det(R) < 0:
        raise InvalidInput("must be a proper rotation matrix (3, 3)", source=owner, field="R")
    if t.shape != (3,) or not np.isfinite(t).all():
        raise InvalidInput(f"expected 3 finite numbers, got {t.tolist()}", source=owner,
                           field="t")
    return R, t
