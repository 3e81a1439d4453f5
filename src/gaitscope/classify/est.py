"""EST motion: the twin's walk seen through a reconstruction pipeline.

Seed 001 compares recognition on ground-truth joint angles (*GT*, Vicon) with angles
estimated by its RGB-D system (*EST*).  Until the RGB-D pipeline is wired in, EST here
is the **markerless multi-camera path** (seed 002 set-up):

1. the twin's true joints are seen by a 2D keypoint detector model
   (:func:`gaitscope.sim.detector.detect_keypoints`, OpenPose BODY_25 keypoints, its
   default noise, dropouts and left/right swaps) in every camera of a rig
   (:func:`diagonal_rig`: four cameras of :func:`gaitscope.sim.cameras.stereo_rig` on a
   90° arc, turned to face seed 001's diagonal walk);
2. triangulated with :func:`gaitscope.camera.triangulate.triangulate` (outlier views
   rejected beyond 3 px of reprojection error);
3. low-passed with :func:`gaitscope.filters.butterworth` (zero lag, 6 Hz).

:func:`reconstruct_markerless` is steps 2–3 alone (a stage: no twin involved);
:func:`twin_est_motion` is the whole chain and the function the RGB-D pipeline will
replace (same signature: a Trial and a Generator in, a world-frame Motion out).
"""

from __future__ import annotations

import numpy as np

from gaitscope.camera.triangulate import triangulate
from gaitscope.data import CameraRig, Keypoints2D, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.filters import butterworth

__all__ = ["EST_PIPELINE", "diagonal_rig", "reconstruct_markerless", "twin_est_motion"]

EST_PIPELINE = ("markerless multi-camera: sim.detector body25 (default noise) × 4 cameras "
                "(stereo_rig, 90° arc, 5 m) → triangulate (≤ 3 px) → Butterworth 6 Hz")
"""One line naming the pipeline that produces EST features (written into results)."""


def diagonal_rig(*, heading_rad: float = float(np.arctan2(2.0, 3.0)),
                 centre_m: tuple[float, float] = (1.5, 1.0), n_cameras: int = 4,
                 distance_m: float = 5.0, height_m: float = 1.0,
                 rng: np.random.Generator | None = None) -> CameraRig:
    """A :func:`~gaitscope.sim.cameras.stereo_rig` turned to face a diagonal walk.

    The rig is built for a walk along +x through the origin, then rotated by
    ``heading_rad`` about the vertical and moved to ``centre_m``: the cameras stand on
    an arc ``distance_m`` beside the walking line, at its right-hand side.

    Parameters
    ----------
    heading_rad
        Walking direction in the floor plane (default: the diagonal of seed 001's
        3 m × 2 m area, :data:`gaitscope.sim.cohort.AREA_M`).
    centre_m
        Floor point ``(x, y)`` the rig looks at, metres (default: the area's centre).
    n_cameras, distance_m, height_m
        As :func:`~gaitscope.sim.cameras.stereo_rig` (arc of 90°).
    rng
        Individual camera variation, as :func:`~gaitscope.sim.cameras.stereo_rig`.

    Returns
    -------
    CameraRig
        World (lab) → camera poses; +z is up.
    """
    from gaitscope.sim.cameras import stereo_rig  # the rig is a twin's; imported on use

    local = stereo_rig(n_cameras=n_cameras, distance_m=distance_m, height_m=height_m,
                       centre_x_m=0.0, arc_deg=90.0, rng=rng)
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([centre_m[0], centre_m[1], 0.0])
    cams = []
    for cam in local:
        R = cam.R @ Rz.T
        cams.append(cam.with_pose(R, cam.t - R @ centre))
    return CameraRig(tuple(cams))


def reconstruct_markerless(keypoints: Keypoints2D, rig: CameraRig, *,
                           max_reprojection_px: float = 3.0, cutoff_hz: float = 6.0) -> Motion:
    """Triangulate 2D keypoints and low-pass the 3D trajectories.

    Parameters
    ----------
    keypoints
        ``xy (cameras, frames, points, 2)`` pixels with confidences, canonical names.
    rig
        The calibrated cameras.
    max_reprojection_px
        Outlier-view rejection of :func:`~gaitscope.camera.triangulate.triangulate`.
    cutoff_hz
        Zero-lag Butterworth cut-off; gaps (NaN) are kept, not bridged.

    Returns
    -------
    Motion
        ``(frames, points, 3)`` metres in the rig's world frame, NaN where a point was
        seen by fewer than two cameras.
    """
    tri = triangulate(keypoints, rig, max_reprojection_px=max_reprojection_px)
    return butterworth(tri.motion, cutoff_hz=cutoff_hz)


def twin_est_motion(trial: Trial, *, rng: np.random.Generator, rig: CameraRig | None = None,
                    model: str = "body25", max_reprojection_px: float = 3.0,
                    cutoff_hz: float = 6.0) -> Motion:
    """EST joints of a twin trial: detector model → triangulation → filter.

    Parameters
    ----------
    trial
        A twin trial whose ``motion`` holds the true canonical joints, lab frame.
    rng
        Source of the detector's randomness.
    rig
        Cameras (default :func:`diagonal_rig`).
    model
        Keypoint model of the detector (``"body25"`` has heels and big toes).
    max_reprojection_px, cutoff_hz
        As :func:`reconstruct_markerless`.

    Returns
    -------
    Motion
        Estimated joints ``(frames, points, 3)``, metres, lab frame (+z up), the
        keypoint model's canonical names.
    """
    if not isinstance(trial, Trial):
        raise InvalidInput(f"expected a Trial, got {type(trial).__name__}",
                           source="classify.est", field="trial")
    from gaitscope.sim.detector import detect_keypoints  # the twin's renderer, on use only

    rig = diagonal_rig() if rig is None else rig
    keypoints, _ = detect_keypoints(trial.motion, rig, model=model, rng=rng)
    return reconstruct_markerless(keypoints, rig, max_reprojection_px=max_reprojection_px,
                                  cutoff_hz=cutoff_hz)
