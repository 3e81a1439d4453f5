"""One RGB-D camera, possibly on a moving robot: 3D joints in a fixed world frame (seed 001).

Per frame (:class:`RGBDCapture`, usable as a stream):

1. depth: hole filling, bilateral filter, gated temporal average (§II.A), on the
   keypoints' neighbourhood;
2. lifting: a robust depth at each 2D keypoint, back-projected (camera frame);
3. camera pose: seed 001's square human mask around the 2D joints, ORB relocalization
   in the pre-built map of the room, frame-to-frame tracking between relocalizations
   (§II.B) — or, without a map, a camera standing still;
4. the canonical frame (seed 001, eq. 1): joints ``X_E = {E}T{C} X_C``, with {E} the
   map's frame turned so that the map's floor plane is ``z = 0``, z up;
5. a per-joint Kalman filter in that fixed frame (state: position and velocity), which
   predicts joints whose detection is lost; the noise model keeps each joint's depth
   from the camera.

:func:`run_rgbd` runs a whole recording and hands the trial to the analysis core
(gait speed, step length, joint angles).  Filtering in the world frame rather than the
camera's is our choice: a camera on a robot turns and moves, and its own motion is no
constant-velocity motion of the joints.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope.data import Camera, Keypoints2D, Motion, Trial
from gaitscope.errors import InvalidInput

__all__ = ["RGBDCapture", "CaptureFrame", "RGBDResult", "run_rgbd", "write_rgbd", "rgbd_quality",
           "floor_frame", "build_map", "read_frames", "read_poses"]

_SOURCE = "pipelines.rgbd"


def floor_frame(normal: np.ndarray, offset_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``(R, t)`` taking the plane ``n · x + d = 0`` to ``z = 0`` with ``n`` to +z.

    The smallest rotation turning ``n`` onto +z, then a shift along z (seed 001's
    canonical frame: the floor is the ground plane).
    """
    from gaitscope.kinematics.frames import rotation_onto_z

    R, _ = rotation_onto_z(normal)
    return R, np.array([0.0, 0.0, float(offset_m)])


@dataclass(frozen=True, eq=False)
class CaptureFrame:
    """One processed frame.

    Attributes
    ----------
    index
        Frame number since the last reset.
    joints_m
        ``(points, 3)`` Kalman-filtered joints in the world frame (predicted for lost
        joints; NaN before a joint's first measurement, beyond the prediction horizon,
        or while the camera is lost).
    raw_m
        ``(points, 3)`` lifted joints in the world frame, before the filter.
    depth_m
        ``(points,)`` their depths from the camera.
    camera_R, camera_t
        World → camera pose ``(3, 3)``, ``(3,)`` (NaN when lost).
    mode
        How the pose was found: ``"static"``, ``"relocalized"``, ``"tracked"`` or
        ``"lost"``.
    latency_ms
        Wall time of this frame, and of its localization alone.
    """

    index: int
    joints_m: np.ndarray
    raw_m: np.ndarray
    depth_m: np.ndarray
    camera_R: np.ndarray  # noqa: N815 (rotation matrix, as R elsewhere)
    camera_t: np.ndarray
    mode: str
    n_inliers: int
    latency_ms: float
    localization_ms: float


