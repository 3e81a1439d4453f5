"""Linking marker detections across frames into tracks.

Each live track predicts its next position (constant velocity, or its last position);
detections are assigned to the predictions by the Hungarian method
(:func:`scipy.optimize.linear_sum_assignment`), gated at ``max_jump_px`` from the
prediction.  The assignment minimises the squared distances divided by each track's
own spread (running RMS of its past prediction errors, at least 2 px; half the gate
for tracks younger than three detections), so a steady track does not take a blob
far off its path that a young track of unknown velocity explains.  A track not
matched for more than ``max_gap_frames`` frames ends; an unmatched detection starts a
new track.  Frames without a match are NaN.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.detect._blobs import _number
from gaitscope.errors import InvalidInput

__all__ = ["MarkerTracker"]

_SOURCE = "detect.MarkerTracker"
_PREDICTIONS = ("constant_velocity", "constant_position")
_MATURE = 3
"""Tracks with this many detections rank candidates by their own prediction spread."""
_MIN_SPREAD_PX = 2.0
"""Floor of a track's prediction spread (a still marker is not infinitely certain)."""
_SPREAD_WEIGHT = 0.3
"""Weight of the newest squared prediction error in a track's running spread."""


def _detections(detections: Sequence[np.ndarray]) -> list[np.ndarray]:
    if isinstance(detections, np.ndarray) and detections.ndim == 3:
        detections = list(detections)
    out = []
    for i, d in enumerate(detections):
        arr = np.asarray(d, dtype=float)
        if arr.size == 0:
            arr = arr.reshape(0, 2)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise InvalidInput(f"frame {i}: expected (n, 2) pixel positions, got shape "
                               f"{arr.shape}", source=_SOURCE, field="detections")
        out.append(arr[np.isfinite(arr).all(axis=1)])
    return out


class MarkerTracker:
    """Link per-frame marker detections into tracks.

    Parameters
    ----------
    max_jump_px
        Gate: the largest distance in pixels between a track's predicted position and
        the detection assigned to it.
    prediction
        ``"constant_velocity"`` (last position plus last velocity times the frames
        elapsed) or ``"constant_position"``.
    max_gap_frames
        Frames a track may go unmatched (coasting on its prediction) before it ends;
        the missed frames are NaN.
    min_length_frames
        Tracks with fewer detections are dropped from ``tracks_``.

    Attributes
    ----------
    tracks_
        ``(frames, tracks, 2)`` pixels, NaN where the track has no detection.
    detection_track_
        One ``(n_i,)`` int array per frame: the track (column of ``tracks_``) each
        detection went to, −1 for detections of dropped short tracks (``n_i`` counts
        the finite detections; NaN rows are skipped).
    """

    def __init__(self, max_jump_px: float = 25.0, prediction: str = "constant_velocity", *,
                 max_gap_frames: int = 5, min_length_frames: int = 1) -> None:
        self.max_jump_px = max_jump_px
        self.prediction = prediction
        self.max_gap_frames = max_gap_frames
        self.min_length_frames = min_length_frames

    def track(self, detections: Sequence[np.ndarray]) -> MarkerTracker:
        """Link the detections of every frame.

        Parameters
        ----------
        detections
            One ``(n_i, 2)`` array of pixel positions per frame (e.g.
            :meth:`BlobDetector.detect_sequence`), or a ``(frames, n, 2)`` array with
            NaN rows for no detection.

        Returns
        -------
        MarkerTracker
            ``self``, with ``tracks_`` and ``detection_track_`` set.
        """
        from scipy.optimize import linear_sum_assignment

        gate = _number(self.max_jump_px, "max_jump_px", open_low=True, source=_SOURCE)
        if self.prediction not in _PREDICTIONS:
            raise InvalidInput(f"expected one of {', '.join(_PREDICTIONS)}, got "
                               f"{self.prediction!r}", source=_SOURCE, field="prediction")
        max_gap = _whole(self.max_gap_frames, "max_gap_frames", 0)
        min_len = _whole(self.min_length_frames, "min_length_frames", 1)
        frames = _detections(detections)
        cv = self.prediction == "constant_velocity"
        last_pos: list[np.ndarray] = []     # per track: last matched position
        last_vel: list[np.ndarray] = []     # per track: px / frame
        last_frame: list[int] = []
        spread: list[float] = []            # per track: running RMS prediction error, px
        history: list[list[tuple[int, int]]] = []    # per track: (frame, detection)
        live: list[int] = []
        for f, det in enumerate(frames):
            live = [t for t in live if f - last_frame[t] <= max_gap + 1]
            assigned = np.full(len(det), -1)
            if live and len(det):
                pred = np.array([last_pos[t] + (f - last_frame[t]) * last_vel[t]
                                 for t in live])
                cost = np.hypot(*(pred[:, None, :] - det[None, :, :]).transpose(2, 0, 1))
                # rank by the error relative to each track's own predictability: a
                # steady track is not given a blob far off its path that a young one
                # (unknown velocity) explains as well
                sigma = np.array([spread[t] if len(history[t]) >= _MATURE else gate / 2
                                  for t in live])
                rank = cost / np.maximum(sigma, _MIN_SPREAD_PX)[:, None]
                big = 1e9
                rows, cols = linear_sum_assignment(np.where(cost <= gate, rank ** 2, big))
                ok = cost[rows, cols] <= gate
                for r, c in zip(rows[ok], cols[ok], strict=True):
                    t = live[r]
                    spread[t] = float(np.sqrt((1 - _SPREAD_WEIGHT) * spread[t] ** 2
                                              + _SPREAD_WEIGHT * cost[r, c] ** 2))
                    if cv:
                        last_vel[t] = (det[c] - last_pos[t]) / (f - last_frame[t])
                    last_pos[t] = det[c]
                    last_frame[t] = f
                    history[t].append((f, c))
                    assigned[c] = t
            for c in np.flatnonzero(assigned < 0):
                t = len(history)
                last_pos.append(det[c])
                last_vel.append(np.zeros(2))
                last_frame.append(f)
                spread.append(0.0)
                history.append([(f, c)])
                live.append(t)
        kept = [t for t, h in enumerate(history) if len(h) >= min_len]
        tracks = np.full((len(frames), len(kept), 2), np.nan)
        det_track = [np.full(len(d), -1) for d in frames]
        for col, t in enumerate(kept):
            for f, c in history[t]:
                tracks[f, col] = frames[f][c]
                det_track[f][c] = col
        self.tracks_ = tracks
        self.detection_track_ = det_track
        return self


def _whole(value: object, field: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise InvalidInput(f"expected a whole number ≥ {low}, got {value!r}", source=_SOURCE,
                           field=field)
    return int(value)
