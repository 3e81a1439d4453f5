"""2D detection: marker blobs with tracking and labelling; pose backends behind one interface.

- :mod:`~gaitscope.detect.markers`: bright-blob segmentation with sub-pixel centroids,
  tracking with prediction, labelling against a static pose (seed 002 §7.3);
- :mod:`~gaitscope.detect.pose`: 2D pose backends — replayed OpenPose JSON, MediaPipe
  Pose (the ``[pose]`` extra) — and :func:`detect_frames`.
"""

from gaitscope.detect.markers import (
    BlobDetector,
    MarkerTracker,
    label_from_static,
    label_tracks,
    markers_from_images,
)
from gaitscope.detect.pose import MediaPipePose, OpenPoseFolder, PoseBackend, detect_frames

__all__ = ["BlobDetector", "MarkerTracker", "MediaPipePose", "OpenPoseFolder", "PoseBackend",
           "detect_frames", "label_from_static", "label_tracks", "markers_from_images"]
