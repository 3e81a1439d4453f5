"""Pressure walkway analysis and vision–tactile fusion (seed 000).

- :mod:`~gaitscope.tactile.footprints`: steps, sides, foot regions, forces, centre of
  pressure, the pressure peak M of each step, the moments of equal load (§2.1–2.2.1);
- :mod:`~gaitscope.tactile.temporal`: feet distance in the image, its widest moments,
  the matching function f(T1) and the camera → walkway clock (§2.1);
- :mod:`~gaitscope.tactile.stance`: beyond the paper, the feet's stances in both
  sensors, refining that clock and settling its step;
- :mod:`~gaitscope.tactile.spatial`: the frame image against eq. (2), γ ratios
  (eqs. 4–5), sensor → camera coordinates (eq. 6);
- :mod:`~gaitscope.tactile.skeleton`: the paper's planes and joints (eqs. 3, 7–13),
  bone lengths, an equal-proportion model;
- :mod:`~gaitscope.tactile.bone_fit`: beyond the paper, bone lengths with uncertainty
  by least squares over a whole pass.
"""

from gaitscope.tactile.bone_fit import LENGTH_NAMES, PassBoneFit, forefoot_anchors, walkway_rays
from gaitscope.tactile.footprints import (
    REGION_NAMES,
    Footprint,
    FootprintAnalysis,
    equal_load_moments,
)
from gaitscope.tactile.skeleton import (
    BONES,
    JOINTS_2D,
    JOINTS_3D,
    WalkwaySkeleton,
    back_project,
    equal_proportion_model,
    hidden_joints,
    pair_plane_depths,
    plane5_depth,
)
from gaitscope.tactile.spatial import (
    eq2_deviation,
    frame_gammas,
    image_coordinates,
    lab_to_o1,
    o1_to_lab,
    sensing_columns,
    sensor_to_camera,
    walkway_to_camera,
)
from gaitscope.tactile.stance import refine_offset, stance_intervals
from gaitscope.tactile.temporal import (
    TemporalFusion,
    feet_distance_px,
    matching_cost,
    widest_feet_frames,
)

__all__ = ["BONES", "JOINTS_2D", "JOINTS_3D", "LENGTH_NAMES", "REGION_NAMES", "Footprint",
           "FootprintAnalysis", "PassBoneFit", "TemporalFusion", "WalkwaySkeleton",
           "back_project", "eq2_deviation", "equal_load_moments",
           "equal_proportion_model", "feet_distance_px", "forefoot_anchors",
           "frame_gammas", "hidden_joints", "image_coordinates", "lab_to_o1",
           "matching_cost", "o1_to_lab", "pair_plane_depths", "plane5_depth",
           "refine_offset", "sensing_columns", "sensor_to_camera", "stance_intervals",
           "walkway_rays", "walkway_to_camera", "widest_feet_frames"]
