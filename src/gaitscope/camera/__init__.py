"""Camera geometry: calibration, synchronisation, metric scaling and triangulation.

The camera model itself (:class:`~gaitscope.data.Camera`, :class:`~gaitscope.data.CameraRig`)
is part of the data model; this stage computes and uses it (seed 002):

- :mod:`~gaitscope.camera.intrinsics`: checkerboard / ChArUco calibration with
  uncertainties, from images or video;
- :mod:`~gaitscope.camera.extrinsics`: stereo and N-camera poses from shared board
  views, bundle-adjusted;
- :mod:`~gaitscope.camera.sync`: the dropped-object event and sub-frame refinement;
- :mod:`~gaitscope.camera.scale`: metric scale and world frame from the marked rod;
- :mod:`~gaitscope.camera.triangulate`: N-camera DLT with outlier rejection;
- :mod:`~gaitscope.camera.associate`: several people matched across cameras and
  followed over time (markerless capture);
- :mod:`~gaitscope.camera.subject`: the one subject among several people in view.
"""

from gaitscope.camera.associate import PersonAssociator, merge_detections
from gaitscope.camera.extrinsics import ExtrinsicCalibration
from gaitscope.camera.intrinsics import IntrinsicCalibration, calibration_report
from gaitscope.camera.scale import RodScale, scale_rig, transform_rig, world_from_rod
from gaitscope.camera.subject import MainPerson, main_person
from gaitscope.camera.sync import DropSync, refine_offsets, resample_to_common
from gaitscope.camera.triangulate import Triangulation, stereo_triangulation, triangulate
from gaitscope.data.camera import Camera, CameraRig

__all__ = ["Camera", "CameraRig", "DropSync", "ExtrinsicCalibration", "IntrinsicCalibration",
           "MainPerson", "PersonAssociator", "RodScale", "main_person", "merge_detections",
           "Triangulation", "calibration_report", "refine_offsets", "resample_to_common",
           "scale_rig", "stereo_triangulation", "transform_rig", "triangulate",
           "world_from_rod"]
