"""2D keypoints seen by one or more cameras."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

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

__all__ = ["Keypoints2D"]


@dataclass(frozen=True, eq=False)
class Keypoints2D(TimeAxis):
    """Image positions of named keypoints, per camera and frame.

    Parameters
    ----------
    xy
        Shape ``(cameras, frames, points, 2)``, pixels, OpenCV convention (origin at
        the centre of the top-left pixel, x right, y down); NaN where not detected.
    confidence
        Shape ``(cameras, frames, points)`` in ``[0, 1]``; NaN where not detected.
        Where ``xy`` is NaN the confidence is set to NaN as well.
    names
        Unique point names (canonical, see :mod:`gaitscope.skeleton`).
    rate_hz
        Frame rate, finite and > 0.
    camera_names
        One unique name per camera.
    t0_s
        Time of the first frame.
    """

    xy: np.ndarray
    confidence: np.ndarray
    names: tuple[str, ...]
    rate_hz: float
    camera_names: tuple[str, ...]
    t0_s: float = 0.0

    def __post_init__(self) -> None:
        owner = "Keypoints2D"
        xy = frozen_array(self.xy, owner, "xy", ndim=4, last=(None, None, 2))
        conf = np.array(frozen_array(self.confidence, owner, "confidence", ndim=3))
        names = names_tuple(self.names, owner)
        cams = names_tuple(self.camera_names, owner, "camera_names")
        if conf.shape != xy.shape[:3]:
            raise InvalidInput(f"expected shape {xy.shape[:3]} (from xy), got {conf.shape}",
                               source=owner, field="confidence")
        check_size(xy, 2, len(names), owner, "xy", "names")
        check_size(xy, 0, len(cams), owner, "xy", "camera_names")
        bad = (conf < 0) | (conf > 1)
        if bad.any():
            raise InvalidInput(f"must lie in [0, 1]; found {conf[bad].flat[0]!r}",
                               source=owner, field="confidence")
        conf[np.isnan(xy).any(axis=-1)] = np.nan
        conf.setflags(write=False)
        set_frozen(self, "xy", xy)
        set_frozen(self, "confidence", conf)
        set_frozen(self, "names", names)
        set_frozen(self, "camera_names", cams)
        set_frozen(self, "rate_hz", positive_finite(self.rate_hz, owner, "rate_hz"))
        set_frozen(self, "t0_s", finite(self.t0_s, owner, "t0_s"))

    @property
    def n_cameras(self) -> int:
        return self.xy.shape[0]

    @property
    def n_frames(self) -> int:
        return self.xy.shape[1]

    @property
    def n_points(self) -> int:
        return self.xy.shape[2]

    def __repr__(self) -> str:
        return (f"Keypoints2D({self.n_cameras} cameras × {self.n_frames} frames × "
                f"{self.n_points} points @ {self.rate_hz:g} Hz)")

    def index(self, name: str) -> int:
        """Column index of keypoint ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InvalidInput(f"no keypoint named {name!r}", source="Keypoints2D",
                               field="names") from None

    def camera(self, name: str) -> Keypoints2D:
        """Only the camera called ``name`` (a one-camera Keypoints2D)."""
        if name not in self.camera_names:
            raise InvalidInput(f"no camera named {name!r}; have {', '.join(self.camera_names)}",
                               source="Keypoints2D", field="camera_names")
        c = self.camera_names.index(name)
        return replace(self, xy=self.xy[c:c + 1], confidence=self.confidence[c:c + 1],
                       camera_names=(name,))

    def select(self, names: Iterable[str]) -> Keypoints2D:
        """Only the keypoints ``names``, in that order."""
        names = tuple(names)
        idx = [self.index(n) for n in names]
        return replace(self, xy=self.xy[:, :, idx], confidence=self.confidence[:, :, idx],
                       names=names)

    def thresholded(self, min_confidence: float) -> Keypoints2D:
        """Detections below ``min_confidence`` become missing (NaN).

        Seed 001 Table II treats joints under ε = 0.2 as missing.
        """
        low = ~(self.confidence >= min_confidence)
        xy = np.where(low[..., None], np.nan, self.xy)
        return replace(self, xy=xy, confidence=np.where(low, np.nan, self.confidence))
