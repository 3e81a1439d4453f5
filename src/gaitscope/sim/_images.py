"""What each virtual camera records: visibility, marker pixels and grey images.

The rendering half of :mod:`gaitscope.sim.cameras` (which re-exports the public names):
which points a camera sees (inside the image, not hidden by the body), their noisy
pixels, and images of bright markers on a dark suit drawn with anti-aliased NumPy /
OpenCV kernels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitscope.data import Camera, CameraRig, Keypoints2D, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim.body import capsules_at, hidden_by_body
from gaitscope.skeleton import MARKERS

__all__ = ["MarkerView", "in_image", "body_capsules", "hidden_by_body", "project_markers",
           "marker_names", "render_marker_images"]

_SHIFT = 4
"""Fractional bits of the sub-pixel coordinates handed to OpenCV's drawing calls."""

_MAX_COORD_PX = 1.0e6
"""Segment end points are clipped to ±this many pixels before drawing (int overflow)."""


def disc_coverage(n_frames: int, size: tuple[int, int], frame_index: np.ndarray,
                  centres_px: np.ndarray, radii_px: np.ndarray) -> np.ndarray:
    """Fraction of each pixel covered by anti-aliased discs.

    A pixel at distance ``d`` from a disc's centre is covered by
    ``clip(r + 0.5 − d, 0, 1)``: a one-pixel linear edge ramp, which keeps the
    intensity-weighted centroid within ~0.03 px of the centre for ``r ≥ 1.5 px``.
    Overlapping discs combine by their maximum.

    Parameters
    ----------
    n_frames
        Number of images.
    size
        Image ``(width, height)`` in pixels.
    frame_index
        Image each disc belongs to, shape ``(K,)`` ints.
    centres_px
        Disc centres ``(K, 2)`` in pixels (OpenCV convention: ``(0, 0)`` is the centre
        of the top-left pixel).
    radii_px
        Disc radii ``(K,)`` in pixels.

    Returns
    -------
    numpy.ndarray
        ``(n_frames, height, width)`` float32 coverage in ``[0, 1]``.
    """
    w, h = size
    out = np.zeros(n_frames * h * w, dtype=np.float32)
    centres = np.asarray(centres_px, dtype=float).reshape(-1, 2)
    radii = np.minimum(np.asarray(radii_px, dtype=float).reshape(-1), max(w, h))
    if centres.shape[0] == 0:
        return out.reshape(n_frames, h, w)
    half = int(math.ceil(radii.max() + 1.0))
    off = np.arange(-half, half + 1)
    cx, cy = centres[:, 0, None, None], centres[:, 1, None, None]
    ix = np.rint(cx).astype(np.int64) + off[None, None, :]          # (K, 1, S)
    iy = np.rint(cy).astype(np.int64) + off[None, :, None]          # (K, S, 1)
    cov = np.clip(radii[:, None, None] + 0.5 - np.hypot(ix - cx, iy - cy), 0.0, 1.0)
    ix, iy = np.broadcast_arrays(ix, iy)
    keep = (cov > 0) & (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    frames = np.broadcast_to(np.asarray(frame_index, dtype=np.int64)[:, None, None], cov.shape)
    flat = (frames[keep] * h + iy[keep]) * w + ix[keep]
    np.maximum.at(out, flat, cov[keep].astype(np.float32))
    return out.reshape(n_frames, h, w)


def silhouette(size: tuple[int, int], a_px: np.ndarray, b_px: np.ndarray,
               width_px: np.ndarray) -> np.ndarray:
    """Anti-aliased mask of thick round-capped segments (projected body capsules).

    Parameters
    ----------
    size
        Image ``(width, height)`` in pixels.
    a_px, b_px
        Segment end points ``(M, 2)`` in pixels; segments with a NaN end are skipped.
    width_px
        Segment widths ``(M,)`` in pixels.

    Returns
    -------
    numpy.ndarray
        ``(height, width)`` float32 mask in ``[0, 1]``.
    """
    import cv2

    w, h = size
    mask = np.zeros((h, w), dtype=np.uint8)
    a = np.asarray(a_px, dtype=float).reshape(-1, 2)
    b = np.asarray(b_px, dtype=float).reshape(-1, 2)
    widths = np.asarray(width_px, dtype=float).reshape(-1)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1) & np.isfinite(widths)
    scale = float(1 << _SHIFT)
    for pa, pb, wd in zip(a[ok], b[ok], widths[ok], strict=True):
        p1 = tuple(int(v) for v in np.rint(np.clip(pa, -_MAX_COORD_PX, _MAX_COORD_PX) * scale))
        p2 = tuple(int(v) for v in np.rint(np.clip(pb, -_MAX_COORD_PX, _MAX_COORD_PX) * scale))
        thickness = int(np.clip(round(wd), 1, 4 * max(w, h)))
        cv2.line(mask, p1, p2, 255, thickness, cv2.LINE_AA, _SHIFT)
    return mask.astype(np.float32) / 255.0