class RGBDCapture:
    """Frame-by-frame 3D joints from one RGB-D camera (seed 001 §II).

    Parameters
    ----------
    camera
        Intrinsics of the colour camera the depth is registered to (pose unused).
    names
        Canonical names of the 2D keypoints, in order.
    keyframe_map
        The room's :class:`~gaitscope.rgbd.KeyframeMap` (``None``: the camera stands
        still, and the world is its frame levelled on the floor seen in the first
        depth frame).
    rate_hz
        Frame rate (seed 001: 30 fps).
    mask_margin
        Growth of seed 001's square human mask, fraction of its side (``None``: no
        mask).
    kalman
        A :class:`~gaitscope.rgbd.JointTracker`, ``None`` for the default, ``False``
        for none.
    localizer_options
        Passed to :class:`~gaitscope.rgbd.Localizer` (``relocalize_every`` …).
    depth_filter, lifter
        The stages (defaults :class:`~gaitscope.rgbd.DepthFilter`,
        :class:`~gaitscope.rgbd.DepthLifter`).
    depth_scale
        Raw units per metre of uint16 depth frames.
    """

    def __init__(self, camera: Camera, names: tuple[str, ...], *, keyframe_map=None,
                 rate_hz: float = 30.0, mask_margin: float | None = 0.1, kalman=None,
                 localizer_options: dict | None = None, depth_filter=None, lifter=None,
                 depth_scale: float = 1000.0) -> None:
        self.camera = camera
        self.names = names
        self.keyframe_map = keyframe_map
        self.rate_hz = rate_hz
        self.mask_margin = mask_margin
        self.kalman = kalman
        self.localizer_options = localizer_options
        self.depth_filter = depth_filter
        self.lifter = lifter
        self.depth_scale = depth_scale

    def reset(self) -> RGBDCapture:
        """Start a new recording; returns self."""
        from gaitscope.rgbd import JointTracker, Localizer, RGBDStream

        if not isinstance(self.camera, Camera):
            raise InvalidInput(f"expected a Camera, got {type(self.camera).__name__}",
                               source=_SOURCE, field="camera")
        self.stream_ = RGBDStream(self.camera, names=tuple(self.names),
                                  depth_filter=self.depth_filter, lifter=self.lifter,
                                  kalman=False, rate_hz=self.rate_hz,
                                  depth_scale=self.depth_scale)
        self.stream_.reset()
        self.tracker_ = None if self.kalman is False else \
            (JointTracker() if self.kalman is None else self.kalman)
        if self.tracker_ is not None:
            self.tracker_.reset(len(self.names), self.rate_hz)
        self.localizer_ = None
        self.level_ = None
        if self.keyframe_map is not None:
            self.localizer_ = Localizer(self.keyframe_map, self.camera,
                                        **(self.localizer_options or {})).reset()
            m = self.keyframe_map
            if np.isfinite(m.floor_normal).all() and np.isfinite(m.floor_offset_m):
                self.level_ = floor_frame(m.floor_normal, m.floor_offset_m)
        self.n_frames_ = 0
        return self

    def _static_pose(self, depth_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World → camera of a still camera: its own frame, levelled on the floor."""
        from gaitscope.kinematics import fit_floor
        from gaitscope.rgbd.lift import back_project

        if self.level_ is None:
            h, w = depth_m.shape
            v, u = np.mgrid[0:h:4, 0:w:4]
            z = depth_m[v, u]
            ok = np.isfinite(z)
            pts = back_project(np.stack([u[ok], v[ok]], -1).astype(float), z[ok], self.camera)
            plane = fit_floor(pts, up=(0.0, -1.0, 0.0))     # camera y points down
            if not np.isfinite(plane.normal).all():
                raise InvalidInput("no floor in the first depth frame, and no map to level "
                                   "the world with", source=_SOURCE, field="depth")
            self.level_ = floor_frame(plane.normal, plane.offset_m)
        R_l, t_l = self.level_                     # camera → world is the levelling itself
        return R_l.T, -R_l.T @ t_l

    def process(self, color: np.ndarray, depth: np.ndarray,
                keypoints_frame: tuple[np.ndarray, np.ndarray]) -> CaptureFrame:
        """Process one frame: ``color (H, W, 3)``, ``depth (H, W)`` (metres, uint16 or
        the 8-bit streaming encoding) and ``(xy (points, 2), confidence (points,))``."""
        from gaitscope.rgbd import human_mask

        t0 = time.perf_counter()
        if not hasattr(self, "n_frames_"):
            self.reset()
        lifted = self.stream_.process(color, depth, keypoints_frame)
        depth_m = self.stream_.depth_frame_m_          # decoded once, by the stream
        xy = np.asarray(keypoints_frame[0], dtype=float)
        t1 = time.perf_counter()
        if self.localizer_ is None:
            R, t = self._static_pose(depth_m)
            mode, inliers = "static", 0
        else:
            mask = None
            if self.mask_margin is not None and np.isfinite(xy).all(axis=1).sum() >= 2:
                mask = human_mask(xy, self.camera.size, self.mask_margin)
            pose = self.localizer_.localize(color, depth_m, mask).pose_
            R, t, mode, inliers = pose.R, pose.t, pose.mode, pose.n_inliers
            if self.level_ is not None and np.isfinite(R).all():
                R_l, t_l = self.level_          # map → world; camera pose in the world
                R, t = R @ R_l.T, t - R @ R_l.T @ t_l
        loc_ms = (time.perf_counter() - t1) * 1e3
        # camera → world: X_w = Rᵀ (X_c − t)   (seed 001, eq. 1)
        raw_w = (lifted.raw - t) @ R
        depth_c = lifted.raw[:, 2]
        joints = raw_w
        if self.tracker_ is not None:
            joints = self.tracker_.update(raw_w, lifted.confidence, depth_m=depth_c)
        self.n_frames_ += 1
        return CaptureFrame(self.n_frames_ - 1, np.array(joints), raw_w, depth_c, R, t, mode,
                            int(inliers), (time.perf_counter() - t0) * 1e3, loc_ms)

    def run(self, frames: Iterable[tuple[np.ndarray, np.ndarray, tuple]]) -> Iterator[CaptureFrame]:
        """Process ``(color, depth, (xy, confidence))`` frames as they arrive."""
        self.reset()
        for color, depth, kp in frames:
            yield self.process(color, depth, kp)


@dataclass
class RGBDResult:
    """A whole RGB-D recording in the world frame.

    Attributes
    ----------
    trial
        Joints ``(frames, points, 3)`` in the canonical world frame (floor ``z = 0``).
    raw
        The same before the Kalman filter.
    camera_R, camera_t
        World → camera poses ``(frames, 3, 3)``, ``(frames, 3)``.
    modes, n_inliers, latency_ms, localization_ms
        ``(frames,)`` per-frame localization mode, inliers and wall times.
    analysis
        The analysis core's result (None when not asked for, or too short to analyse).
    notes
        Warnings (e.g. why the analysis was skipped).
    """

    trial: Trial
    raw: Motion
    camera_R: np.ndarray  # noqa: N815 (rotation matrix, as R elsewhere)
    camera_t: np.ndarray
    modes: np.ndarray
    n_inliers: np.ndarray
    latency_ms: np.ndarray
    localization_ms: np.ndarray
    analysis: object | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def camera_centers_m(self) -> np.ndarray:
        """``(frames, 3)`` camera positions in the world frame."""
        return -np.einsum("fji,fj->fi", self.camera_R, self.camera_t)


def run_rgbd(colors: np.ndarray | Iterable[np.ndarray], depths: np.ndarray | Iterable,
             keypoints: Keypoints2D, camera: Camera, *, keyframe_map=None,
             analyze: bool = True, smooth: bool = True, repair_bones: bool = False,
             **options) -> RGBDResult:
    """Run :class:`RGBDCapture` over a recording and analyse the walk.

    Parameters
    ----------
    colors, depths
        ``(frames, H, W, 3)`` colour and ``(frames, H, W)`` depth frames (or iterables).
    keypoints
        One camera's 2D keypoints ``(1, frames, points, 2)``, canonical names.
    camera
        The colour camera's intrinsics.
    keyframe_map
        The room's map (moving camera); ``None`` for a still camera.
    analyze
        Run the analysis core (events, spatiotemporal parameters, angles).
    smooth
        Replace the causal (streaming) Kalman estimates by the RTS-smoothed ones.
    repair_bones
        Move joints that break the recording's bone lengths along their camera rays
        (:func:`gaitscope.rgbd.bones.repair_with_bones`: a joint hidden behind the other
        leg takes the occluder's depth).  On the twin it shortens the error's tail and
        raises the median with a noisy detector (``bench/rgbd_twin.py``).
    options
        Passed to :class:`RGBDCapture`.
    """
    if not isinstance(keypoints, Keypoints2D) or keypoints.n_cameras != 1:
        raise InvalidInput("expected the 2D keypoints of one camera", source=_SOURCE,
                           field="keypoints")
    cap = RGBDCapture(camera, keypoints.names, keyframe_map=keyframe_map,
                      rate_hz=keypoints.rate_hz, **options)
    cap.reset()
    frames = []
    for k, (color, depth) in enumerate(zip(colors, depths, strict=False)):
        if k >= keypoints.n_frames:
            break
        frames.append(cap.process(color, depth, (keypoints.xy[0, k], keypoints.confidence[0, k])))
    if len(frames) != keypoints.n_frames:
        raise InvalidInput(f"{len(frames)} colour/depth frames for {keypoints.n_frames} "
                           "frames of keypoints", source=_SOURCE, field="frames")
    names, rate = keypoints.names, keypoints.rate_hz
    raw = Motion(np.stack([f.raw_m for f in frames]), names, rate, "world")
    joints = Motion(np.stack([f.joints_m for f in frames]), names, rate, "world")
    depth = np.stack([f.depth_m for f in frames])
    R_all = np.stack([f.camera_R for f in frames])
    t_all = np.stack([f.camera_t for f in frames])
    if repair_bones:
        import dataclasses

        from gaitscope.rgbd.bones import repair_with_bones

        raw_c = np.einsum("fij,fpj->fpi", R_all, raw.positions) + t_all[:, None]
        rep_c, _ = repair_with_bones(raw_c, names)
        raw = dataclasses.replace(raw, positions=np.einsum("fji,fpj->fpi", R_all,
                                                           rep_c - t_all[:, None]))
        depth = rep_c[..., 2]
        if not smooth or cap.tracker_ is None:
            joints = raw
    if smooth and cap.tracker_ is not None:
        # the whole recording is at hand: the RTS smoother removes the causal filter's lag
        conf = np.where(np.isfinite(raw.positions).all(axis=-1), keypoints.confidence[0], np.nan)
        joints = cap.tracker_.smooth(raw, confidence=conf, depth_m=depth).smoothed_
    res = RGBDResult(Trial(joints, meta={"source": "gaitscope.pipelines.rgbd"}), raw,
                     R_all, t_all,
                     np.array([f.mode for f in frames]), np.array([f.n_inliers for f in frames]),
                     np.array([f.latency_ms for f in frames]),
                     np.array([f.localization_ms for f in frames]))
    lost = np.mean(res.modes == "lost")
    if lost > 0.2:
        res.notes.append(f"the camera was lost in {100 * lost:.0f} % of the frames")
    if analyze:
        from gaitscope.pipelines.analyze import analyze_trial

        try:
            res.analysis = analyze_trial(res.trial)
        except InvalidInput as exc:
            res.notes.append(f"no gait analysis: {exc.message}")
    return res


def rgbd_quality(result: RGBDResult) -> dict[str, object]:
    """Plain-data quality facts of a recording (``quality.json``, read by the report).

    Per joint: ``depth_valid_pct`` — frames with a valid depth at the detected keypoint
    (the lifted, unfiltered joint is finite); ``coverage_pct`` — frames where the output
    joint is finite; ``gaps_filled`` — frames the Kalman filter predicted (output finite,
    lifted joint missing).  Also the localization modes and the notes as warnings.
    """
    raw = np.isfinite(result.raw.positions).all(axis=-1)          # (frames, points)
    out = np.isfinite(result.trial.motion.positions).all(axis=-1)
    names = result.trial.motion.names
    n = max(raw.shape[0], 1)
    return {
        "setup": "rgbd",
        "frames": int(raw.shape[0]),
        "depth_valid_pct": {k: float(100 * v / n) for k, v in zip(names, raw.sum(0),
                                                                    strict=True)},
        "coverage_pct": {k: float(100 * v / n) for k, v in zip(names, out.sum(0),
                                                                 strict=True)},
        "gaps_filled": {k: int(v) for k, v in zip(names, (out & ~raw).sum(0), strict=True)},
        "lost_pct": float(100 * np.mean(result.modes == "lost")) if len(result.modes) else 0.0,
        "warnings": list(result.notes),
    }


def write_rgbd(result: RGBDResult, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the world-frame joints (C3D, TRC), the camera path (``rgbd.json``), the
    quality facts (``quality.json``, :func:`rgbd_quality`) and the analysis."""
    from gaitscope import io
    from gaitscope.io.files import atomic_path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, obj in (("joints.c3d", result.trial), ("joints.trc", result.trial.motion)):
        io.write(out / name, obj)
        files.append(out / name)
    c = result.camera_centers_m
    summary = {
        "frames": int(len(result.modes)),
        "modes": {str(m): int(n) for m, n in zip(*np.unique(result.modes, return_counts=True),
                                                 strict=True)},
        "latency_ms_median": float(np.median(result.latency_ms)),
        "localization_ms_median": float(np.median(result.localization_ms)),
        "camera_path_m": [[None if not np.isfinite(v) else float(v) for v in row] for row in c],
        "notes": result.notes,
    }
    with atomic_path(out / "rgbd.json") as tmp:
        Path(tmp).write_text(json.dumps(summary, indent=1))
    files.append(out / "rgbd.json")
    with atomic_path(out / "quality.json") as tmp:
        Path(tmp).write_text(json.dumps(rgbd_quality(result), indent=1))
    files.append(out / "quality.json")
    if result.analysis is not None:
        from gaitscope.pipelines.analyze import write_analysis

        files += write_analysis(result.analysis, out)
    return files


def build_map(colors: np.ndarray, depths: np.ndarray, camera: Camera, *,
              poses: tuple[np.ndarray, np.ndarray] | None = None, **options):
    """The room's keyframe map from RGB-D frames (poses known or chained); see
    :class:`gaitscope.rgbd.MapBuilder`."""
    from gaitscope.rgbd import MapBuilder

    R, t = (None, None) if poses is None else poses
    return MapBuilder(**options).build(np.asarray(colors), np.asarray(depths), camera, R=R, t=t)


# -- folders on disk (the CLI) ------------------------------------------------------------
def read_frames(color_dir: str | os.PathLike[str], depth_dir: str | os.PathLike[str], *,
                depth_scale: float = 1000.0) -> tuple[np.ndarray, np.ndarray]:
    """A recording's colour ``(F, H, W, 3)`` uint8 and depth ``(F, H, W)`` float32 metres
    from two folders of numbered images (16-bit depth PNGs, ``depth_scale`` units per
    metre), matched by order; different counts or sizes are one clear error."""
    from gaitscope.io.depth import read_depth_png
    from gaitscope.io.video import image_files
    from gaitscope.io.video import read_frames as read_images

    colors = read_images(color_dir)
    files = image_files(depth_dir, "*.png")
    if len(files) != len(colors):
        raise InvalidInput(f"{len(files)} depth frames for {len(colors)} colour frames",
                           source=depth_dir, field="frames")
    depths = np.stack([read_depth_png(f, scale=depth_scale).astype(np.float32) for f in files])
    if depths.shape[1:] != colors.shape[1:3]:
        raise InvalidInput(f"depth frames are {depths.shape[2]}×{depths.shape[1]}, colour "
                           f"{colors.shape[2]}×{colors.shape[1]}: register the depth to the "
                           "colour camera first", source=depth_dir, field="size")
    return colors, depths


def read_poses(path: str | os.PathLike[str], n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """World → camera poses from a TUM-style file (``id tx ty tz qx qy qz qw`` per frame,
    camera → world, ``#`` comments), one row per frame."""
    from scipy.spatial.transform import Rotation

    from gaitscope.io.files import existing_file

    p = existing_file(path)
    try:
        rows = np.loadtxt(p, comments="#", ndmin=2)
    except ValueError as exc:
        raise InvalidInput(f"not a pose table ({exc})", source=p) from None
    if rows.shape[1] != 8 or not np.isfinite(rows).all():
        raise InvalidInput(f"expected 8 finite numbers per row, got {rows.shape[1]}",
                           source=p, field="rows")
    if len(rows) != n_frames:
        raise InvalidInput(f"{len(rows)} poses for {n_frames} frames", source=p,
                           field="rows")
    norm = np.linalg.norm(rows[:, 4:8], axis=1)
    if not (np.abs(norm - 1) < 1e-3).all():
        raise InvalidInput("quaternions are not unit length", source=p, field="qx qy qz qw")
    R_cw = Rotation.from_quat(rows[:, 4:8]).as_matrix()
    R = np.swapaxes(R_cw, 1, 2)
    return R, -np.einsum("fij,fj->fi", R, rows[:, 1:4])
