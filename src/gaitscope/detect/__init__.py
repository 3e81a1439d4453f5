"""2D detection: marker blobs with tracking and labelling; pose backends behind one interface.

- :mod:`~gaitscope.detect.markers`: bright-blob segmentation with sub-pixel centroids,
  tracking with prediction, labelling against a static pose (seed 002 §7.3).
"""

from gaitscope.detect.markers import (
    BlobDetector,
    MarkerTracker,
    label_from_static,
    label_tracks,
    markers_from_images,
)

__all__ = ["BlobDetector", "MarkerTracker", "label_from_static", "label_tracks",
           "markers_from_images"]
