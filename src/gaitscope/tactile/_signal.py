"""Helpers shared by the temporal fusion and the stance detection: one camera's pixel
tracks, and bridging short gaps of a 1-D signal (the low-pass is
:func:`gaitscope.filters.lowpass`)."""

from __future__ import annotations

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.filters import true_runs

__all__ = ["bridge_gaps", "camera_xy"]


def camera_xy(keypoints: Keypoints2D, camera: int, source: str) -> np.ndarray:
    """``(frames, points, 2)`` pixels of one camera of ``keypoints``, checked (errors
    name ``source``)."""
    if not isinstance(keypoints, Keypoints2D):
        raise InvalidInput(f"expected Keypoints2D, got {type(keypoints).__name__}",
                           source=source, field="keypoints")
    if not 0 <= camera < keypoints.n_cameras:
        raise InvalidInput(f"no camera {camera} of {keypoints.n_cameras}", source=source,
                           field="camera")
    return keypoints.xy[camera]


def bridge_gaps(d: np.ndarray, max_gap: int) -> np.ndarray:
    """Fill NaN runs of at most ``max_gap`` samples linearly between finite ends."""
    d = d.copy()
    bad = ~np.isfinite(d)
    if not bad.any() or bad.all():
        return d
    idx = np.arange(len(d))
    filled = np.interp(idx, idx[~bad], d[~bad])
    for a, b in zip(*true_runs(bad), strict=True):
        if b - a <= max_gap and a > 0 and b < len(d):
            d[a:b] = filled[a:b]
    return d

