"""One error hierarchy for the whole package.

Every error gaitscope raises on purpose derives from :class:`GaitscopeError`, so a
caller (the CLI above all) can turn any of them into one clear line.  Errors about
data carry the *source* (a file path, or the name of the container being built) and
the *field* that is wrong, and say what was expected and what was found.
"""

from __future__ import annotations

import os

__all__ = [
    "GaitscopeError",
    "InvalidInput",
    "CalibrationError",
    "MissingDependency",
]


class GaitscopeError(Exception):
    """Base class of every error gaitscope raises deliberately."""


class InvalidInput(GaitscopeError, ValueError):
    """Input data or a file is malformed, inconsistent or unreadable.

    Parameters
    ----------
    message
        What is wrong, e.g. ``"expected 3 columns per marker, got 2"``.
    source
        The file path (or container name) the problem was found in.
    field
        The field, key, column or parameter that is wrong, e.g. ``"POINT:RATE"``.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | os.PathLike[str] | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.source = None if source is None else os.fspath(source)
        self.field = field
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = [p for p in (self.source, self.field) if p]
        return ": ".join([*parts, self.message])

    def __reduce__(self):  # keep the keyword-only fields through pickling
        return (_rebuild_invalid_input, (type(self), self.message, self.source, self.field))


def _rebuild_invalid_input(cls, message, source, field):
    return cls(message, source=source, field=field)


class CalibrationError(GaitscopeError):
    """A calibration could not be computed or is unusable (too few views, diverged)."""


class MissingDependency(GaitscopeError, ImportError):
    """An optional extra (``[ml]``, ``[pose]``, ``[dist]``) is needed but not installed."""

    def __init__(self, package: str, extra: str) -> None:
        self.package = package
        self.extra = extra
        super().__init__(
            f"this feature needs the optional package {package!r}: "
            f"install it with `pip install 'gaitscope[{extra}]'`"
        )
