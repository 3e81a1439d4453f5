"""3D point trajectories."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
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

__all__ = ["Motion"]


@dataclass(frozen=True, eq=False)
class Motion(TimeAxis):
    """Trajectories of named 3D points.

    Parameters
    ----------
    positions
        Shape ``(frames, points, 3)``, metres; NaN where a point is missing.
    names
        One unique name per point (canonical names of :mod:`gaitscope.skeleton` where
        the point is a joint or a known marker).
    rate_hz
        Sampling rate, finite and > 0.
    frame
        Label of the coordinate frame the positions are expressed in
        (``"lab"``, ``"camera"``, ``"world"`` ...).
    t0_s
        Time of the first sample, seconds.

    Examples
    --------
    >>> m = Motion(np.zeros((10, 2, 3)), ("hip_r", "knee_r"), rate_hz=100.0)
    >>> m["knee_r"].shape
    (10, 3)
    """

    positions: np.ndarray
    names: tuple[str, ...]
    rate_hz: float
    frame: str = "lab"
    t0_s: float = 0.0

    def __post_init__(self) -> None:
        owner = "Motion"
        pos = frozen_array(self.positions, owner, "positions", ndim=3, last=(None, 3))
        names = names_tuple(self.names, owner)
        check_size(pos, 1, len(names), owner, "positions", "names")
        set_frozen(self, "positions", pos)
        set_frozen(self, "names", names)
        set_frozen(self, "rate_hz", positive_finite(self.rate_hz, owner, "rate_hz"))
        set_frozen(self, "t0_s", finite(self.t0_s, owner, "t0_s"))
        if not isinstance(self.frame, str) or not self.frame:
            raise InvalidInput("must be a non-empty string", source=owner, field="frame")

    # -- shape -------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    @property
    def n_points(self) -> int:
        return self.positions.shape[1]

    def __len__(self) -> int:
        return self.n_frames

    def __repr__(self) -> str:
        return (f"Motion({self.n_frames} frames × {self.n_points} points @ {self.rate_hz:g} Hz, "
                f"frame={self.frame!r}, t0_s={self.t0_s:g})")

    # -- lookup ------------------------------------------------------------------
    def index(self, name: str) -> int:
        """Column index of point ``name``; raises :class:`InvalidInput` if absent."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InvalidInput(f"no point named {name!r}; have {', '.join(self.names) or 'none'}",
                               source="Motion", field="names") from None

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> np.ndarray:
        """Trajectory of one point, shape ``(frames, 3)``."""
        return self.positions[:, self.index(name)]

    def select(self, names: Iterable[str]) -> Motion:
        """A Motion with only ``names``, in that order."""
        names = tuple(names)
        idx = [self.index(n) for n in names]
        return replace(self, positions=self.positions[:, idx], names=names)

    def rename(self, mapping: dict[str, str]) -> Motion:
        """A Motion whose points are renamed through ``mapping`` (others unchanged)."""
        return replace(self, names=tuple(mapping.get(n, n) for n in self.names))

    def slice_frames(self, start: int, stop: int | None = None) -> Motion:
        """Frames ``start:stop``; ``t0_s`` follows the first kept frame."""
        start, stop, _ = slice(start, stop).indices(self.n_frames)
        return replace(self, positions=self.positions[start:stop],
                       t0_s=self.t0_s + start / self.rate_hz)

    def with_points(self, positions: np.ndarray, names: Sequence[str]) -> Motion:
        """A Motion with extra points appended, ``positions`` of shape ``(frames, k, 3)``."""
        positions = np.asarray(positions, dtype=float)
        return replace(self, positions=np.concatenate([self.positions, positions], axis=1),
                       names=self.names + tuple(names))

    # -- geometry ------------------------------------------------------------------
    def transform(self, R: np.ndarray, t: np.ndarray, frame: str | None = None) -> Motion:
        """Apply the rigid transform ``x' = R x + t`` to every point.

        Parameters
        ----------
        R
            Rotation, shape ``(3, 3)``, or one per frame ``(frames, 3, 3)``.
        t
            Translation in metres, shape ``(3,)`` or ``(frames, 3)``.
        frame
            Label of the target frame (default: unchanged).
        """
        R = np.asarray(R, dtype=float)
        t = np.asarray(t, dtype=float)
        if R.shape == (3, 3):
            new = self.positions @ R.T + t.reshape(-1, 3)[:, None, :]
        elif R.shape == (self.n_frames, 3, 3):
            new = np.einsum("fij,fpj->fpi", R, self.positions) + t.reshape(-1, 1, 3)
        else:
            raise InvalidInput(f"expected (3, 3) or ({self.n_frames}, 3, 3), got {R.shape}",
                               source="Motion.transform", field="R")
        return replace(self, positions=new, frame=frame or self.frame)

    def resample(self, rate_hz: float) -> Motion:
        """Linear resampling onto a new rate over the same time span (NaN not bridged)."""
        rate_hz = positive_finite(rate_hz, "Motion.resample", "rate_hz")
        n = int(np.floor(self.duration_s * rate_hz + 1e-9)) + 1 if self.n_frames else 0
        new_t = self.t0_s + np.arange(n) / rate_hz
        pos = resample_linear(self.positions, self.times_s, new_t, axis=0)
        return replace(self, positions=pos, rate_hz=rate_hz)

    def missing_fraction(self) -> np.ndarray:
        """Fraction of frames where each point is missing, shape ``(points,)``."""
        if self.n_frames == 0:
            return np.zeros(self.n_points)
        return np.isnan(self.positions).any(axis=2).mean(axis=0)
