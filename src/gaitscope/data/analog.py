"""Analog channels (force plates, EMG ...) recorded beside the markers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data.timeseries import TimeAxis
from gaitscope.data.validate import (
    check_size,
    finite,
    frozen_array,
    names_tuple,
    positive_finite,
    set_frozen,
)
from gaitscope.errors import InvalidInput

__all__ = ["Analog"]


@dataclass(frozen=True, eq=False)
class Analog(TimeAxis):
    """Analog channels in their recorded physical units (after scale and offset).

    Parameters
    ----------
    values
        Shape ``(samples, channels)``.
    names
        Unique channel names.
    units
        One unit string per channel (``"N"``, ``"Nmm"``, ``"V"`` ...).
    rate_hz
        Sampling rate (often a multiple of the marker rate).
    t0_s
        Time of the first sample.
    """

    values: np.ndarray
    names: tuple[str, ...]
    units: tuple[str, ...]
    rate_hz: float
    t0_s: float = 0.0

    def __post_init__(self) -> None:
        owner = "Analog"
        values = frozen_array(self.values, owner, "values", ndim=2)
        names = names_tuple(self.names, owner)
        units = tuple(str(u) for u in self.units)
        check_size(values, 1, len(names), owner, "values", "names")
        if len(units) != len(names):
            raise InvalidInput(f"expected {len(names)} units, got {len(units)}",
                               source=owner, field="units")
        set_frozen(self, "values", values)
        set_frozen(self, "names", names)
        set_frozen(self, "units", units)
        set_frozen(self, "rate_hz", positive_finite(self.rate_hz, owner, "rate_hz"))
        set_frozen(self, "t0_s", finite(self.t0_s, owner, "t0_s"))

    @property
    def n_frames(self) -> int:
        return self.values.shape[0]

    def __repr__(self) -> str:
        return f"Analog({self.n_frames} samples × {len(self.names)} channels @ {self.rate_hz:g} Hz)"

    def __getitem__(self, name: str) -> np.ndarray:
        """One channel, shape ``(samples,)``."""
        if name not in self.names:
            raise InvalidInput(f"no channel named {name!r}", source="Analog", field="names")
        return self.values[:, self.names.index(name)]
