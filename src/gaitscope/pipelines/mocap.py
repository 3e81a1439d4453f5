"""Motion capture with a calibrated camera rig: 2D tracks → 3D trial → gait analysis.

The job behind ``gaitscope mocap``: per-camera 2D marker or keypoint tracks (a
gaitscope track file, or OpenPose JSON folders) and the rig's calibration become a 3D
trial (:func:`gaitscope.pipelines.stereo.reconstruct`: dropped-object synchronisation,
one time base, N-camera triangulation), which is then levelled and analysed.

Levelling: the dropped object of seed 002 §5.1.4 falls with gravity, so the
acceleration of its triangulated centre during the fall is ``g`` pointing down — a
truer vertical than the cameras' tilt or a rod on the floor gives.  Its magnitude is a
check of the rig's metric scale (9.81 m/s²).  The world is turned about its origin so
that z points up; nothing is moved when the fall is too short to fit.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope.data import CameraRig, Keypoints2D, Subject, Trial
from gaitscope.errors import InvalidInput

__all__ = ["MocapResult", "run_mocap", "write_mocap", "gravity_from_drop", "STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.80665
"""m/s²."""
_SOURCE = "pipelines.mocap"


@dataclass
class MocapResult:
    """A reconstruction and its analysis.

    Attributes
    ----------
    stereo
        The :class:`~gaitscope.pipelines.stereo.StereoResult` (levelled trial, offsets,
        reprojection errors, cameras per point).
    analysis
        The :class:`~gaitscope.pipelines.analyze.Analysis` of the trial (None when not
        asked for).
    gravity_m_s2
        The dropped object's acceleration in the calibrated frame, ``(3,)`` (NaN
        without a drop).
    tilt_deg
        Angle the world was turned to make z point up (0 when not levelled).
    quality
        Plain data: per point coverage %, reprojection px (median, 95th percentile),
        offsets (ms), gravity check.
    """

    stereo: object
    analysis: object | None
    gravity_m_s2: np.ndarray
    tilt_deg: float
    quality: dict[str, object] = field(default_factory=dict)


def _check_tracks(tracks: Keypoints2D, rig: CameraRig, what: str) -> None:
    if not isinstance(tracks, Keypoints2D):
        raise InvalidInput(f"expected Keypoints2D, got {type(tracks).__name__}", source=what,
                           field="tracks")
    if tracks.n_cameras != len(rig):
        raise InvalidInput(f"{tracks.n_cameras} cameras of tracks but {len(rig)} in the "
                           "calibration", source=what, field="cameras")
    if tuple(tracks.camera_names) != tuple(rig.names):
        raise InvalidInput(f"cameras {list(tracks.camera_names)} but the calibration has "
                           f"{list(rig.names)}", source=what, field="camera_names")
    for c, name in enumerate(tracks.camera_names):
        if not np.isfinite(tracks.xy[c]).any():
            raise InvalidInput(f"camera {name!r} has no tracked point in any frame",
                               source=what, field=name)


def gravity_from_drop(drop: Keypoints2D, rig: CameraRig, offsets_s: np.ndarray,
                      release_s: float, impact_s: float) -> tuple[np.ndarray, float]:
    """Acceleration ``(3,)`` m/s² of the dropped object's free fall, calibrated frame,
    and the standard deviation of its direction, degrees.

    The object's track is put on camera 0's clock, triangulated, and a parabola is
    fitted per axis to its centre between 40 ms after the release and 20 ms before
    the first impact (seed 002 §5.1.4's drop).  The direction's SD comes from the fit's
    residuals (a narrow stereo baseline leaves the depth axis noisy).  NaN (and an
    infinite SD) when fewer than 6 samples fall in that window.
    """
    from gaitscope.camera.sync import resample_to_common
    from gaitscope.camera.triangulate import triangulate

    common = resample_to_common(drop, offsets_s, drop.rate_hz)
    X = triangulate(common, rig, max_reprojection_px=None).motion.positions[:, 0]
    t = common.t0_s + np.arange(common.n_frames) / common.rate_hz
    end = impact_s if np.isfinite(impact_s) else t[-1]
    window = (t > release_s + 0.04) & (t < end - 0.02) & np.isfinite(X).all(axis=1)
    if window.sum() < 6:
        return np.full(3, np.nan), np.inf
    tw = t[window] - t[window].mean()
    V = np.vander(tw, 3)                                   # t², t, 1
    coef, res, *_ = np.linalg.lstsq(V, X[window], rcond=None)
    g = 2.0 * coef[0]
    dof = max(int(window.sum()) - 3, 1)
    sd = np.sqrt(np.linalg.inv(V.T @ V)[0, 0] * (X[window] - V @ coef).var(axis=0) * len(tw)
                 / dof) * 2.0                              # per-axis SD of g
    horizontal = np.linalg.norm(np.cross(sd, g / np.linalg.norm(g)))
    return g, float(np.degrees(horizontal / np.linalg.norm(g)))


def _levelling(g: np.ndarray) -> tuple[np.ndarray, float]:
    """Rotation taking ``−g`` onto +z (smallest turn) and its angle in degrees."""
    import cv2

    up = -g / np.linalg.norm(g)
    axis = np.cross(up, [0.0, 0.0, 1.0])
    s, c = np.linalg.norm(axis), float(up[2])
    angle = float(np.arctan2(s, c))
    if s < 1e-12:
        return np.eye(3), 0.0
    return cv2.Rodrigues(axis / s * angle)[0], float(np.degrees(angle))


def run_mocap(tracks: Keypoints2D, rig: CameraRig, *, drop: Keypoints2D | None = None,
              offsets_s: np.ndarray | None = None, level: bool = True,
              cutoff_hz: float | None = 6.0, analyze: bool = True,
              max_reprojection_px: float | None = 3.0, subject: Subject | None = None,
              static: Trial | None = None, measurements: dict[str, float] | None = None,
              max_level_sd_deg: float = 0.3, source: str = "tracks") -> MocapResult:
    """Reconstruct a trial from 2D tracks and analyse it.

    Parameters
    ----------
    tracks
        ``(cameras, frames, points, 2)`` pixels, each camera on its own clock, cameras
        named and ordered as in ``rig``.
    rig
        The calibrated cameras (metres).
    drop
        The dropped object's tracks on the same clocks (synchronisation, levelling).
    offsets_s
        Known start offsets ``(cameras,)`` when there is no drop (default synchronous).
    level
        Turn the world so z is up along the drop's gravity, when its direction is known
        to ``max_level_sd_deg`` (one SD) or better.
    cutoff_hz
        Low-pass of the trajectories before the analysis (zero-lag Butterworth).
    analyze
        Run the analysis core on the trial.
    max_reprojection_px
        Outlier-camera gate of the triangulation.
    subject, static, measurements
        Who walked (the Plug-in-Gait model needs leg lengths, knee and ankle widths),
        their static calibration trial, and measurements (metres) overriding both.
    source
        Name of the input, for error messages.
    """
    from gaitscope.camera.scale import transform_rig
    from gaitscope.camera.sync import DropSync
    from gaitscope.pipelines.stereo import reconstruct

    _check_tracks(tracks, rig, source)
    gravity, gravity_sd_deg, tilt = np.full(3, np.nan), np.inf, 0.0
    if drop is not None:
        _check_tracks(drop, rig, "drop")
        sync = DropSync().fit(drop, drop.rate_hz)
        offsets = sync.offsets_s_
        gravity, gravity_sd_deg = gravity_from_drop(drop, rig, offsets,
                                                    float(sync.release_s_[0]),
                                                    float(sync.impact_s_[0]))
        if level and np.isfinite(gravity).all() and gravity_sd_deg <= max_level_sd_deg:
            R, tilt = _levelling(gravity)
            rig = transform_rig(rig, R, np.zeros(3))
        result = reconstruct(tracks, rig, offsets_s=offsets, refine=False,
                             max_reprojection_px=max_reprojection_px)
    else:
        result = reconstruct(tracks, rig, offsets_s=offsets_s,
                             max_reprojection_px=max_reprojection_px)
    motion = result.trial.motion
    if not np.isfinite(motion.positions).any():
        raise InvalidInput("no point was seen by two cameras at once: check that the "
                           "calibration belongs to these cameras", source=source,
                           field="tracks")
    analysis = None
    if analyze:
        from gaitscope.pipelines.analyze import analyze_trial

        trial = result.trial if subject is None else result.trial.replace(subject=subject)
        analysis = analyze_trial(trial, static, cutoff_hz=cutoff_hz,
                                 measurements=measurements)
    seen = np.isfinite(motion.positions).all(axis=-1)
    rep = result.reprojection_px[np.isfinite(result.reprojection_px)]
    quality = {
        "cameras": list(rig.names),
        "offsets_ms": (1000 * np.asarray(result.offsets_s)).tolist(),
        "coverage_pct": {n: float(100 * seen[:, i].mean()) for i, n in enumerate(motion.names)},
        "reprojection_px_median": float(np.median(rep)) if rep.size else None,
        "reprojection_px_p95": float(np.percentile(rep, 95)) if rep.size else None,
        "gravity_m_s2": None if not np.isfinite(gravity).all()
        else float(np.linalg.norm(gravity)),
        "gravity_direction_sd_deg": None if not np.isfinite(gravity_sd_deg)
        else gravity_sd_deg,
        "levelled_by_deg": tilt,
    }
    return MocapResult(result, analysis, gravity, tilt, quality)


def write_mocap(result: MocapResult, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the 3D trial (C3D, TRC), the reconstruction report and the analysis."""
    from gaitscope import io
    from gaitscope.io._common import atomic_path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trial: Trial = result.stereo.trial
    files = []
    for name, obj in (("trial.c3d", trial), ("trial.trc", trial.motion)):
        io.write(out / name, obj)
        files.append(out / name)
    with atomic_path(out / "reconstruction.json") as tmp:
        Path(tmp).write_text(json.dumps(result.quality, indent=1))
    files.append(out / "reconstruction.json")
    if result.analysis is not None:
        from gaitscope.pipelines.analyze import write_analysis

        files += write_analysis(result.analysis, out)
    return files
