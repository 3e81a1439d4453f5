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

import dataclasses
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
        offsets (ms), gravity check, and ``clock_shift_s``: the trial's times are camera
        0's clock plus this (0 unless an earlier camera made it start before 0).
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


def run_mocap(tracks: Keypoints2D, rig: CameraRig, *, drop: Keypoints2D | None = None,
              offsets_s: np.ndarray | None = None, level: bool = True,
              cutoff_hz: float | None = 6.0, analyze: bool = True,
              max_reprojection_px: float | None = 3.0, subject: Subject | None = None,
              static: Trial | None = None, measurements: dict[str, float] | None = None,
              max_level_sd_deg: float = 0.3, source: str = "tracks",
              max_gap_s: float | None = 0.1) -> MocapResult:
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
    max_gap_s
        Fill occlusion gaps up to this long before the analysis (cubic spline; the
        frames filled per point are reported); ``None``: no filling.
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
    from gaitscope.kinematics.frames import rotation_onto_z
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
            R, tilt_rad = rotation_onto_z(-gravity)
            tilt = float(np.degrees(tilt_rad))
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
    # the common time base starts with the earliest camera, possibly before camera 0:
    # trim the frames where nothing was reconstructed, and start the trial's clock at
    # 0 if it would start before (C3D cannot hold negative times)
    seen_any = np.isfinite(motion.positions).any(axis=(1, 2))
    first, last = np.flatnonzero(seen_any)[[0, -1]]
    motion = motion.slice_frames(int(first), int(last) + 1)
    shift = max(0.0, -motion.t0_s)
    if shift:
        motion = dataclasses.replace(motion, t0_s=motion.t0_s + shift)
    keep = slice(int(first), int(last) + 1)
    result = dataclasses.replace(
        result, trial=result.trial.replace(motion=motion),
        reprojection_px=result.reprojection_px[keep], n_cameras=result.n_cameras[keep])
    analysis = None
    if analyze:
        from gaitscope.pipelines.analyze import analyze_trial

        trial = result.trial if subject is None else result.trial.replace(subject=subject)
        analysis = analyze_trial(trial, static, cutoff_hz=cutoff_hz,
                                 measurements=measurements, max_gap_s=max_gap_s)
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
        "clock_shift_s": shift,
    }
    return MocapResult(result, analysis, gravity, tilt, quality)


def write_mocap(result: MocapResult, out_dir: str | os.PathLike[str], *,
                calibration: str | os.PathLike[str] | None = None) -> list[Path]:
    """Write the 3D trial (C3D, TRC), the reconstruction report and the analysis.

    ``calibration``: the rig's calibration TOML; the checks of the report written
    beside it by ``gaitscope calibrate`` go into ``reconstruction.json`` as
    ``calibration`` (:func:`~gaitscope.pipelines.calibrate.calibration_brief`)."""
    from gaitscope import io
    from gaitscope.io.files import atomic_path
    from gaitscope.pipelines.calibrate import calibration_brief

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trial: Trial = result.stereo.trial
    files = []
    for name, obj in (("trial.c3d", trial), ("trial.trc", trial.motion)):
        io.write(out / name, obj)
        files.append(out / name)
    doc = dict(result.quality)
    brief = calibration_brief(calibration) if calibration is not None else None
    if brief is not None:
        doc["calibration"] = brief
    with atomic_path(out / "reconstruction.json") as tmp:
        Path(tmp).write_text(json.dumps(doc, indent=1))
    files.append(out / "reconstruction.json")
    if result.analysis is not None:
        from gaitscope.pipelines.analyze import write_analysis

        files += write_analysis(result.analysis, out)
    return files


def run_mocap_people(detections: list[list[np.ndarray]], names: tuple[str, ...],
                     rig: CameraRig, *, rate_hz: float, offsets_s: np.ndarray | None = None,
                     associator: object | None = None, **options: object
                     ) -> list[MocapResult]:
    """Markerless capture of several people: associate, then reconstruct each.

    Parameters
    ----------
    detections
        ``[camera][frame] (people, points, 3)`` of ``x, y, confidence`` in each camera's
        own frames (e.g. :func:`gaitscope.io.openpose.read_openpose_people`).
    names
        The keypoint names.
    rig
        The calibrated cameras, in the order of ``detections``.
    rate_hz
        Frame rate of every camera.
    offsets_s
        Start of each camera's clock on camera 0's, seconds (default synchronous).  The
        whole-frame part is undone before the people are associated, the sub-frame
        part by the resampling of :func:`run_mocap`.
    associator
        A :class:`gaitscope.camera.associate.PersonAssociator` (default settings if
        None).
    options
        Passed to :func:`run_mocap` (``cutoff_hz``, ``analyze`` …).

    Returns
    -------
    list of MocapResult
        One per person found, in order of first appearance.
    """
    import dataclasses

    from gaitscope.camera.associate import PersonAssociator

    if len(detections) != len(rig):
        raise InvalidInput(f"{len(detections)} cameras of detections but {len(rig)} in the "
                           "calibration", source=_SOURCE, field="cameras")
    off = np.zeros(len(rig)) if offsets_s is None else np.asarray(offsets_s, dtype=float)
    if off.shape != (len(rig),) or not np.isfinite(off).all():
        raise InvalidInput(f"expected {len(rig)} finite offsets, got {offsets_s!r}",
                           source=_SOURCE, field="offsets_s")
    off = off - off[0]
    shift = np.rint(off * rate_hz).astype(int)
    shift -= shift.min()
    n = max(len(d) + s for d, s in zip(detections, shift, strict=True))
    empty = np.zeros((0, len(names), 3))
    aligned = [[empty] * s + list(d) + [empty] * (n - s - len(d))
               for d, s in zip(detections, shift, strict=True)]
    assoc = associator if associator is not None else PersonAssociator()
    assoc.fit(aligned, rig, rate_hz=rate_hz, names=names)
    residual = off - (shift - shift[0]) / rate_hz
    results = []
    for k, person in enumerate(assoc.persons_):
        person = dataclasses.replace(person, camera_names=rig.names)
        results.append(run_mocap(person, rig, offsets_s=residual, source=f"person {k + 1}",
                                 **options))
    return results
