"""Virtual pinhole cameras of the stereo / multi-camera lab, each rendering with its truth.

The set-up is seed 002's: webcams beside the walkway, optical axes parallel to each
other and across the walking direction (§4.1, §5.1.1, Fig. 4.1), 640 × 480 images,
focal lengths near 700 px and Bouguet distortion with zero skew (§5.2, Tables 5.1–5.2),
clips resampled at 20 ms, i.e. 50 Hz (§5.2 item 3), a marked rod on the walking path for
metric scale (§5.1.3) and an object dropped from the hand to synchronise the cameras
(§5.1.4).  Lab frame as :mod:`gaitscope.sim.walking`: x forward, y left, z up, metres;
the cameras stand at ``y = −distance_m`` and look along +y.

Every function returns the rendering and the exact truth it came from, so the
calibration, detection, synchronisation and triangulation stages can be scored.
Randomness comes only from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitscope.data import Camera, CameraRig, Keypoints2D, Motion, Trial, rodrigues_to_matrix
from gaitscope.data.timeseries import resample_linear
from gaitscope.errors import InvalidInput
from gaitscope.sim._images import (
    MarkerView,
    check_rng,
    marker_names,
    number,
    project_markers,
    render_marker_images,
)
from gaitscope.sim._lab_objects import (
    GRAVITY_M_S2,
    DropView,
    RodView,
    camera_offsets,
    camera_times,
    dropped_object,
    rig_focus,
    rod_views,
    start_offsets,
)

__all__ = [
    "DEFAULT_DIST", "MarkerView", "TrialView", "RodView", "DropView", "stereo_rig", "look_at",
    "project_markers", "marker_names", "render_marker_images", "render_trial", "rod_views",
    "dropped_object", "camera_offsets", "camera_times", "rig_focus", "GRAVITY_M_S2",
    "diagonal_rig",
]

DEFAULT_DIST = (-0.05, 0.08, 0.0, 0.0, 0.0)
"""Nominal ``(k1, k2, p1, p2, k3)``: mild barrel distortion of a webcam (seed 002 Tables
5.1–5.2 report k1 = −0.195 / 0.035 and k2 = 0.52 / −0.19 with ±0.05–0.16 uncertainty)."""


# individual variation of stereo_rig's cameras (standard deviations)
_FOCAL_REL_SD = 0.01
_PRINCIPAL_SD_PX = 5.0
_DIST_SD = (0.01, 0.02, 0.0005, 0.0005, 0.0)
_POSITION_SD_M = 0.01
_ROTATION_SD_RAD = np.deg2rad(1.0)


@dataclass(frozen=True, eq=False)
class TrialView(MarkerView):
    """A trial filmed by unsynchronised cameras (:func:`render_trial`).

    The fields of :class:`MarkerView` over ``(cameras, frames, ...)``, frame ``k`` of
    camera ``c`` at local time ``k / rate_hz``, plus the truth of the clocks.

    Parameters
    ----------
    times_s
        ``(cameras, frames)``: the true time of every frame on the trial's clock.
    offsets_s
        ``(cameras,)``: each camera's start offset, ``times_s[c, 0] − motion.t0_s``.
    """

    times_s: np.ndarray
    offsets_s: np.ndarray

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("times_s", "offsets_s"):
            value = np.array(getattr(self, name), dtype=float)
            value.setflags(write=False)
            object.__setattr__(self, name, value)


def look_at(name: str, position_m: Sequence[float], target_m: Sequence[float], *,
            image_size: tuple[int, int] = (640, 480), focal_px: float = 700.0,
            principal_px: Sequence[float] | None = None,
            dist: Sequence[float] = (0.0, 0.0, 0.0, 0.0, 0.0),
            up: Sequence[float] = (0.0, 0.0, 1.0)) -> Camera:
    """A zero-skew camera at ``position_m`` whose optical axis passes through ``target_m``.

    Image x runs along ``axis × up`` and image y along ``−up`` (projected), the OpenCV
    convention.

    Parameters
    ----------
    name
        Camera name.
    position_m, target_m
        Optical centre and a point on the optical axis, ``(3,)`` world metres.
    image_size
        ``(width, height)`` pixels.
    focal_px
        Focal length in pixels (``fx = fy``).
    principal_px
        Principal point ``(cx, cy)``; default the image centre ``((w − 1)/2, (h − 1)/2)``.
    dist
        ``(k1, k2, p1, p2, k3)``.
    up
        World direction that appears upwards in the image.
    """
    pos = np.asarray(position_m, dtype=float).reshape(3)
    axis = np.asarray(target_m, dtype=float).reshape(3) - pos
    if not np.isfinite(axis).all() or np.linalg.norm(axis) == 0:
        raise InvalidInput("position and target must be finite and distinct",
                           source=f"Camera {name!r}", field="target_m")
    z = axis / np.linalg.norm(axis)
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < 1e-9:
        raise InvalidInput("optical axis is parallel to `up`", source=f"Camera {name!r}",
                           field="up")
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    w, h = image_size
    c = ((w - 1) / 2, (h - 1) / 2) if principal_px is None else tuple(principal_px)
    f = number(focal_px, "focal_px", open_low=True)
    K = np.array([[f, 0.0, c[0]], [0.0, f, c[1]], [0.0, 0.0, 1.0]])
    return Camera(name, (w, h), K, np.asarray(dist, dtype=float), R, -R @ pos)


def stereo_rig(*, n_cameras: int = 2, baseline_m: float = 0.5, distance_m: float = 3.0,
               height_m: float = 0.7, centre_x_m: float = 2.0, arc_deg: float = 90.0,
               image_size: tuple[int, int] = (640, 480), focal_px: float = 700.0,
               dist: Sequence[float] = DEFAULT_DIST,
               rng: np.random.Generator | None = None) -> CameraRig:
    """The camera rig beside the walkway (seed 002 §4.1, Fig. 4.1).

    One camera stands at ``(centre_x_m, −distance_m, height_m)`` looking along +y.  Two
    cameras (the seed's pair) stand ``baseline_m`` apart along x with parallel optical
    axes along +y (§5.1.1: "axes of webcams are also parallel to each other").  More
    cameras are spread evenly over an arc of ``arc_deg`` of radius ``distance_m`` around
    the walkway point ``(centre_x_m, 0, height_m)``, all looking at it.  Names are
    ``cam0``, ``cam1`` … in order of increasing x.

    Parameters
    ----------
    n_cameras
        Number of cameras, ≥ 1.
    baseline_m
        Distance between the two cameras of a pair.
    distance_m
        Distance from the walkway centre line (y = 0) to the cameras.
    height_m
        Height of the optical centres above the floor.
    centre_x_m
        Position along the walkway that the rig is centred on.
    arc_deg
        Angle spanned by three or more cameras.
    image_size
        ``(width, height)`` pixels (the seed's webcams: 640 × 480).
    focal_px
        Nominal focal length in pixels (seed 002 Tables 5.1–5.2: 700–712 px).
    dist
        Nominal ``(k1, k2, p1, p2, k3)``.
    rng
        If given, each camera varies individually: focal lengths by 1 % (fx ≠ fy),
        principal point by 5 px, distortion by ``(0.01, 0.02, 5e-4, 5e-4, 0)``,
        position by 1 cm and orientation by 1° per axis (standard deviations).  The
        skew stays 0, as the seed's calibration found.

    Returns
    -------
    CameraRig
        The cameras, world → camera poses in the lab frame.
    """
    n = int(number(n_cameras, "n_cameras", low=1.0))
    if n != n_cameras:
        raise InvalidInput(f"expected a whole number ≥ 1, got {n_cameras!r}",
                           source="sim.cameras", field="n_cameras")
    baseline = number(baseline_m, "baseline_m")
    distance = number(distance_m, "distance_m", open_low=True)
    centre = np.array([number(centre_x_m, "centre_x_m", low=-np.inf), 0.0,
                       number(height_m, "height_m", low=-np.inf)])
    if n == 2:
        positions = centre + np.array([[-baseline / 2, -distance, 0], [baseline / 2, -distance, 0]])
        targets = positions + np.array([0.0, distance, 0.0])
    else:
        span = np.deg2rad(number(arc_deg, "arc_deg", high=360.0)) if n > 1 else 0.0
        az = -np.pi / 2 + np.linspace(-span / 2, span / 2, n)
        positions = centre + distance * np.stack([np.cos(az), np.sin(az), 0 * az], axis=1)
        targets = np.broadcast_to(centre, positions.shape)
    cams = []
    for i, (pos, tgt) in enumerate(zip(positions, targets, strict=True)):
        cam = look_at(f"cam{i}", pos, tgt, image_size=image_size, focal_px=focal_px, dist=dist)
        if rng is not None:
            g = check_rng(rng)
            K = cam.K.copy()
            K[[0, 1], [0, 1]] *= 1 + g.normal(0, _FOCAL_REL_SD, 2)
            K[:2, 2] += g.normal(0, _PRINCIPAL_SD_PX, 2)
            d = cam.dist + g.normal(0, 1, 5) * np.asarray(_DIST_SD)
            p = pos + g.normal(0, _POSITION_SD_M, 3)
            R = rodrigues_to_matrix(g.normal(0, _ROTATION_SD_RAD, 3)) @ cam.R
            cam = Camera(cam.name, cam.size, K, d, R, -R @ p)
        cams.append(cam)
    return CameraRig(tuple(cams))


# -- whole trials ----------------------------------------------------------------------
def smooth_at(motion: Motion, times_s: np.ndarray) -> np.ndarray:
    """The twin's positions ``(len(times_s), points, 3)`` at any times, by cubic splines.

    The walk is smooth, so a spline through its samples is the truth between them too;
    linear interpolation of a 100 Hz walk would put kinks of up to ~1 mm into the
    cameras' view that no reconstruction could follow.  Times outside the motion are NaN.
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(times_s, dtype=float)
    out = np.full((t.size,) + motion.positions.shape[1:], np.nan)
    src = motion.times_s
    inside = (t >= src[0] - 1e-9) & (t <= src[-1] + 1e-9)
    pos = motion.positions
    ok = np.isfinite(pos).all(axis=(1, 2))
    if inside.any() and ok.all() and len(src) >= 4:
        out[inside] = CubicSpline(src, pos, axis=0)(np.clip(t[inside], src[0], src[-1]))
    elif inside.any():
        out[inside] = resample_linear(pos, src, t[inside], axis=0)
    return out


def render_trial(trial: Trial, rig: CameraRig, *, rate_hz: float = 50.0,
                 start_offsets_s: Sequence[float] | None = None, max_offset_s: float = 0.5,
                 duration_s: float | None = None, noise_px: float = 0.3,
                 occlusion: bool = True, drop_rate: float = 0.0,
                 rng: np.random.Generator) -> TrialView:
    """Film a whole trial with unsynchronised cameras, each on its own clock.

    Camera ``c`` starts ``offsets_s[c]`` after the trial's first sample: its frame ``k``
    shows the scene at ``motion.t0_s + offsets_s[c] + k / rate_hz``.  The motion is
    evaluated at those times by cubic splines (:func:`smooth_at`; NaN outside the
    recording) and rendered by :func:`project_markers`.

    Parameters
    ----------
    trial
        The trial; ``trial.subject.height_m`` (if known) scales the body capsules.
    rig
        The cameras.
    rate_hz
        Camera frame rate (seed 002 §5.2: 20 ms, 50 Hz).
    start_offsets_s
        One start offset per camera; default uniform in ``±max_offset_s`` from ``rng``.
    max_offset_s
        Range of the random offsets.
    duration_s
        Length of every camera's recording; default the trial's duration.
    noise_px, occlusion, drop_rate
        As in :func:`project_markers`.
    rng
        Source of the offsets, the noise and the drops.

    Returns
    -------
    TrialView
        ``keypoints`` ``(cameras, frames, points, 2)``, ``t0_s = 0``, where frame ``k`` of
        every camera is ``k / rate_hz`` on that camera's own clock; the true frame times
        ``times_s`` ``(cameras, frames)``, the true ``offsets_s`` and the masks.
    """
    if not isinstance(trial, Trial):
        raise InvalidInput(f"expected Trial, got {type(trial).__name__}",
                           source="sim.cameras", field="trial")
    g = check_rng(rng)
    rate = number(rate_hz, "rate_hz", open_low=True)
    motion = trial.motion
    offsets = start_offsets(start_offsets_s, len(rig), number(max_offset_s, "max_offset_s"), g)
    duration = motion.duration_s if duration_s is None else number(duration_s, "duration_s")
    n = int(np.floor(duration * rate + 1e-9)) + 1
    times = motion.t0_s + camera_times(offsets, n, rate)
    height = 1.75
    if trial.subject is not None and np.isfinite(trial.subject.height_m):
        height = trial.subject.height_m
    views = []
    for cam, t in zip(rig, times, strict=True):
        pos = smooth_at(motion, t)
        views.append(project_markers(Motion(pos, motion.names, rate, motion.frame, float(t[0])),
                                     CameraRig((cam,)), noise_px=noise_px, occlusion=occlusion,
                                     drop_rate=drop_rate, rng=g, height_m=height))
    kp = Keypoints2D(np.concatenate([v.keypoints.xy for v in views]),
                     np.concatenate([v.keypoints.confidence for v in views]),
                     motion.names, rate, rig.names, 0.0)
    cat = [np.concatenate([getattr(v, f) for v in views])
           for f in ("truth_xy", "in_image", "occluded", "dropped")]
    return TrialView(kp, *cat, times_s=times, offsets_s=offsets)


# -- calibration and synchronisation objects -------------------------------------------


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
