"""The vertical from the dropped object's free fall (seed 002 §5.1.4).

The object dropped before a walk falls with gravity, so the acceleration of its
triangulated centre during the fall is ``g`` pointing down: a truer vertical than the
cameras' tilt or a rod on the floor gives, and its magnitude checks the rig's metric
scale (9.81 m/s²).  :func:`level_rig` turns the world about its origin so that z points
up, when the fall is long enough to know the direction.
"""

from __future__ import annotations

import numpy as np

from gaitscope.camera.scale import transform_rig
from gaitscope.camera.sync import resample_to_common
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import CameraRig, Keypoints2D
from gaitscope.kinematics.frames import rotation_onto_z

__all__ = ["STANDARD_GRAVITY", "gravity_from_drop", "level_rig"]

STANDARD_GRAVITY = 9.80665
"""m/s²."""


def gravity_from_drop(drop: Keypoints2D, rig: CameraRig, offsets_s: np.ndarray,
                      release_s: float, impact_s: float) -> tuple[np.ndarray, float]:
    """Acceleration ``(3,)`` m/s² of the dropped object's free fall, calibrated frame,
    and the standard deviation of its direction, degrees.

    The object's track is put on camera 0's clock, triangulated, and a parabola is
    fitted per axis to its centre between 40 ms after the release and 20 ms before
    the first impact.  The direction's SD comes from the fit's residuals (a narrow
    stereo baseline leaves the depth axis noisy).  NaN (and an infinite SD) when fewer
    than 6 samples fall in that window.

    Parameters
    ----------
    drop
        The object's tracks ``(cameras, frames, 1, 2)``, each camera on its own clock.
    rig
        The calibrated cameras.
    offsets_s
        Start of each camera's clock on camera 0's ``(cameras,)``.
    release_s, impact_s
        Release and first impact on camera 0's clock (impact NaN: to the end).
    """
    common = resample_to_common(drop, offsets_s, drop.rate_hz)
    X = triangulate(common, rig, max_reprojection_px=None).motion.positions[:, 0]
    t = common.t0_s + np.arange(common.n_frames) / common.rate_hz
    end = impact_s if np.isfinite(impact_s) else t[-1]
    window = (t > release_s + 0.04) & (t < end - 0.02) & np.isfinite(X).all(axis=1)
    if window.sum() < 6:
        return np.full(3, np.nan), np.inf
    tw = t[window] - t[window].mean()
    V = np.vander(tw, 3)                                   # t², t, 1
    coef, *_ = np.linalg.lstsq(V, X[window], rcond=None)
    g = 2.0 * coef[0]
    dof = max(int(window.sum()) - 3, 1)
    sd = np.sqrt(np.linalg.inv(V.T @ V)[0, 0] * (X[window] - V @ coef).var(axis=0) * len(tw)
                 / dof) * 2.0                              # per-axis SD of g
    horizontal = np.linalg.norm(np.cross(sd, g / np.linalg.norm(g)))
    return g, float(np.degrees(horizontal / np.linalg.norm(g)))


def level_rig(rig: CameraRig, gravity_m_s2: np.ndarray, direction_sd_deg: float, *,
              max_sd_deg: float = 0.3) -> tuple[CameraRig, float]:
    """``rig`` turned about the world origin so that z points against ``gravity``,
    and the angle turned (degrees); the rig as it is (and 0) when gravity is unknown
    or its direction's SD is above ``max_sd_deg``."""
    g = np.asarray(gravity_m_s2, dtype=float)
    if not np.isfinite(g).all() or not direction_sd_deg <= max_sd_deg:
        return rig, 0.0
    R, tilt_rad = rotation_onto_z(-g)
    return transform_rig(rig, R, np.zeros(3)), float(np.degrees(tilt_rad))