def compose(suit_mask: np.ndarray, marker_coverage: np.ndarray, *, background: float,
            suit: float, marker: float, noise_dn: float,
            rng: np.random.Generator) -> np.ndarray:
    """Grey-level images: background, suit silhouette, bright markers, sensor noise.

    Parameters
    ----------
    suit_mask
        ``(n, height, width)`` suit coverage in ``[0, 1]``.
    marker_coverage
        ``(n, height, width)`` marker coverage in ``[0, 1]``.
    background, suit, marker
        Grey levels (0–255) of the empty scene, the body suit and the markers.
    noise_dn
        Standard deviation of additive Gaussian sensor noise, grey levels.
    rng
        Source of the noise.

    Returns
    -------
    numpy.ndarray
        ``(n, height, width)`` uint8 images.
    """
    img = background + (suit - background) * suit_mask.astype(np.float64)
    img += (marker - img) * marker_coverage
    if noise_dn > 0:
        img += rng.normal(0.0, noise_dn, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


# -- validation shared with sim.cameras -------------------------------------------------
def check_rng(rng: object) -> np.random.Generator:
    """Return ``rng`` if it is a :class:`numpy.random.Generator`, else raise."""
    if not isinstance(rng, np.random.Generator):
        raise InvalidInput(f"expected a numpy.random.Generator, got {type(rng).__name__}",
                           source="sim.cameras", field="rng")
    return rng


def number(value: object, field: str, *, low: float = 0.0, high: float = math.inf,
           open_low: bool = False, open_high: bool = False) -> float:
    """Return ``value`` as a finite float in ``[low, high]`` (ends open on request)."""
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source="sim.cameras",
                           field=field) from None
    if not (math.isfinite(out) and (out > low if open_low else out >= low)
            and (out < high if open_high else out <= high)):
        lo = f"{'>' if open_low else '≥'} {low:g}"
        hi = f" and {'<' if open_high else '≤'} {high:g}" if high < math.inf else ""
        raise InvalidInput(f"must be finite and {lo}{hi}, got {out!r}", source="sim.cameras",
                           field=field)
    return out


def _frozen(value: np.ndarray) -> np.ndarray:
    arr = np.array(value)
    arr.setflags(write=False)
    return arr


