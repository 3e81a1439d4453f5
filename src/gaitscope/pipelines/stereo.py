"""The stereo / multi-camera set-up of seed 002, from 2D tracks to a 3D trial.

Steps: synchronise the cameras (the dropped object's release and impact, seed 002
§5.1.4, refined by cross-correlating the tracks' 2D speeds), put every camera on one
time base, triangulate (N-camera DLT with outlier rejection), and hand the trial to
the analysis core.  Calibration (intrinsics from a board, scale from the rod) happens
before, in :mod:`gaitscope.camera`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data import CameraRig, Keypoints2D, Trial
from gaitscope.errors import InvalidInput

__all__ = ["StereoResult", "reconstruct"]


@dataclass
class StereoResult:
    """A reconstruction: the 3D trial, the offsets found and the triangulation quality."""

    trial: Trial
    offsets_s: np.ndarray
    reprojection_px: np.ndarray
    n_cameras: np.ndarray


def reconstruct(tracks: Keypoints2D, rig: CameraRig, *, drop: Keypoints2D | None = None,
                offsets_s: np.ndarray | None = None, refine: bool | None = None,
                max_reprojection_px: float | None = 3.0, noise_px: float = 0.3) -> StereoResult:
    """Synchronise, resample and triangulate per-camera 2D tracks.

    Parameters
    ----------
    tracks
        Marker or keypoint tracks ``(cameras, frames, points, 2)``, each camera on its
        own clock (frame ``k`` at ``k / rate_hz`` of that camera).
    rig
        The calibrated cameras, in metres, named as ``tracks.camera_names``.
    drop
        The dropped object's track in each camera, on the same clocks; finds the
        cameras' start offsets.  Without it, ``offsets_s`` must be given (or the
        cameras are taken as synchronous).
    offsets_s
        Known start offsets ``(cameras,)``, seconds, camera 0 = 0.
    refine
        Refine the offsets by cross-correlating the tracks' 2D speeds (default: only
        when there is no dropped object — its release and impact are already good to
        ~1 ms, and speed correlation misleads between far-apart viewpoints).
    max_reprojection_px, noise_px
        Outlier gating and the pixel noise behind the 3D covariance.
    """
    from gaitscope.camera.sync import DropSync, refine_offsets, resample_to_common
    from gaitscope.camera.triangulate import triangulate

    if len(rig) != tracks.n_cameras:
        raise InvalidInput(f"{tracks.n_cameras} cameras of tracks but {len(rig)} in the rig",
                           source="reconstruct", field="rig")
    if drop is not None:
        offsets = DropSync().fit(drop, drop.rate_hz).offsets_s_
    elif offsets_s is not None:
        offsets = np.asarray(offsets_s, dtype=float)
    else:
        offsets = np.zeros(tracks.n_cameras)
    if refine is None:
        refine = drop is None
    if refine and tracks.n_cameras > 1:
        offsets = refine_offsets(tracks, tracks.rate_hz, offsets)
    common = resample_to_common(tracks, offsets, tracks.rate_hz)
    tri = triangulate(common, rig, max_reprojection_px=max_reprojection_px, noise_px=noise_px)
    trial = Trial(tri.motion, meta={"offsets_s": offsets.tolist(),
                                    "source": "gaitscope.pipelines.stereo"})
    return StereoResult(trial, offsets, tri.reprojection_px, tri.n_cameras)
