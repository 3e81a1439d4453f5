"""Joint and segment angles.

- :mod:`~gaitscope.kinematics.frames`: floor plane, the body frame {H} of seed 001
  eq. (2) and the canonical transform of eq. (1);
- :mod:`~gaitscope.kinematics.features`: the 30 per-frame features of seed 001 Table I;
- :mod:`~gaitscope.kinematics.sagittal`: seed 002 Table 6.1 and clinical sagittal
  angles from joint centres;
- :mod:`~gaitscope.kinematics.pig`: a Plug-in-Gait-style lower-body marker model.
"""

from gaitscope.kinematics.features import feature_names, segment_angles, segment_vectors
from gaitscope.kinematics.frames import (
    FloorPlane,
    body_frame,
    canonical_transform,
    fit_floor,
    floor_from_feet,
    to_body_frame,
)
from gaitscope.kinematics.pig import PIG_OUTPUTS, PlugInGait
from gaitscope.kinematics.sagittal import clinical_sagittal_angles, sagittal_angles_seed002

__all__ = ["PIG_OUTPUTS", "FloorPlane", "PlugInGait", "body_frame", "canonical_transform",
           "clinical_sagittal_angles", "feature_names", "fit_floor", "floor_from_feet",
           "sagittal_angles_seed002", "segment_angles", "segment_vectors", "to_body_frame"]
