"""Single RGB-D camera (seed 001 §II): depth filtering, lifting 2D keypoints to 3D,
per-joint Kalman tracking, an ORB keyframe map of the room and masked relocalization.

- :mod:`~gaitscope.rgbd.depth`: hole filling, bilateral filter, gated temporal average;
- :mod:`~gaitscope.rgbd.lift`: robust depth at each keypoint, pin-hole back-projection;
- :mod:`~gaitscope.rgbd.tracking`: per-joint Kalman filter that predicts lost joints;
- :mod:`~gaitscope.rgbd.stream`: the frame-by-frame processor with latency;
- :mod:`~gaitscope.rgbd.mapping`: keyframe map (ORB + 3D points), floor plane
  (:func:`gaitscope.kinematics.fit_floor`), save/load;
- :mod:`~gaitscope.rgbd.localize`: seed 001's human mask, relocalization, tracking;
- :mod:`~gaitscope.rgbd.capture`: the stream with the camera's pose, joints in a fixed
  world frame (a still or a moving camera);
- :mod:`~gaitscope.rgbd.metrics`: the TUM benchmark's ATE and RPE.
"""

from gaitscope.rgbd.capture import CaptureFrame, RGBDCapture, floor_frame
from gaitscope.rgbd.depth import DepthFilter, bilateral_depth, fill_holes, filter_depth
from gaitscope.rgbd.lift import SURFACE_OFFSET_M, DepthLifter, back_project, sample_depth
from gaitscope.rgbd.localize import CameraPose, Localizer, Trajectory, human_mask
from gaitscope.rgbd.mapping import KeyframeMap, MapBuilder, load_map, save_map
from gaitscope.rgbd.metrics import align_rigid, ate_rmse, relative_pose_error
from gaitscope.rgbd.stream import RGBDFrameResult, RGBDStream, results_to_motion
from gaitscope.rgbd.tracking import JointTracker

__all__ = ["SURFACE_OFFSET_M", "CameraPose", "CaptureFrame", "DepthFilter", "DepthLifter",
           "JointTracker", "KeyframeMap", "Localizer", "MapBuilder", "RGBDCapture",
           "RGBDFrameResult", "RGBDStream", "Trajectory", "align_rigid", "ate_rmse",
           "back_project", "bilateral_depth", "fill_holes", "filter_depth",
           "floor_frame", "human_mask", "load_map",
           "relative_pose_error", "results_to_motion", "sample_depth", "save_map"]
