"""Joint and segment angles over time."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from gaitscope.data.timeseries import TimeAxis, resample_linear
from gaitscope.data.validate import (
    check_size,
    finite,
    frozen_array,
    names_tuple,
    positive_finite,
    set_frozen,
)
from gaitscope.errors import InvalidInput

__all__ = ["Angles"]


@dataclass(frozen=True, eq=False)
class Angles(TimeAxis):
    """Angle time series in degrees (the clinical convention).

    Parameters
    ----------
    deg
        Shape ``(frames, n)``, degrees; NaN where unknown.
    names
        One unique name per column, e.g. ``knee_flexion_r`` (see
        :data:`gaitscope.skeleton.ANGLE_NAMES` for the canonical set).
    rate_hz
        Sampling rate, finite and > 0.
    t0_s
        Time of the first sample.
    """

    deg: np.ndarray
    names: tuple[str, ...]
    rate_hz: float
    t0_s: float = 0.0

    def __post_init__(self) -> None:
        owner = "Angles"
        deg = frozen_array(self.deg, owner, "deg", ndim=2)
        names = names_tuple(self.names, owner)
        check_size(deg, 1, len(names), owner, "deg", "names")
        set_frozen(self, "deg", deg)
        set_frozen(self, "names", names)
        set_frozen(self, "rate_hz", positive_finite(self.rate_hz, owner, "rate_hz"))
        set_frozen(self, "t0_s", finite(self.t0_s, owner, "t0_s"))

    @property
    def n_frames(self) -> int:
        return self.deg.shape[0]

    def __len__(self) -> int:
        return self.n_frames

    def __repr__(self) -> str:
        return f"Angles({self.n_frames} frames × {len(self.names)} angles @ {self.rate_hz:g} Hz)"

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise InvalidInput(f"no angle named {name!r}", source="Angles", field="names") from None

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> np.ndarray:
        """One angle, shape ``(frames,)``, degrees."""
        return self.deg[:, self.index(name)]

    def select(self, names: Iterable[str]) -> Angles:
        names = tuple(names)
        return replace(self, deg=self.deg[:, [self.index(n) for n in names]], names=names)

    def radians(self) -> np.ndarray:
        """All angles in radians, shape ``(frames, n)``."""
        return np.deg2rad(self.deg)

    def resample(self, rate_hz: float) -> Angles:
        """Linear resampling over the same time span (NaN not bridged)."""
        rate_hz = positive_finite(rate_hz, "Angles.resample", "rate_hz")
        n = int(np.floor(self.duration_s * rate_hz + 1e-9)) + 1 if self.n_frames else 0
        new_t = self.t0_s + np.arange(n) / rate_hz
        return replace(self, deg=resample_linear(self.deg, self.times_s, new_t), rate_hz=rate_hz)
