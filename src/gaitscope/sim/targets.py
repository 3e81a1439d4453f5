"""Calibration targets seen by the twin's cameras: checkerboards and ChArUco boards.

A target is a printed planar face (a texture) with known corner positions on it.
:func:`render_target` images it through a camera's full model (seed 002 §4.3: pinhole
with skew and Brown–Conrady distortion) by inverse mapping: every sub-pixel of the
output is undistorted to its viewing ray (:meth:`Camera.undistort_points`), the ray is
intersected with the board plane through the inverse of the plane's homography, and
the texture is sampled there (``cv2.remap``).  The sub-pixels are box-averaged into
pixels (anti-aliasing), then lighting, optical blur and sensor noise are applied.

:func:`checkerboard_views` and :func:`charuco_views` place a board at random valid
poses (fully in view, tilted at most ``max_tilt_deg``) and return each image with its
true corner pixels and the true board pose, as the checkerboard calibration of seed
002 §5.2 (Bouguet's toolbox) would see it.

Board frame: the board lies in its plane ``z = 0``, x to the right and y down the
printed face, so the camera sees the face when the board's z axis points away from it.
A pose ``(R, t)`` maps board to camera coordinates, ``X_cam = R X_board + t`` (what
``cv2.calibrateCamera`` estimates as ``rvecs, tvecs``); the camera's own pose is not
used.  To see one board pose in several cameras of a rig, compose each camera's
``(R_c, t_c)`` with the board's world pose: ``R = R_c R_w``, ``t = R_c t_w + t_c``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np

from gaitscope.data import Camera
from gaitscope.data.validate import rigid_pose
from gaitscope.errors import InvalidInput

__all__ = [
    "BoardTarget", "ViewSettings", "BoardView", "CharucoView", "checkerboard_target",
    "charuco_target", "sample_board_pose", "render_target", "checkerboard_views",
    "charuco_views", "SharedBoardView", "shared_board_views",
]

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


class BoardView(NamedTuple):
    """One rendered checkerboard view: ``image, corners_px, R, t = view``."""

    image: np.ndarray
    """``(height, width)`` uint8."""
    corners_px: np.ndarray
    """True corner pixels ``(n, 2)``, in :attr:`BoardTarget.ids` order."""
    R: np.ndarray
    """Board → camera rotation ``(3, 3)``."""
    t: np.ndarray
    """Board → camera translation ``(3,)``, metres."""


class CharucoView(NamedTuple):
    """One rendered ChArUco view: ``image, corners_px, ids, R, t = view``."""

    image: np.ndarray
    corners_px: np.ndarray
    ids: np.ndarray
    """ChArUco corner ids ``(n,)`` of ``corners_px``."""
    R: np.ndarray
    t: np.ndarray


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


def _at_origin(camera: Camera) -> Camera:
    return camera.with_pose(np.eye(3), np.zeros(3))


def _rays(camera: Camera, supersample: int) -> np.ndarray:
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


def _render(rays: np.ndarray, camera: Camera, target: BoardTarget, R: np.ndarray,
            t: np.ndarray, rng: np.random.Generator, settings: ViewSettings) -> np.ndarray:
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


def render_target(camera: Camera, target: BoardTarget, R: np.ndarray, t: np.ndarray, *,
                  rng: np.random.Generator, settings: ViewSettings | None = None) -> np.ndarray:
    """Image ``(height, width)`` uint8 of ``target`` at pose ``(R, t)`` (board → camera).

    Parameters
    ----------
    camera
        Intrinsics, distortion and image size (its pose is not used).
    target
        From :func:`checkerboard_target` or :func:`charuco_target`.
    R, t
        Board → camera rotation ``(3, 3)`` and translation ``(3,)``, metres.
    rng
        Draws the lighting, background and noise.
    settings
        Imaging (blur, noise, lighting, background, supersampling); default
        :class:`ViewSettings`.
    """
    if not isinstance(camera, Camera):
        raise InvalidInput(f"expected a Camera, got {type(camera).__name__}", source=_SOURCE,
                           field="camera")
    settings = _settings(settings)
    R, t = _pose(R, t)
    return _render(_rays(camera, settings.supersample), camera, target, R, t,
                   _generator(rng), settings)


def _settings(settings: ViewSettings | None) -> ViewSettings:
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


def _generator(rng: object) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise InvalidInput(f"expected a numpy.random.Generator, got {type(rng).__name__}",
                           source=_SOURCE, field="rng")
    return rng


def _pose(R: object, t: object) -> tuple[np.ndarray, np.ndarray]:
    return rigid_pose(R, t, _SOURCE)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    return cv2.Rodrigues(np.asarray(axis, float).reshape(3, 1) * angle)[0]


def sample_board_pose(camera: Camera, target: BoardTarget, *, rng: np.random.Generator,
                      settings: ViewSettings | None = None, max_tries: int = 500
                      ) -> tuple[np.ndarray, np.ndarray]:
    """A random pose ``(R (3, 3), t (3,))``, board → camera, that shows the whole face.

    The board's normal makes an angle of at most ``settings.max_tilt_deg`` with the
    optical axis (uniform over that cone), it is rolled by up to
    ``settings.max_roll_deg`` in its plane, its untilted width spans a uniform
    fraction ``settings.fill`` of the image width, and its centre is seen through a
    uniformly drawn pixel.  Poses are redrawn until the face's outline projects at
    least ``settings.margin_px`` inside the image and within the image's own field of
    view (so strong distortion cannot fold it back in), and no two corners are closer
    than ``settings.min_spacing_px``.

    Raises
    ------
    InvalidInput
        If no valid pose is found in ``max_tries`` draws (board too large for the view).
    """
    settings = _settings(settings)
    rng = _generator(rng)
    cam0 = _at_origin(camera)
    w, h = camera.size
    fx = camera.K[0, 0]
    corners = camera.undistort_points(np.array([[-0.5, -0.5], [w - 0.5, -0.5],
                                                [-0.5, h - 0.5], [w - 0.5, h - 0.5]]))
    r2_max = float((corners ** 2).sum(axis=1).max())
    outline = target.outline_m()
    centre = np.array([target.origin_m[0] + target.size_m[0] / 2,
                       target.origin_m[1] + target.size_m[1] / 2, 0.0])
    m = settings.margin_px
    cos_max = np.cos(np.deg2rad(settings.max_tilt_deg))
    for _ in range(max_tries):
        phi = rng.uniform(0, 2 * np.pi)
        tilt = np.arccos(rng.uniform(cos_max, 1.0))
        roll = np.deg2rad(rng.uniform(-1.0, 1.0) * settings.max_roll_deg)
        R = _rotation([np.cos(phi), np.sin(phi), 0.0], tilt) @ _rotation([0, 0, 1.0], roll)
        z = fx * target.size_m[0] / (rng.uniform(*settings.fill) * w)
        uv = rng.uniform([-0.5, -0.5], [w - 0.5, h - 0.5])
        ray = camera.undistort_points(uv)
        t = z * np.array([ray[0], ray[1], 1.0]) - R @ centre
        pc = outline @ R.T + t
        if (pc[:, 2] <= 0).any():
            continue
        if ((pc[:, :2] / pc[:, 2:]) ** 2).sum(axis=1).max() > r2_max:
            continue
        px = cam0.project(outline @ R.T + t)
        if not ((px >= m - 0.5).all() and (px[:, 0] <= w - 0.5 - m).all()
                and (px[:, 1] <= h - 0.5 - m).all()):
            continue
        c = cam0.project(target.corners_m @ R.T + t)
        gap = np.linalg.norm(c[:, None] - c[None], axis=-1)
        np.fill_diagonal(gap, np.inf)
        if gap.min() >= settings.min_spacing_px:
            return R, t
    raise InvalidInput(f"no pose in {max_tries} draws shows the whole board "
                       f"({target.size_m[0]:.3f} × {target.size_m[1]:.3f} m) in view",
                       source=_SOURCE, field="target")


def _views(camera: Camera, target: BoardTarget, n_views: int, rng: np.random.Generator,
           settings: ViewSettings | None) -> list[tuple[np.ndarray, np.ndarray, np.ndarray,
                                                          np.ndarray]]:
    if not isinstance(camera, Camera):
        raise InvalidInput(f"expected a Camera, got {type(camera).__name__}", source=_SOURCE,
                           field="camera")
    settings = _settings(settings)
    rng = _generator(rng)
    if not isinstance(n_views, int | np.integer) or n_views < 0:
        raise InvalidInput(f"must be a whole number ≥ 0, got {n_views!r}", source=_SOURCE,
                           field="n_views")
    rays = _rays(camera, settings.supersample)
    cam0 = _at_origin(camera)
    out = []
    for _ in range(int(n_views)):
        R, t = sample_board_pose(camera, target, rng=rng, settings=settings)
        image = _render(rays, camera, target, R, t, rng, settings)
        out.append((image, cam0.project(target.corners_m @ R.T + t), R, t))
    return out


def checkerboard_views(camera: Camera, *, inner_corners: tuple[int, int] = (9, 6),
                       square_m: float = 0.025, n_views: int = 15, rng: np.random.Generator,
                       settings: ViewSettings | None = None) -> list[BoardView]:
    """Random views of a checkerboard through ``camera``, with their truth.

    Parameters
    ----------
    camera
        The camera (intrinsics, distortion, size; its pose is not used).
    inner_corners
        ``(columns, rows)`` of inner corners (OpenCV's ``patternSize``).
    square_m
        Side of a square, metres.
    n_views
        Number of views.
    rng
        Draws the poses, lighting and noise.
    settings
        Posing and imaging; default :class:`ViewSettings`.

    Returns
    -------
    list of BoardView
        ``(image (H, W) uint8, corners_px (n, 2), R (3, 3), t (3,))`` with ``n =
        columns · rows`` corners in row-major order (those of
        ``checkerboard_target(inner_corners, square_m).corners_m``) and the board →
        camera pose.
    """
    target = checkerboard_target(inner_corners, square_m)
    return [BoardView(*v) for v in _views(camera, target, n_views, rng, settings)]


def charuco_views(camera: Camera, *, squares: tuple[int, int] = (7, 5),
                  square_m: float = 0.04, marker_m: float = 0.03,
                  dictionary: str = "DICT_4X4_50", n_views: int = 15,
                  rng: np.random.Generator, settings: ViewSettings | None = None
                  ) -> list[CharucoView]:
    """Random views of a ChArUco board through ``camera``, with their truth.

    Parameters
    ----------
    camera
        The camera (intrinsics, distortion, size; its pose is not used).
    squares
        ``(columns, rows)`` of squares.
    square_m, marker_m
        Side of a square and of an ArUco marker, metres.
    dictionary
        ``cv2.aruco`` predefined dictionary name.
    n_views, rng, settings
        As in :func:`checkerboard_views`.

    Returns
    -------
    list of CharucoView
        ``(image (H, W) uint8, corners_px (n, 2), ids (n,), R (3, 3), t (3,))`` for all
        ``(columns − 1) · (rows − 1)`` ChArUco corners; the board's object points are
        ``charuco_target(...).corners_m`` (= ``board.getChessboardCorners()``).
    """
    target = charuco_target(squares, square_m, marker_m, dictionary=dictionary)
    return [CharucoView(img, px, target.ids.copy(), R, t)
            for img, px, R, t in _views(camera, target, n_views, rng, settings)]


# synchronised views of one board by a whole rig (needs the helpers above)
from gaitscope.sim._shared_boards import SharedBoardView, shared_board_views  # noqa: E402
