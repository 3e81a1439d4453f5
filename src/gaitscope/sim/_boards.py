"""The twin's printed calibration boards and how a camera images them.

The board model shared by :mod:`gaitscope.sim.targets` (one camera) and
:mod:`gaitscope.sim._shared_boards` (a whole rig): the targets
(:func:`checkerboard_target`, :func:`charuco_target`), the imaging settings
(:class:`ViewSettings`) and the renderer (:func:`subpixel_rays`, :func:`render_board`),
described in :mod:`gaitscope.sim.targets`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput

__all__ = ["BoardTarget", "ViewSettings", "checkerboard_target", "charuco_target",
           "checked_settings", "checked_generator", "subpixel_rays", "render_board"]

_SOURCE = "sim.targets"
_BLACK, _WHITE = 0.06, 0.92
"""Reflectance of the printed black and white."""


@dataclass(frozen=True, eq=False)
class BoardTarget:
    """A planar target: its printed face as a texture, and its corners.

    Attributes
    ----------
    texture
        Reflectance of the face, ``(h, w)`` float32 in ``[0, 1]``; texture pixel
        ``(i, j)`` covers board ``x ∈ origin_m[0] + [j, j + 1] / px_per_m`` (and the
        same in y with ``i``).
    px_per_m
        Texture pixels per metre.
    origin_m
        Board coordinates ``(x, y)`` of the texture's top-left corner, metres.
    corners_m
        Corner positions ``(n, 3)`` in the board frame (``z = 0``), metres.
    ids
        Corner ids ``(n,)``: the row-major index for a checkerboard (OpenCV's
        object-point order), the ChArUco corner id for a ChArUco board.
    board
        The ``cv2.aruco.CharucoBoard`` for a ChArUco target (to build a detector),
        else ``None``.
    """

    texture: np.ndarray
    px_per_m: float
    origin_m: tuple[float, float]
    corners_m: np.ndarray
    ids: np.ndarray
    board: object | None = None

    @property
    def size_m(self) -> tuple[float, float]:
        """Printed face ``(width, height)``, metres."""
        h, w = self.texture.shape
        return w / self.px_per_m, h / self.px_per_m

    def outline_m(self, per_edge: int = 16) -> np.ndarray:
        """Points ``(4 · per_edge, 3)`` along the face's border, board frame, metres."""
        (x0, y0), (w, h) = self.origin_m, self.size_m
        s = np.linspace(0.0, 1.0, per_edge, endpoint=False)
        xs = np.concatenate([x0 + w * s, np.full_like(s, x0 + w), x0 + w * (1 - s),
                             np.full_like(s, x0)])
        ys = np.concatenate([np.full_like(s, y0), y0 + h * s, np.full_like(s, y0 + h),
                             y0 + h * (1 - s)])
        return np.stack([xs, ys, np.zeros_like(xs)], axis=-1)


@dataclass(frozen=True)
class ViewSettings:
    """How boards are posed and imaged by :func:`checkerboard_views` / :func:`charuco_views`.

    Parameters
    ----------
    max_tilt_deg
        Largest angle between the board's normal and the camera's optical axis.
    max_roll_deg
        Largest in-plane rotation of the board.
    fill
        Range of the fraction of the image width the untilted board face spans.
    margin_px
        The whole face stays this far inside the image.
    min_spacing_px
        No two corners are closer than this in the image (a foreshortened board whose
        corners crowd together is not a usable calibration view).
    blur_px
        SD of the Gaussian optical blur, pixels (0 = none).
    noise_sd
        SD of the additive sensor noise, grey levels (0 = none).
    gain
        Range of the illumination (white paper at ``gain = 1`` is grey level ~235).
    gradient
        Largest relative change of illumination across the image (a linear ramp).
    background
        Range of the background's reflectance.
    supersample
        Sub-pixels per pixel along each axis (anti-aliasing), ≥ 1.
    """

    max_tilt_deg: float = 45.0
    max_roll_deg: float = 30.0
    fill: tuple[float, float] = (0.4, 0.8)
    margin_px: float = 8.0
    min_spacing_px: float = 12.0
    blur_px: float = 1.0
    noise_sd: float = 2.0
    gain: tuple[float, float] = (0.6, 1.0)
    gradient: float = 0.3
    background: tuple[float, float] = (0.25, 0.6)
    supersample: int = 4