# -- visibility ------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class MarkerView:
    """Points rendered into cameras, with the truth beside the rendering.

    Parameters
    ----------
    keypoints
        What the cameras report: ``xy`` ``(cameras, frames, points, 2)`` pixels with
        noise, NaN where not seen; confidence 1 where seen.
    truth_xy
        Exact projections ``(cameras, frames, points, 2)`` of every point, seen or not
        (NaN only for NaN points or points behind a camera).
    in_image
        ``(cameras, frames, points)``: in front of the camera and inside its image.
    occluded
        ``(cameras, frames, points)``: hidden by the body.
    dropped
        ``(cameras, frames)``: the camera lost this frame.
    """

    keypoints: Keypoints2D
    truth_xy: np.ndarray
    in_image: np.ndarray
    occluded: np.ndarray
    dropped: np.ndarray

    def __post_init__(self) -> None:
        for name in ("truth_xy", "in_image", "occluded", "dropped"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    @property
    def visible(self) -> np.ndarray:
        """``(cameras, frames, points)``: seen (in the image, not hidden, not dropped)."""
        return self.in_image & ~self.occluded & ~self.dropped[..., None]


def in_image(camera: Camera, points: np.ndarray) -> np.ndarray:
    """Whether each world point ``(..., 3)`` is in front of ``camera`` and inside its image.

    Pixel centres run from 0 to ``width − 1``, so the image spans ``[−0.5, width − 0.5)``.
    Points whose undistorted ray lies outside the image corners' are out even when the
    lens polynomial would fold them back inside.  Returns booleans ``(...)``.
    """
    pts = np.asarray(points, dtype=float)
    w, h = camera.size
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
    r2_max = float((camera.undistort_points(corners) ** 2).sum(axis=1).max())
    pc = camera.to_camera(pts)
    uv = camera.project(pts)
    with np.errstate(invalid="ignore", divide="ignore"):
        r2 = (pc[..., 0] ** 2 + pc[..., 1] ** 2) / pc[..., 2] ** 2
        return ((pc[..., 2] > 0) & (r2 <= r2_max * (1 + 1e-9))
                & (uv[..., 0] >= -0.5) & (uv[..., 0] < w - 0.5)
                & (uv[..., 1] >= -0.5) & (uv[..., 1] < h - 0.5))


def body_capsules(motion: Motion, height_m: float = 1.75,
                  frames: slice | np.ndarray = slice(None)
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Body capsules ``(a (F, M, 3), b (F, M, 3), radius (M,))`` of ``motion``'s frames.

    ``None`` when ``motion`` has none of the joints the capsules need (no occlusion).
    """
    try:
        return capsules_at(motion, frames, height_m=number(height_m, "height_m", open_low=True))
    except InvalidInput as exc:
        if exc.field == "names":
            return None
        raise


def project_markers(motion: Motion, rig: CameraRig, *, noise_px: float = 0.3,
                    occlusion: bool = True, drop_rate: float = 0.0,
                    rng: np.random.Generator, height_m: float = 1.75,
                    skin_m: float = 0.02) -> MarkerView:
    """Pixels of every point of ``motion`` in every camera, with noise, occlusion and drops.

    Truth is :meth:`Camera.project` of each point.  The rendering adds independent
    Gaussian noise of ``noise_px`` to each coordinate and is NaN where the point is
    outside the image (:func:`in_image`, judged on the truth), hidden by the body
    (:func:`hidden_by_body`; skipped if ``motion`` has none of the capsule joints), or
    its whole frame was dropped.

    Parameters
    ----------
    motion
        Points ``(frames, points, 3)`` in the lab frame, metres.
    rig
        The cameras.
    noise_px
        Standard deviation of the pixel noise, per coordinate.
    occlusion
        Hide points behind the body.
    drop_rate
        Probability that a camera loses a whole frame (all its points NaN), in [0, 1).
    rng
        Source of the noise (drawn first) and the drops.
    height_m
        Subject height; the capsule radii scale with it.
    skin_m
        Depth tolerance of the occlusion test.

    Returns
    -------
    MarkerView
        ``keypoints`` ``(cameras, frames, points, 2)`` on the motion's clock, the truth
        and the masks saying why a point is missing.
    """
    if not isinstance(motion, Motion):
        raise InvalidInput(f"expected Motion, got {type(motion).__name__}",
                           source="sim.cameras", field="motion")
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected CameraRig, got {type(rig).__name__}",
                           source="sim.cameras", field="rig")
    g = check_rng(rng)
    noise = number(noise_px, "noise_px")
    drop = number(drop_rate, "drop_rate", high=1.0, open_high=True)
    pos = motion.positions
    truth = rig.project(pos)                                                # (C, F, P, 2)
    inside = np.stack([in_image(cam, pos) for cam in rig])                  # (C, F, P)
    capsules = body_capsules(motion, height_m) if occlusion else None
    hidden = np.zeros(inside.shape, dtype=bool)
    if capsules is not None:
        skin = number(skin_m, "skin_m")
        hidden = np.stack([hidden_by_body(pos, cam.center, capsules, skin_m=skin)
                           for cam in rig])
    noisy = truth + g.normal(0.0, noise, truth.shape) if noise > 0 else truth
    dropped = g.random(truth.shape[:2]) < drop
    seen = inside & ~hidden & ~dropped[..., None]
    kp = Keypoints2D(np.where(seen[..., None], noisy, np.nan), np.where(seen, 1.0, np.nan),
                     motion.names, motion.rate_hz, rig.names, motion.t0_s)
    return MarkerView(kp, truth, inside, hidden, dropped)


# -- images ----------------------------------------------------------------------------
def marker_names(motion: Motion) -> tuple[str, ...]:
    """The points of ``motion`` that are skin markers (:data:`gaitscope.skeleton.MARKERS`).

    Joint centres are not drawn; falls back to every point when none is a known marker.
    """
    known = set(MARKERS)
    return tuple(n for n in motion.names if n in known) or motion.names


def render_marker_images(motion: Motion, camera: Camera, frames: Sequence[int] | np.ndarray,
                         *, names: Sequence[str] | None = None, marker_radius_m: float = 0.007,
                         occlusion: bool = True, height_m: float = 1.75,
                         background: float = 20.0, suit: float = 40.0, marker: float = 230.0,
                         noise_dn: float = 2.0,
                         rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Grey images of the markers as bright anti-aliased discs on a dark body suit.

    The body capsules are drawn as a silhouette at grey level ``suit`` (the black body
    suit of seed 002 §5, item 3) on ``background``; each visible marker is a disc of
    radius ``f · marker_radius_m / z`` pixels (``f`` the mean focal length, ``z`` the
    marker's depth) around its projected centre (:func:`disc_coverage`); Gaussian sensor
    noise is added.  Markers do not hide each other.

    Parameters
    ----------
    motion
        Points ``(frames, points, 3)``, metres.
    camera
        The camera.
    frames
        Indices of the motion frames to render, shape ``(n,)``.
    names
        Points drawn as markers; default :func:`marker_names`.
    marker_radius_m
        Marker radius (PiG markers: 7 mm).
    occlusion, height_m
        Hide markers behind the body, as in :func:`project_markers`.
    background, suit, marker
        Grey levels (0–255).
    noise_dn
        Sensor noise standard deviation, grey levels.
    rng
        Source of the sensor noise.

    Returns
    -------
    images
        ``(n, height, width)`` uint8.
    truth_xy
        ``(n, markers, 2)`` projected marker centres in pixels, NaN where not drawn
        (outside the image or hidden).
    """
    g = check_rng(rng)
    idx = np.asarray(frames, dtype=int).reshape(-1)
    if ((idx < 0) | (idx >= motion.n_frames)).any():
        raise InvalidInput(f"frame indices must lie in [0, {motion.n_frames})",
                           source="sim.cameras", field="frames")
    names = marker_names(motion) if names is None else tuple(names)
    pos = motion.positions[idx][:, [motion.index(n) for n in names]]        # (n, P, 3)
    centres = camera.project(pos)
    seen = in_image(camera, pos)
    f = float(camera.K[0, 0] + camera.K[1, 1]) / 2
    w, h = camera.size
    suit_mask = np.zeros((len(idx), h, w), dtype=np.float32)
    capsules = body_capsules(motion, height_m, idx) if occlusion else None
    if capsules is not None:
        seen &= ~hidden_by_body(pos, camera.center, capsules)
        a, b, r = capsules
        pa, pb = camera.project(a), camera.project(b)
        za, zb = camera.to_camera(a)[..., 2], camera.to_camera(b)[..., 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            width = np.where((za > 0) & (zb > 0), 4 * f * r / (za + zb), np.nan)
        for i in range(len(idx)):
            suit_mask[i] = silhouette(camera.size, pa[i], pb[i], width[i])
    fi, pi = np.nonzero(seen)
    radius_px = f * number(marker_radius_m, "marker_radius_m") / camera.to_camera(pos[fi, pi])[:, 2]
    cover = disc_coverage(len(idx), camera.size, fi, centres[fi, pi], radius_px)
    images = compose(suit_mask, cover, background=background, suit=suit, marker=marker,
                     noise_dn=number(noise_dn, "noise_dn"), rng=g)
    return images, np.where(seen[..., None], centres, np.nan)
