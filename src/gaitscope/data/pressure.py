"""Plantar-pressure walkway recordings."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gaitscope.data.timeseries import TimeAxis
from gaitscope.data.validate import finite, frozen_array, positive_finite, set_frozen
from gaitscope.errors import InvalidInput

__all__ = ["Pressure"]


@dataclass(frozen=True, eq=False)
class Pressure(TimeAxis):
    """Pressure frames of a sensor mat.

    Parameters
    ----------
    kpa
        Shape ``(frames, rows, cols)``, kilopascals, ≥ 0; NaN for dead sensels.
    rate_hz
        Frame rate, finite and > 0.
    pitch_m
        Sensel spacing in metres: one number (square sensels) or ``(row, col)``
        spacings.  Row ``r`` lies at ``r * pitch_m[0]`` along the mat; column ``c``
        at ``c * pitch_m[1]`` across it.
    t0_s
        Time of the first frame.
    """

    kpa: np.ndarray
    rate_hz: float
    pitch_m: tuple[float, float]
    t0_s: float = 0.0

    def __post_init__(self) -> None:
        owner = "Pressure"
        kpa = frozen_array(self.kpa, owner, "kpa", ndim=3)
        if (kpa < 0).any():
            raise InvalidInput(f"pressure must be ≥ 0, found {kpa[kpa < 0].flat[0]!r}",
                               source=owner, field="kpa")
        pitch = np.atleast_1d(np.asarray(self.pitch_m, dtype=float))
        if pitch.shape == (1,):
            pitch = np.repeat(pitch, 2)
        if pitch.shape != (2,):
            raise InvalidInput(f"expected one or two spacings, got {self.pitch_m!r}",
                               source=owner, field="pitch_m")
        set_frozen(self, "kpa", kpa)
        set_frozen(self, "pitch_m", tuple(positive_finite(p, owner, "pitch_m") for p in pitch))
        set_frozen(self, "rate_hz", positive_finite(self.rate_hz, owner, "rate_hz"))
        set_frozen(self, "t0_s", finite(self.t0_s, owner, "t0_s"))

    @property
    def n_frames(self) -> int:
        return self.kpa.shape[0]

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the mat."""
        return self.kpa.shape[1], self.kpa.shape[2]

    @property
    def sensel_area_m2(self) -> float:
        return self.pitch_m[0] * self.pitch_m[1]

    def __repr__(self) -> str:
        r, c = self.shape
        return (f"Pressure({self.n_frames} frames of {r}×{c} sensels @ {self.rate_hz:g} Hz, "
                f"pitch {self.pitch_m[0] * 1e3:g}×{self.pitch_m[1] * 1e3:g} mm)")

    def force_n(self) -> np.ndarray:
        """Total vertical force per frame, shape ``(frames,)``, newtons (NaN sensels skipped)."""
        return np.nansum(self.kpa, axis=(1, 2)) * 1e3 * self.sensel_area_m2

    def slice_frames(self, start: int, stop: int | None = None) -> Pressure:
        """Frames ``start:stop``; ``t0_s`` follows the first kept frame."""
        start, stop, _ = slice(start, stop).indices(self.n_frames)
        return replace(self, kpa=self.kpa[start:stop], t0_s=self.t0_s + start / self.rate_hz)
