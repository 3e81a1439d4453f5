"""Digital twin: synthetic subjects walking six gait patterns, seen by every sensor.

No stage imports this package; tests, benchmarks, the demo and the twin-dataset
builders (:mod:`gaitscope.pipelines.twin`) do.

- :mod:`~gaitscope.sim.anthropometry`: subjects (segment lengths from height);
- :mod:`~gaitscope.sim.normative`: normal joint-angle curves (Schwartz et al. 2008, from
  :mod:`gaitscope.gait.reference`);
- :mod:`~gaitscope.sim.patterns`: the six gait patterns and per-subject style;
- :mod:`~gaitscope.sim.walking`: 3D forward kinematics with non-sliding stance feet;
- :mod:`~gaitscope.sim.subject_walk`: one trial with its ground truth;
- :mod:`~gaitscope.sim.body`: the body surface (capsules) for occlusion and depth;
- sensors: ``cameras`` (stereo lab), ``detector`` (2D keypoints), ``targets``
  (calibration boards), ``rgbd`` (RGB-D camera, room, robot), ``walkway`` (pressure);
- :mod:`~gaitscope.sim.scenes`: each laboratory as a scene, and writing it as the lab's
  files; seed 001's cohort.
"""

from gaitscope.sim.anthropometry import Body, make_body, random_body
from gaitscope.sim.cohort import cohort
from gaitscope.sim.patterns import PATTERNS, Style, random_style
from gaitscope.sim.scenes import (
    Scene,
    make_scene,
    marker_lab,
    markerless_lab,
    rgbd_robot,
    stereo_lab,
    walkway_lab,
    write_scene,
)
from gaitscope.sim.subject_walk import simulate_walk, static_trial, walk

__all__ = ["Body", "PATTERNS", "Scene", "Style", "cohort", "make_body", "make_scene",
           "marker_lab", "markerless_lab", "random_body", "random_style", "rgbd_robot",
           "simulate_walk", "static_trial", "stereo_lab", "walk", "walkway_lab",
           "write_scene"]
