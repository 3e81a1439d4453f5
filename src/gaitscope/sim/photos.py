"""Checkerboard photos like a real lab's: portrait HD cameras, a few photos each, some soft.

A real calibration set is not the clean, many-view set of :mod:`gaitscope.sim.targets`:
a person holds the board in front of each camera for a handful of photos (seven, say),
the camera stands on end (portrait, 1080 × 1920), some photos are soft (the board was
moving, or out of the focused depth), the board is sometimes small in the image (held
far away) or strongly tilted, and the files are JPEG.  :func:`calibration_photos` renders
such a set with its truth (the camera that took it, the true corner pixels and board
poses), and :func:`photo_lab` makes a whole rig of such cameras with synchronised board
views for the extrinsics; :func:`write_photo_lab` writes it as a calibration folder
(``intrinsic/<camera>/NN.jpg``, ``extrinsic/<camera>/NN.jpg``) beside the truth.

How a photo degrades (:class:`PhotoQuality`), in order: the board is rendered through
the camera's full lens model with anti-aliasing (:func:`gaitscope.sim._boards.render_board`,
no blur, no noise), then blurred by the optics (a Gaussian), a soft photo further by a
defocus disc (uniform disc of a few pixels' radius) or a motion streak (a uniform
segment of several pixels at a random angle); sensor noise is added and the image is
JPEG-compressed.  Both blur kernels are centred and point-symmetric, so they move no
corner: the truth stays exact.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from gaitscope import io
from gaitscope.data import Camera, CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_path
from gaitscope.sim._boards import (
    ViewSettings,
    checked_generator,
    checkerboard_target,
    render_board,
    subpixel_rays,
)
from gaitscope.sim._shared_boards import shared_board_views
from gaitscope.sim.cameras import stereo_rig
from gaitscope.sim.targets import sample_board_pose

__all__ = ["PhotoQuality", "Photo", "PhotoLab", "calibration_photos", "photo_lab",
           "write_photo_lab", "PORTRAIT_HD"]

_SOURCE = "sim.photos"
PORTRAIT_HD = (1080, 1920)
"""``(width, height)`` of an HD video camera standing on end."""

_ASPECT_SD = 0.001
"""SD of a camera's ``fy / fx − 1`` (an HD sensor's pixels are square)."""
_KERNEL_SAMPLES = 24
"""Samples per pixel along each axis when a blur kernel is built."""


@dataclass(frozen=True)
class PhotoQuality:
    """How the photos degrade.

    Parameters
    ----------
    optical_blur_px
        SD of the Gaussian blur of every photo (lens and sensor), pixels.
    defocus_px
        Range of the defocus disc's radius of a soft photo, pixels.
    motion_px
        Range of the motion streak's length of a soft photo, pixels.
    noise_sd
        SD of the sensor noise, grey levels.
    jpeg_quality
        Range of the JPEG quality (OpenCV's 0–100 scale).
    supersample
        Sub-pixels per pixel along each axis when rendering (anti-aliasing).
    """

    optical_blur_px: float = 0.7
    defocus_px: tuple[float, float] = (2.0, 4.0)
    motion_px: tuple[float, float] = (4.0, 9.0)
    noise_sd: float = 2.5
    jpeg_quality: tuple[int, int] = (80, 92)
    supersample: int = 2


class Photo(NamedTuple):
    """One photo with its truth: ``image, jpeg, corners_px, R, t, soft, blur_px, pose``."""

    image: np.ndarray
    """``(height, width)`` uint8: the JPEG file decoded."""
    jpeg: bytes
    """The JPEG file as the camera wrote it."""
    corners_px: np.ndarray
    """True corner pixels ``(n, 2)``, row-major (OpenCV's object-point order)."""
    R: np.ndarray
    """Board → camera rotation ``(3, 3)``."""
    t: np.ndarray
    """Board → camera translation ``(3,)``, metres."""
    soft: str
    """``""`` (sharp), ``"defocus"`` or ``"motion"``."""
    blur_px: float
    """The defocus disc's radius or the motion streak's length, pixels (0 when sharp)."""
    pose: str
    """``"normal"``, ``"small"`` (board far away) or ``"oblique"`` (strongly tilted)."""


@dataclass
class PhotoLab:
    """A rig of cameras with their calibration photos and the truth.

    Attributes
    ----------
    rig
        The true cameras (intrinsics, distortion, world → camera poses).
    photos
        Camera name → its intrinsic photos.
    extrinsic
        Synchronised board views: per view, per camera, a JPEG file or None.
    inner_corners, square_m
        The board.
    """

    rig: CameraRig
    photos: dict[str, list[Photo]]
    extrinsic: list[tuple[bytes | None, ...]] = field(default_factory=list)
    inner_corners: tuple[int, int] = (4, 7)
    square_m: float = 0.06


# -- degradations ------------------------------------------------------------------------
def _kernel(points: np.ndarray) -> np.ndarray:
    """A normalised blur kernel ``(k, k)`` from sample offsets ``(n, 2)`` (x, y) px, each
    sample spread bilinearly over its four pixels; point-symmetric samples give a
    point-symmetric kernel."""
    r = int(np.ceil(np.abs(points).max())) + 1
    k = np.zeros((2 * r + 1, 2 * r + 1))
    p = points + r
    i0 = np.floor(p).astype(int)
    f = p - i0
    for dx in (0, 1):
        for dy in (0, 1):
            w = (f[:, 0] if dx else 1 - f[:, 0]) * (f[:, 1] if dy else 1 - f[:, 1])
            np.add.at(k, (i0[:, 1] + dy, i0[:, 0] + dx), w)
    return (k / k.sum()).astype(np.float32)


def defocus_kernel(radius_px: float) -> np.ndarray:
    """A uniform disc of ``radius_px`` (defocus), ``(k, k)`` float32 summing to 1."""
    n = int(np.ceil(radius_px * _KERNEL_SAMPLES))
    g = (np.arange(-n, n + 1) + 0.0) / _KERNEL_SAMPLES
    x, y = np.meshgrid(g, g)
    inside = x ** 2 + y ** 2 <= radius_px ** 2
    return _kernel(np.stack([x[inside], y[inside]], axis=-1))


def motion_kernel(length_px: float, angle_rad: float) -> np.ndarray:
    """A uniform segment of ``length_px`` at ``angle_rad`` (motion), centred, ``(k, k)``."""
    s = np.linspace(-0.5, 0.5, max(2, int(np.ceil(length_px * _KERNEL_SAMPLES))))
    s = s * length_px
    return _kernel(np.stack([s * np.cos(angle_rad), s * np.sin(angle_rad)], axis=-1))


def _develop(clean: np.ndarray, kernel: np.ndarray | None, quality: PhotoQuality,
             rng: np.random.Generator) -> tuple[np.ndarray, bytes]:
    """Optics, softness, noise and JPEG of a clean render: ``(decoded image, file)``."""
    img = clean.astype(np.float32)
    if quality.optical_blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), quality.optical_blur_px)
    if kernel is not None:
        img = cv2.filter2D(img, -1, kernel, borderType=cv2.BORDER_REFLECT)
    img = img + quality.noise_sd * rng.standard_normal(img.shape).astype(np.float32)
    q = int(rng.integers(quality.jpeg_quality[0], quality.jpeg_quality[1] + 1))
    return _jpeg(np.clip(np.rint(img), 0, 255).astype(np.uint8), q)