def checkerboard_target(inner_corners: tuple[int, int] = (9, 6), square_m: float = 0.025, *,
                        margin_squares: float = 1.0, px_per_square: int = 64) -> BoardTarget:
    """A checkerboard with ``inner_corners = (columns, rows)`` inner corners.

    The board has ``(columns + 1) × (rows + 1)`` squares, the top-left one black,
    inside a white margin of ``margin_squares`` squares.  The board frame's origin is
    the first inner corner and corner ``(i, j)`` (column, row) is at
    ``(i · square_m, j · square_m, 0)``, id ``j · columns + i``.
    """
    cols, rows = _pair(inner_corners, "inner_corners", 2)
    square_m = _positive(square_m, "square_m")
    pps = int(_positive(px_per_square, "px_per_square"))
    margin = int(round(_positive(margin_squares, "margin_squares", allow_zero=True) * pps))
    parity = (np.add.outer(np.arange(rows + 1), np.arange(cols + 1)) % 2).astype(np.float32)
    squares = np.kron(_BLACK + (_WHITE - _BLACK) * parity, np.ones((pps, pps), np.float32))
    texture = np.pad(squares, margin, constant_values=_WHITE)
    j, i = np.mgrid[0:rows, 0:cols]
    corners = np.stack([i.ravel() * square_m, j.ravel() * square_m, np.zeros(i.size)], axis=-1)
    px_per_m = pps / square_m
    origin = -square_m - margin / px_per_m
    return BoardTarget(texture, px_per_m, (origin, origin), corners, np.arange(i.size))


def charuco_target(squares: tuple[int, int] = (7, 5), square_m: float = 0.04,
                   marker_m: float = 0.03, *, dictionary: str = "DICT_4X4_50",
                   margin_squares: float = 0.5, px_per_square: int = 64) -> BoardTarget:
    """A ChArUco board of ``squares = (columns, rows)`` squares (``cv2.aruco``).

    The texture is OpenCV's own ``CharucoBoard.generateImage``; the board frame is
    OpenCV's (origin at the top-left outer corner of the squares), and the corners are
    ``getChessboardCorners()`` with ids ``0 … n − 1``.
    """
    cols, rows = _pair(squares, "squares", 3)
    square_m = _positive(square_m, "square_m")
    marker_m = _positive(marker_m, "marker_m")
    if marker_m >= square_m:
        raise InvalidInput(f"marker ({marker_m} m) must be smaller than the square "
                           f"({square_m} m)", source=_SOURCE, field="marker_m")
    pps = int(_positive(px_per_square, "px_per_square"))
    margin = int(round(_positive(margin_squares, "margin_squares", allow_zero=True) * pps))
    code = getattr(cv2.aruco, dictionary, None)
    if not dictionary.startswith("DICT_") or not isinstance(code, int):
        raise InvalidInput(f"unknown ArUco dictionary {dictionary!r}", source=_SOURCE,
                           field="dictionary")
    board = cv2.aruco.CharucoBoard((cols, rows), square_m, marker_m,
                                   cv2.aruco.getPredefinedDictionary(code))
    image = board.generateImage((cols * pps + 2 * margin, rows * pps + 2 * margin),
                                marginSize=margin, borderBits=1)
    texture = (_BLACK + (_WHITE - _BLACK) * (image.astype(np.float32) / 255.0))
    corners = np.asarray(board.getChessboardCorners(), dtype=float).reshape(-1, 3)
    px_per_m = pps / square_m
    origin = -margin / px_per_m
    return BoardTarget(texture.astype(np.float32), px_per_m, (origin, origin), corners,
                       np.arange(corners.shape[0]), board)


def _pair(value: object, field: str, minimum: int) -> tuple[int, int]:
    try:
        a, b = (int(v) for v in value)  # type: ignore[union-attr]
        ok = a >= minimum and b >= minimum and np.allclose(value, (a, b))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInput(f"expected two whole numbers ≥ {minimum}, got {value!r}",
                           source=_SOURCE, field=field)
    return a, b


def _positive(value: object, field: str, *, allow_zero: bool = False) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        out = float("nan")
    if not np.isfinite(out) or out < 0 or (out == 0 and not allow_zero):
        raise InvalidInput(f"must be a finite number {'≥' if allow_zero else '>'} 0, "
                           f"got {value!r}", source=_SOURCE, field=field)
    return out


