"""The data model: frozen containers over NumPy, SI units, NaN for missing.

Every stage of gaitscope takes and returns these.  Each validates itself on
construction and raises :class:`gaitscope.errors.InvalidInput` naming the field.
"""

from gaitscope.data.analog import Analog
from gaitscope.data.angles import Angles
from gaitscope.data.camera import (
    Camera,
    CameraRig,
    PoseSequence,
    matrix_to_rodrigues,
    rodrigues_to_matrix,
)
from gaitscope.data.events import EVENT_KINDS, SIDES, Events
from gaitscope.data.keypoints import Keypoints2D
from gaitscope.data.motion import Motion
from gaitscope.data.pressure import Pressure
from gaitscope.data.subject import SUBJECT_PARAMETERS, Subject
from gaitscope.data.trial import Trial

__all__ = [
    "Analog", "Angles", "Camera", "CameraRig", "EVENT_KINDS", "Events", "Keypoints2D",
    "Motion", "PoseSequence", "Pressure", "SIDES", "SUBJECT_PARAMETERS", "Subject", "Trial",
    "matrix_to_rodrigues", "rodrigues_to_matrix",
]
