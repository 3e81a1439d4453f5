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

from typing import NamedTuple

import cv2
import numpy as np

from gaitscope.data import Camera
from gaitscope.data.validate import rigid_pose
from gaitscope.errors import InvalidInput
from gaitscope.sim._boards import (
    BoardTarget,
    ViewSettings,
    charuco_target,
    checked_generator,
    checked_settings,
    checkerboard_target,
    render_board,
    subpixel_rays,
)
from gaitscope.sim._shared_boards import SharedBoardView, shared_board_views

__all__ = [
    "BoardTarget", "ViewSettings", "BoardView", "CharucoView", "checkerboard_target",
    "charuco_target", "sample_board_pose", "render_target", "checkerboard_views",
    "charuco_views", "SharedBoardView", "shared_board_views",
]

_SOURCE = "sim.targets"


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


def _at_origin(camera: Camera) -> Camera:
    return camera.with_pose(np.eye(3), np.zeros(3))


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
    settings = checked_settings(settings)
    R, t = _pose(R, t)
    return render_board(subpixel_rays(camera, settings.supersample), camera, target, R, t,
                   checked_generator(rng), settings)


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
    settings = checked_settings(settings)
    rng = checked_generator(rng)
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
    settings = checked_settings(settings)
    rng = checked_generator(rng)
    if not isinstance(n_views, int | np.integer) or n_views < 0:
        raise InvalidInput(f"must be a whole number ≥ 0, got {n_views!r}", source=_SOURCE,
                           field="n_views")
    rays = subpixel_rays(camera, settings.supersample)
    cam0 = _at_origin(camera)
    out = []
    for _ in range(int(n_views)):
        R, t = sample_board_pose(camera, target, rng=rng, settings=settings)
        image = render_board(rays, camera, target, R, t, rng, settings)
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
