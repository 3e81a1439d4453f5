"""gaitscope — a low-cost gait laboratory.

Cheap sensors (two webcams, one RGB-D camera, a pressure walkway) in; the numbers a
gait lab produces out: 3D skeletons, joint angles, gait events, spatiotemporal
parameters, bone lengths, abnormal-gait classes and a report.

The data model lives in :mod:`gaitscope.data`, file formats in :mod:`gaitscope.io`.
"""

from gaitscope.data import (
    Analog,
    Angles,
    Camera,
    CameraRig,
    Events,
    Keypoints2D,
    Motion,
    Pressure,
    Subject,
    Trial,
)
from gaitscope.errors import CalibrationError, GaitscopeError, InvalidInput, MissingDependency

__version__ = "0.1.0"

__all__ = [
    "Analog", "Angles", "CalibrationError", "Camera", "CameraRig", "Events", "GaitscopeError",
    "InvalidInput", "Keypoints2D", "MissingDependency", "Motion", "Pressure", "Subject",
    "Trial", "__version__",
]
