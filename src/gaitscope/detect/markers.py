"""Retro-reflective / bright skin markers from grey images: detect, track, name.

Seed 002 found each marker's pixels by clicking on it (§5.4) and asked for image
segmentation instead (§7.3, item 2).  The chain here:

1. :class:`BlobDetector` — bright round blobs, sub-pixel intensity-weighted centroids
   on the background-subtracted image (:mod:`gaitscope.detect._blobs`);
2. :class:`MarkerTracker` — constant-velocity prediction and Hungarian assignment with
   gating links the blobs into tracks (:mod:`gaitscope.detect._tracking`);
3. :func:`label_from_static` — names the tracks by matching a template, the static
   trial's markers projected through the camera (:mod:`gaitscope.detect._labelling`);
4. :func:`markers_from_images` — the three in a row, images in, named
   :class:`~gaitscope.data.Keypoints2D` out.

Pixels follow the OpenCV convention of seed 002 §5.4: ``(0, 0)`` is the centre of the
top-left pixel, x right, y down.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.detect._blobs import BlobDetector
from gaitscope.detect._labelling import label_from_static, label_tracks
from gaitscope.detect._tracking import MarkerTracker
from gaitscope.errors import InvalidInput

__all__ = ["BlobDetector", "MarkerTracker", "label_from_static", "label_tracks",
           "markers_from_images"]


def markers_from_images(images: np.ndarray, template_xy: np.ndarray, names: Sequence[str],
                        rate_hz: float, camera_name: str, *,
                        template_visible: np.ndarray | None = None,
                        detector: BlobDetector | None = None,
                        tracker: MarkerTracker | None = None, t0_s: float = 0.0,
                        max_distance_px: float = 30.0, rejoin_distance_px: float = 60.0,
                        ambiguity_ratio: float = 0.8) -> Keypoints2D:
    """Named marker pixels of one camera's image sequence.

    Parameters
    ----------
    images
        ``(frames, height, width)`` grey images (bright markers on a dark suit).
    template_xy
        ``(markers, 2)`` pixels of the markers in a reference pose (the static trial
        projected through this camera, or a labelled frame); NaN rows never assigned.
    names
        ``(markers,)`` marker names, one per template row.
    rate_hz
        Frame rate of ``images``.
    camera_name
        Name of the camera in the result.
    template_visible
        ``(markers,)`` bools: markers the camera saw in the reference pose (see
        :func:`label_from_static`).
    detector, tracker
        Configured stages; default :class:`BlobDetector` () and :class:`MarkerTracker` ().
    t0_s
        Time of the first frame.
    max_distance_px, rejoin_distance_px, ambiguity_ratio
        Labelling gates, as in :func:`label_from_static`.

    Returns
    -------
    Keypoints2D
        ``xy`` ``(1, frames, markers, 2)`` pixels, NaN where a marker was not found or
        not named; confidence 1 where named.
    """
    arr = np.asarray(images)
    if arr.ndim != 3:
        raise InvalidInput(f"expected (frames, height, width), got shape {arr.shape}",
                           source="detect.markers_from_images", field="images")
    for value, cls, field in ((detector, BlobDetector, "detector"),
                              (tracker, MarkerTracker, "tracker")):
        if value is not None and not isinstance(value, cls):
            raise InvalidInput(f"expected {cls.__name__}, got {type(value).__name__}",
                               source="detect.markers_from_images", field=field)
    det = BlobDetector() if detector is None else detector
    trk = MarkerTracker() if tracker is None else tracker
    tracks = trk.track(det.detect_sequence(arr)).tracks_
    if tracks.shape[1] == 0:
        tracks = np.full((arr.shape[0], 1, 2), np.nan)
    return label_from_static(tracks, template_xy, names, template_visible=template_visible,
                             rate_hz=rate_hz, camera_name=camera_name, t0_s=t0_s,
                             max_distance_px=max_distance_px,
                             rejoin_distance_px=rejoin_distance_px,
                             ambiguity_ratio=ambiguity_ratio)