def subpixel_rays(camera: Camera, supersample: int) -> np.ndarray:
    """Normalised rays ``(H·s, W·s, 2)`` of the sub-pixel centres of the image.

    Sub-pixel ``k`` of pixel ``i`` is at ``i − 1/2 + (k + 1/2) / s``.  The rays are
    undistorted exactly on the pixel grid (extended by one pixel) and interpolated
    bilinearly in between, which is accurate to ~1e-4 px for lens models that vary
    smoothly over a pixel.
    """
    w, h = camera.size
    s = supersample
    gu, gv = np.arange(-1.0, w + 1.0), np.arange(-1.0, h + 1.0)
    grid = camera.undistort_points(np.stack(np.meshgrid(gu, gv), axis=-1))  # (h+2, w+2, 2)
    grid = grid.astype(np.float32)
    if s == 1:
        return grid[1:-1, 1:-1]
    # cv2.resize puts destination pixel i at source (i + 1/2) / s − 1/2: exactly the
    # sub-pixel layout, shifted by the one-pixel pad
    fine = cv2.resize(grid, ((w + 2) * s, (h + 2) * s), interpolation=cv2.INTER_LINEAR)
    return fine[s:-s, s:-s]


def render_board(rays: np.ndarray, camera: Camera, target: BoardTarget, R: np.ndarray,
                 t: np.ndarray, rng: np.random.Generator, settings: ViewSettings) -> np.ndarray:
    """Image ``(height, width)`` uint8 of ``target`` at pose ``(R, t)`` (board → camera).

    ``rays`` are the camera's :func:`subpixel_rays` at ``settings.supersample``; the
    inputs are not checked (:func:`gaitscope.sim.targets.render_target` does).  Draws
    the background, lighting and noise from ``rng``.
    """
    s = settings.supersample
    w, h = camera.size
    # ray (x, y, 1) ~ [r1 r2 t] (X, Y, 1): invert the plane's homography (float32 is
    # ample: ~1e-4 px), and map the board point to texture pixels
    Hinv = np.linalg.inv(np.column_stack([R[:, 0], R[:, 1], t]))
    x, y = rays[..., 0], rays[..., 1]
    h2 = Hinv[2].astype(np.float32)
    c = h2[0] * x + h2[1] * y + h2[2]
    front = c > 0                                           # the plane is ahead of the camera
    c = np.where(front, c, np.float32(1.0))
    k, (x0, y0) = target.px_per_m, target.origin_m
    A = Hinv[:2] * k - np.array([[x0 * k + 0.5], [y0 * k + 0.5]]) * Hinv[2]
    maps = []
    for row in A.astype(np.float32):
        m = (row[0] * x + row[1] * y + row[2]) / c
        m[~front] = -1e6
        maps.append(m)
    lo, hi = settings.background
    background = float(rng.uniform(lo, hi))
    fine = cv2.remap(target.texture, maps[0], maps[1],
                     interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                     borderValue=background)
    img = cv2.resize(fine, (w, h), interpolation=cv2.INTER_AREA) if s > 1 else fine
    gain = float(rng.uniform(*settings.gain))
    gx, gy = rng.uniform(-1.0, 1.0, 2) * settings.gradient / 2
    ramp = 1 + gx * (np.arange(w) / max(w - 1, 1) - 0.5)[None, :] \
        + gy * (np.arange(h) / max(h - 1, 1) - 0.5)[:, None]
    img = 255.0 * gain * img * ramp
    if settings.blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), settings.blur_px)
    img = img + settings.noise_sd * rng.standard_normal(img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def checked_settings(settings: ViewSettings | None) -> ViewSettings:
    """``settings`` checked (``None``: the defaults); :class:`InvalidInput` naming the field."""
    settings = ViewSettings() if settings is None else settings
    if not isinstance(settings, ViewSettings):
        raise InvalidInput(f"expected ViewSettings, got {type(settings).__name__}",
                           source=_SOURCE, field="settings")
    if int(settings.supersample) != settings.supersample or settings.supersample < 1:
        raise InvalidInput(f"must be a whole number ≥ 1, got {settings.supersample!r}",
                           source=_SOURCE, field="supersample")
    for field in ("max_tilt_deg", "max_roll_deg", "margin_px", "min_spacing_px", "blur_px",
                  "noise_sd", "gradient"):
        _positive(getattr(settings, field), field, allow_zero=True)
    for field in ("fill", "gain", "background"):
        lo, hi = getattr(settings, field)
        if not (0 <= lo <= hi) or not np.isfinite(hi) or (field == "fill" and lo == 0):
            raise InvalidInput(f"expected a range 0 ≤ low ≤ high (fill: low > 0), got "
                               f"{(lo, hi)!r}", source=_SOURCE, field=field)
    return settings


def checked_generator(rng: object) -> np.random.Generator:
    """``rng`` if it is a :class:`numpy.random.Generator`, else :class:`InvalidInput`."""
    if not isinstance(rng, np.random.Generator):
        raise InvalidInput(f"expected a numpy.random.Generator, got {type(rng).__name__}",
                           source=_SOURCE, field="rng")
    return rng
