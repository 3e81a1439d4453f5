"""Objects of seed 002's lab other than the subject: the marked rod, the dropped ball,
and the cameras' unknown start offsets (see :mod:`gaitscope.sim.cameras`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitscope.data import CameraRig, Keypoints2D, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim._images import (
    check_rng,
    in_image,
    number,
    render_marker_images,
)

GRAVITY_M_S2 = 9.81

@dataclass(frozen=True, eq=False)
class RodView:
    """The marked rod photographed by every camera (:func:`rod_views`).

    Parameters
    ----------
    points_m
        True marker centres ``(markers, 3)``, lab frame, metres.
    spacing_m
        Marker positions along the rod ``(markers,)``, metres (the metric truth).
    truth_xy
        Exact projections ``(cameras, markers, 2)``, pixels.
    xy
        Noisy pixels ``(cameras, markers, 2)``, NaN outside the image.
    images
        One ``(height, width)`` uint8 image per camera, or ``None``.
    """

    points_m: np.ndarray
    spacing_m: np.ndarray
    truth_xy: np.ndarray
    xy: np.ndarray
    images: tuple[np.ndarray, ...] | None = None


@dataclass(frozen=True, eq=False)
class DropView:
    """The dropped object seen by every camera on its own clock (:func:`dropped_object`).

    Parameters
    ----------
    keypoints
        ``(cameras, frames, 1, 2)`` pixels of point ``"ball"`` (noisy, NaN outside the
        image), ``t0_s = 0``: frame ``k`` at local time ``k / rate_hz``.
    truth_xy
        Exact projections ``(cameras, frames, 2)``.
    position_m
        The ball's centre at each camera frame ``(cameras, frames, 3)``, metres.
    times_s
        ``(cameras, frames)``: true time of each frame on the scene clock.
    offsets_s
        ``(cameras,)``: the true start offsets (``times_s[:, 0]``).
    release_s, impact_s
        True release time and time of the first floor contact.
    """

    keypoints: Keypoints2D
    truth_xy: np.ndarray
    position_m: np.ndarray
    times_s: np.ndarray
    offsets_s: np.ndarray
    release_s: float
    impact_s: float

    def release_frame(self) -> np.ndarray:
        """Fractional frame index of the release in each camera, ``(cameras,)``."""
        return (self.release_s - self.offsets_s) * self.keypoints.rate_hz


def camera_offsets(n_cameras: int, *, max_offset_s: float = 0.5,
                   rng: np.random.Generator) -> np.ndarray:
    """Random camera start offsets, uniform in ``[−max_offset_s, max_offset_s]``, ``(n,)``.

    Unsynchronised webcams start recording at different moments (seed 002 §5.1.4).
    """
    return check_rng(rng).uniform(-number(max_offset_s, "max_offset_s"), max_offset_s,
                                  int(n_cameras))


def camera_times(offsets_s: Sequence[float] | np.ndarray, n_frames: int,
                 rate_hz: float) -> np.ndarray:
    """True frame times ``offsets_s[c] + k / rate_hz``, shape ``(cameras, n_frames)``."""
    rate = number(rate_hz, "rate_hz", open_low=True)
    return np.asarray(offsets_s, dtype=float).reshape(-1, 1) + np.arange(int(n_frames)) / rate


def rig_focus(rig: CameraRig) -> np.ndarray:
    """Where the rig looks: mean of the optical axes' crossings of the plane y = 0, ``(3,)``.

    Raises :class:`InvalidInput` if no camera looks across the walkway (axis ∥ the plane).
    """
    hits = []
    for cam in rig:
        c, axis = cam.center, cam.R[2]
        if abs(axis[1]) > 1e-6:
            hits.append(c - axis * c[1] / axis[1])
    if not hits:
        raise InvalidInput("no camera's optical axis crosses the walkway plane y = 0",
                           source="sim.cameras", field="rig")
    return np.mean(hits, axis=0)


def start_offsets(start_offsets_s: Sequence[float] | None, n_cameras: int,
                  max_offset_s: float, rng: np.random.Generator) -> np.ndarray:
    """Each camera's start offset ``(n_cameras,)``, seconds: ``start_offsets_s`` checked,
    or drawn by :func:`camera_offsets` (up to ``max_offset_s``) when it is ``None``."""
    if start_offsets_s is None:
        return camera_offsets(n_cameras, max_offset_s=max_offset_s, rng=rng)
    off = np.asarray(start_offsets_s, dtype=float).reshape(-1)
    if off.shape != (n_cameras,) or not np.isfinite(off).all():
        raise InvalidInput(f"expected {n_cameras} finite offsets, got {off.tolist()}",
                           source="sim.cameras", field="start_offsets_s")
    return off


# -- cameras ---------------------------------------------------------------------------
def rod_views(rig: CameraRig, *, marker_spacing_m: Sequence[float] = (0.0, 0.25, 0.5, 0.75, 1.0),
              pose: str | tuple[Sequence[float], Sequence[float]] = "lying",
              noise_px: float = 0.0, images: bool = False, marker_radius_m: float = 0.01,
              rng: np.random.Generator) -> RodView:
    """The marked iron rod of seed 002 §5.1.3, placed on the walking path and photographed.

    Parameters
    ----------
    rig
        The cameras; the rod is placed where their optical axes meet the walkway.
    marker_spacing_m
        Marker positions along the rod from its first marker, shape ``(markers,)``.
    pose
        ``"lying"``: on the floor (marker centres 2 cm up) along the walking direction,
        centred on the rig; ``"standing"``: upright (the seed's "reference height"),
        first marker 5 cm above the floor.  Both are displaced by ``rng`` (±5 cm in x and
        y, ±10° about the vertical, uniform).  Or an exact ``(origin_m (3,),
        direction (3,))``: the first marker's position and the rod's direction.
    noise_px
        Pixel noise standard deviation of ``xy``.
    images
        Also render one grey image per camera: the markers as bright discs on the dark
        background (:func:`render_marker_images`).
    marker_radius_m
        Radius of the rod's markers (for the images).
    rng
        Source of the placement, the noise and the image noise.

    Returns
    -------
    RodView
        ``points_m`` ``(markers, 3)``, ``truth_xy`` and noisy ``xy`` ``(cameras, markers,
        2)`` (``xy`` NaN outside the image) and optional images.
    """
    g = check_rng(rng)
    spacing = np.asarray(marker_spacing_m, dtype=float).reshape(-1)
    if spacing.size < 2 or not np.isfinite(spacing).all():
        raise InvalidInput("need at least two finite positions", source="sim.cameras",
                           field="marker_spacing_m")
    focus = rig_focus(rig)
    if isinstance(pose, str):
        if pose not in ("lying", "standing"):
            raise InvalidInput(f"expected 'lying', 'standing' or (origin, direction), got "
                               f"{pose!r}", source="sim.cameras", field="pose")
        shift = np.r_[g.uniform(-0.05, 0.05, 2), 0.0]
        yaw = g.uniform(*np.deg2rad((-10.0, 10.0)))
        span = spacing.max() - spacing.min()
        if pose == "lying":
            direction = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            origin = np.array([focus[0], 0.0, 0.02]) - direction * (spacing.min() + span / 2)
        else:
            direction = np.array([0.0, 0.0, 1.0])
            origin = np.array([focus[0], 0.0, 0.05 - spacing.min()])
        origin = origin + shift
    else:
        origin, direction = (np.asarray(v, dtype=float).reshape(3) for v in pose)
        if not np.isfinite(origin).all() or not np.linalg.norm(direction) > 0:
            raise InvalidInput("origin and direction must be finite, direction non-zero",
                               source="sim.cameras", field="pose")
        direction = direction / np.linalg.norm(direction)
    points = origin + spacing[:, None] * direction
    truth = rig.project(points)
    noise = number(noise_px, "noise_px")
    noisy = truth + g.normal(0.0, noise, truth.shape) if noise > 0 else truth
    inside = np.stack([in_image(cam, points) for cam in rig])
    pictures = None
    if images:
        rod = Motion(points[None], tuple(f"rod_{i}" for i in range(len(points))), 1.0)
        pictures = tuple(render_marker_images(rod, cam, [0], marker_radius_m=marker_radius_m,
                                              occlusion=False, rng=g)[0][0] for cam in rig)
    return RodView(points, spacing, truth, np.where(inside[..., None], noisy, np.nan), pictures)


def dropped_object(rig: CameraRig, *, release_s: float, duration_s: float,
                   rate_hz: float = 50.0, start_offsets_s: Sequence[float] | None = None,
                   max_offset_s: float = 0.5, hand_m: Sequence[float] | None = None,
                   ball_radius_m: float = 0.03, restitution: float = 0.3,
                   noise_px: float = 0.3, rng: np.random.Generator) -> DropView:
    """The object dropped from the hand to synchronise the cameras (seed 002 §5.1.4).

    A ball hangs still in the hand until ``release_s``, then falls freely,
    ``z = z0 − g τ² / 2`` with ``τ = t − release_s``, bounces on the floor with
    coefficient of restitution ``restitution`` and comes to rest.  Camera ``c``'s frame
    ``k`` is taken at ``t = offsets_s[c] + k / rate_hz``.

    Parameters
    ----------
    rig
        The cameras.
    release_s
        True release time on the scene clock, seconds.
    duration_s
        Length of every camera's recording.
    rate_hz
        Camera frame rate (seed 002: 50 Hz).
    start_offsets_s
        Camera start offsets; default uniform in ``±max_offset_s`` from ``rng``.
    max_offset_s
        Range of the random offsets.
    hand_m
        Ball centre while held, ``(3,)``; default 1.2 m above the walkway centre line
        where the cameras look.
    ball_radius_m
        The ball rests with its centre this high.
    restitution
        Ratio of rebound to impact speed, in [0, 1).
    noise_px
        Pixel noise standard deviation.
    rng
        Source of the offsets and the noise.

    Returns
    -------
    DropView
        ``keypoints`` ``(cameras, frames, 1, 2)`` (point ``"ball"``, NaN outside the
        image) on the cameras' own clocks, the truth pixels, 3D positions and frame
        times, the true offsets, release and first impact times.
    """
    g = check_rng(rng)
    rate = number(rate_hz, "rate_hz", open_low=True)
    release = number(release_s, "release_s", low=-np.inf)
    radius = number(ball_radius_m, "ball_radius_m")
    e = number(restitution, "restitution", high=1.0, open_high=True)
    offsets = start_offsets(start_offsets_s, len(rig), number(max_offset_s, "max_offset_s"), g)
    n = int(np.floor(number(duration_s, "duration_s") * rate + 1e-9)) + 1
    hand = (np.array([rig_focus(rig)[0], 0.0, 1.2]) if hand_m is None
            else np.asarray(hand_m, dtype=float).reshape(3))
    if not np.isfinite(hand).all() or hand[2] <= radius:
        raise InvalidInput(f"must be finite and higher than the ball radius, got "
                           f"{hand.tolist()}", source="sim.cameras", field="hand_m")
    times = camera_times(offsets, n, rate)
    z, fall_s = _ball_height(times - release, hand[2] - radius, e)
    pos = np.stack(np.broadcast_arrays(hand[0], hand[1], radius + z), axis=-1)  # (C, n, 3)
    truth = np.stack([cam.project(p) for cam, p in zip(rig, pos, strict=True)])
    inside = np.stack([in_image(cam, p) for cam, p in zip(rig, pos, strict=True)])
    noise = number(noise_px, "noise_px")
    noisy = truth + g.normal(0.0, noise, truth.shape) if noise > 0 else truth
    xy = np.where(inside[..., None], noisy, np.nan)[:, :, None, :]
    kp = Keypoints2D(xy, np.where(inside, 1.0, np.nan)[:, :, None], ("ball",), rate,
                     rig.names, 0.0)
    return DropView(kp, truth, pos, times, offsets, release, release + fall_s)


def _ball_height(tau_s: np.ndarray, drop_m: float, restitution: float,
                 rest_speed_m_s: float = 0.05) -> tuple[np.ndarray, float]:
    """Height above the resting height of a ball released at ``τ = 0`` from ``drop_m``.

    Returns the heights (shape of ``tau_s``) and the fall time to the first impact.
    """
    tau = np.asarray(tau_s, dtype=float)
    fall = np.sqrt(2 * drop_m / GRAVITY_M_S2)
    z = np.where(tau <= 0, drop_m, drop_m - GRAVITY_M_S2 * np.clip(tau, 0, fall) ** 2 / 2)
    speed, start = restitution * GRAVITY_M_S2 * fall, fall
    while speed > rest_speed_m_s:
        flight = 2 * speed / GRAVITY_M_S2
        s = tau - start
        hop = (s > 0) & (s < flight)
        z = np.where(hop, speed * s - GRAVITY_M_S2 * s ** 2 / 2, z)
        start += flight
        speed *= restitution
    z = np.where(tau >= start, 0.0, z)
    return z, float(fall)