def _jpeg(image: np.ndarray, quality: int) -> tuple[np.ndarray, bytes]:
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:                                                   # pragma: no cover
        raise InvalidInput("JPEG encoding failed", source=_SOURCE, field="image")
    data = buf.tobytes()
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE), data


# -- posing --------------------------------------------------------------------------------
_POSES = {
    "normal": ViewSettings(max_tilt_deg=40.0, fill=(0.4, 0.75)),
    "small": ViewSettings(max_tilt_deg=30.0, fill=(0.2, 0.28)),
    "oblique": ViewSettings(max_tilt_deg=62.0, fill=(0.45, 0.7)),
}
_OBLIQUE_MIN_DEG = 50.0


def _pose(camera: Camera, target, kind: str, rng: np.random.Generator
          ) -> tuple[np.ndarray, np.ndarray]:
    for _ in range(200):
        R, t = sample_board_pose(camera, target, rng=rng, settings=_POSES[kind])
        if kind != "oblique" or np.degrees(np.arccos(abs(R[2, 2]))) >= _OBLIQUE_MIN_DEG:
            return R, t
    raise InvalidInput(f"no {kind} board pose fits the image", source=_SOURCE,   # pragma: no cover
                       field="pose")


def _count(value: int, n: int, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 0 <= value <= n:
        raise InvalidInput(f"expected a whole number from 0 to {n}, got {value!r}",
                           source=_SOURCE, field=field)
    return int(value)


def calibration_photos(camera: Camera, *, inner_corners: tuple[int, int] = (4, 7),
                       square_m: float = 0.06, n_photos: int = 7, soft: int = 2,
                       small: int = 1, oblique: int = 1, quality: PhotoQuality | None = None,
                       rng: np.random.Generator) -> list[Photo]:
    """A real-like set of checkerboard photos taken with ``camera``, with their truth.

    Which photos are soft (half defocus, half motion, the first drawn at random), small
    and oblique is drawn at random; a photo may be both soft and small or oblique.

    Parameters
    ----------
    camera
        The camera (intrinsics, distortion, size; its pose is not used).
    inner_corners, square_m
        The board: ``(columns, rows)`` inner corners and the side of a square, metres.
    n_photos
        Number of photos.
    soft, small, oblique
        How many photos are soft, show a small board (a fifth to a quarter of the image
        width) or a strongly tilted one (50–62° from facing the camera).
    quality
        The degradations; default :class:`PhotoQuality`.
    rng
        Draws the poses, softness, lighting, noise and JPEG quality.

    Returns
    -------
    list of Photo
        ``n_photos`` photos in the order taken.
    """
    if not isinstance(camera, Camera):
        raise InvalidInput(f"expected a Camera, got {type(camera).__name__}", source=_SOURCE,
                           field="camera")
    rng = checked_generator(rng)
    quality = PhotoQuality() if quality is None else quality
    if not isinstance(quality, PhotoQuality):
        raise InvalidInput(f"expected PhotoQuality, got {type(quality).__name__}",
                           source=_SOURCE, field="quality")
    n = _count(n_photos, 10 ** 6, "n_photos")
    soft, small, oblique = (_count(v, n, f) for v, f in ((soft, "soft"), (small, "small"),
                                                          (oblique, "oblique")))
    if small + oblique > n:
        raise InvalidInput(f"{small} small and {oblique} oblique photos of {n}",
                           source=_SOURCE, field="oblique")
    target = checkerboard_target(inner_corners, square_m, px_per_square=128)
    rays = subpixel_rays(camera, int(quality.supersample))
    render = ViewSettings(blur_px=0.0, noise_sd=0.0, supersample=int(quality.supersample))
    kinds = np.array(["normal"] * n, dtype=object)
    order = rng.permutation(n)
    kinds[order[:small]] = "small"
    kinds[order[small:small + oblique]] = "oblique"
    softs = np.full(n, "", dtype=object)
    which = rng.permutation(n)[:soft]
    first = int(rng.integers(2))
    for k, i in enumerate(which):
        softs[i] = ("defocus", "motion")[(k + first) % 2]
    cam0 = camera.with_pose(np.eye(3), np.zeros(3))
    photos = []
    for i in range(n):
        R, t = _pose(camera, target, str(kinds[i]), rng)
        clean = render_board(rays, camera, target, R, t, rng, render)
        blur, kernel = 0.0, None
        if softs[i] == "defocus":
            blur = float(rng.uniform(*quality.defocus_px))
            kernel = defocus_kernel(blur)
        elif softs[i] == "motion":
            blur = float(rng.uniform(*quality.motion_px))
            kernel = motion_kernel(blur, float(rng.uniform(0, np.pi)))
        image, data = _develop(clean, kernel, quality, rng)
        photos.append(Photo(image, data, cam0.project(target.corners_m @ R.T + t), R, t,
                            str(softs[i]), blur, str(kinds[i])))
    return photos


def photo_lab(*, seed: int = 0, n_cameras: int = 4, image_size: tuple[int, int] = PORTRAIT_HD,
              focal_px: float = 1680.0, n_photos: int = 7, soft: tuple[int, ...] = (1, 2, 2, 3),
              small: int = 1, oblique: int = 1, extrinsic_views: int = 6,
              inner_corners: tuple[int, int] = (4, 7), square_m: float = 0.06,
              quality: PhotoQuality | None = None) -> PhotoLab:
    """A rig of portrait HD cameras, each with a real-like set of calibration photos.

    The cameras stand on a 60° arc 4 m from the walkway (:func:`~gaitscope.sim.cameras.
    stereo_rig`, each camera's focal length by 1 %, principal point by 5 px and
    distortion varied; ``fy = fx`` to 0.1 %, square pixels);
    each takes ``n_photos`` photos of the board (:func:`calibration_photos`), camera
    ``c`` with ``soft[c % len(soft)]`` soft ones; then the board is held up in front of
    the whole rig ``extrinsic_views`` times (:func:`~gaitscope.sim.targets.
    shared_board_views`), those photos sharp and JPEG-compressed too.

    Parameters
    ----------
    seed
        The random rig, poses and degradations.
    n_cameras, image_size, focal_px
        The rig: number of cameras, ``(width, height)`` and nominal focal length, px.
    n_photos, soft, small, oblique, quality
        Each camera's intrinsic photos (:func:`calibration_photos`).
    extrinsic_views
        Board placements seen by the whole rig.
    inner_corners, square_m
        The board.

    Returns
    -------
    PhotoLab
    """
    rng = np.random.default_rng(seed)
    quality = PhotoQuality() if quality is None else quality
    soft = tuple(soft) or (0,)
    rig = stereo_rig(n_cameras=n_cameras, distance_m=4.0, height_m=1.2, arc_deg=60.0,
                     image_size=image_size, focal_px=focal_px, rng=rng)
    cams = []
    for cam in rig:                                    # square pixels, to 0.1 %
        K = cam.K.copy()
        K[1, 1] = K[0, 0] * (1 + rng.normal(0.0, _ASPECT_SD))
        cams.append(Camera(cam.name, cam.size, K, cam.dist, cam.R, cam.t))
    rig = CameraRig(tuple(cams))
    photos = {cam.name: calibration_photos(cam, inner_corners=inner_corners,
                                           square_m=square_m, n_photos=n_photos,
                                           soft=soft[c % len(soft)], small=small,
                                           oblique=oblique, quality=quality, rng=rng)
              for c, cam in enumerate(rig)}
    shared = shared_board_views(rig, inner_corners=inner_corners, square_m=square_m,
                                n_views=extrinsic_views, distance_m=(2.2, 3.0), rng=rng,
                                settings=ViewSettings(blur_px=quality.optical_blur_px,
                                                      noise_sd=quality.noise_sd,
                                                      supersample=quality.supersample))
    extrinsic = [tuple(None if im is None else _jpeg(im, quality.jpeg_quality[1])[1]
                       for im in view.images) for view in shared]
    return PhotoLab(rig, photos, extrinsic, tuple(inner_corners), float(square_m))


def write_photo_lab(lab: PhotoLab, out: str | os.PathLike[str]) -> list[Path]:
    """Write a :class:`PhotoLab` as a calibration folder and its truth; returns the files.

    ``out/calibration/intrinsic/<camera>/NN.jpg`` and ``out/calibration/extrinsic/
    <camera>/NN.jpg`` (the layout ``gaitscope calibrate`` reads), the true rig as
    ``out/calibration_truth.toml`` and each photo's truth in ``out/photos_truth.npz``
    (per camera: ``<camera>_corners_px (photos, n, 2)``, ``_soft``, ``_blur_px``,
    ``_pose``).
    """
    root = Path(out)
    files: list[Path] = []
    truth: dict[str, np.ndarray] = {}
    for name, photos in lab.photos.items():
        folder = root / "calibration" / "intrinsic" / name
        folder.mkdir(parents=True, exist_ok=True)
        for k, p in enumerate(photos):
            (folder / f"{k + 1:02d}.jpg").write_bytes(p.jpeg)
        files.append(folder)
        truth[f"{name}_corners_px"] = np.stack([p.corners_px for p in photos])
        truth[f"{name}_soft"] = np.array([p.soft for p in photos])
        truth[f"{name}_blur_px"] = np.array([p.blur_px for p in photos])
        truth[f"{name}_pose"] = np.array([p.pose for p in photos])
    for c, cam in enumerate(lab.rig):
        folder = root / "calibration" / "extrinsic" / cam.name
        folder.mkdir(parents=True, exist_ok=True)
        for k, view in enumerate(lab.extrinsic):
            if view[c] is not None:
                (folder / f"{k + 1:02d}.jpg").write_bytes(view[c])
        if lab.extrinsic:
            files.append(folder)
    io.write(root / "calibration_truth.toml", lab.rig)
    with atomic_path(root / "photos_truth.npz") as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **truth)
    return [*files, root / "calibration_truth.toml", root / "photos_truth.npz"]
