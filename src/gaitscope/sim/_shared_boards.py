"""A checkerboard waved in front of the whole rig: synchronised views for extrinsics.

Each view places one board in the lab (world frame) and renders it through every
camera of the rig at once, as a synchronised capture would; a camera that does not see
the whole board gets no image for that view (``None``), as a real board detection
would fail on a partial board.
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np

from gaitscope.data import CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.sim._boards import (
    ViewSettings,
    checked_generator,
    checked_settings,
    checkerboard_target,
    render_board,
    subpixel_rays,
)
from gaitscope.sim._lab_objects import rig_focus

__all__ = ["SharedBoardView", "shared_board_views"]

_SOURCE = "sim.targets"


class SharedBoardView(NamedTuple):
    """One synchronised board view: ``images, corners_px, R_w, t_w = view``."""

    images: tuple[np.ndarray | None, ...]
    """Per camera, ``(height, width)`` uint8 or None where the board is not wholly seen."""
    corners_px: np.ndarray
    """``(cameras, n, 2)`` true corner pixels (NaN for cameras without an image)."""
    R_w: np.ndarray
    """Board → world rotation ``(3, 3)``."""
    t_w: np.ndarray
    """Board → world translation ``(3,)``, metres."""


def _facing(direction: np.ndarray) -> np.ndarray:
    """Board → world rotation whose board normal (−z of the board) points along
    ``direction`` (towards the cameras), board x horizontal."""
    z = -direction / np.linalg.norm(direction)           # board +z points away from cameras
    x = np.cross([0.0, 0.0, 1.0], z)
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def shared_board_views(rig: CameraRig, *, inner_corners: tuple[int, int] = (9, 6),
                       square_m: float = 0.06, n_views: int = 12,
                       distance_m: tuple[float, float] = (1.6, 2.6),
                       max_tilt_deg: float = 35.0, rng: np.random.Generator,
                       settings: ViewSettings | None = None) -> list[SharedBoardView]:
    """Boards held in front of the rig, each rendered by every camera that sees it whole.

    The board's centre is drawn on the segment from the mean camera centre towards the
    rig's focus, ``distance_m`` from the cameras, shifted sideways by up to ±0.4 m and
    vertically by ±0.25 m; it faces the mean camera centre, tilted by up to
    ``max_tilt_deg`` about a random in-plane axis and rolled by up to ±20°.

    Parameters
    ----------
    rig
        The cameras (intrinsics, distortion, world → camera poses).
    inner_corners, square_m
        The checkerboard (OpenCV ``patternSize``) and its square side, metres.
    n_views
        Number of board placements.
    distance_m
        Range of the board's distance from the mean camera centre.
    max_tilt_deg
        Largest tilt of the board away from facing the cameras.
    rng
        Draws the poses, lighting and noise.
    settings
        Imaging (blur, noise, lighting); default :class:`ViewSettings`.

    Returns
    -------
    list of SharedBoardView
        One per placement; corners are row-major as
        ``checkerboard_target(inner_corners, square_m).corners_m``.
    """
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected a CameraRig, got {type(rig).__name__}", source=_SOURCE,
                           field="rig")
    settings = checked_settings(settings)
    rng = checked_generator(rng)
    if isinstance(n_views, bool) or not isinstance(n_views, int | np.integer) or n_views < 0:
        raise InvalidInput(f"must be a whole number ≥ 0, got {n_views!r}", source=_SOURCE,
                           field="n_views")
    target = checkerboard_target(inner_corners, square_m)
    centre_b = np.array([target.origin_m[0] + target.size_m[0] / 2,
                         target.origin_m[1] + target.size_m[1] / 2, 0.0])
    outline = target.outline_m()
    eye = np.mean([cam.center for cam in rig], axis=0)
    ahead = rig_focus(rig) - eye
    ahead /= np.linalg.norm(ahead)
    side = np.cross(ahead, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    rays = [subpixel_rays(cam, settings.supersample) for cam in rig]
    views = []
    for _ in range(int(n_views)):
        p = (eye + ahead * rng.uniform(*distance_m) + side * rng.uniform(-0.4, 0.4)
             + np.array([0.0, 0.0, rng.uniform(-0.25, 0.25)]))
        axis = np.array([*rng.normal(size=2), 0.0])
        axis /= np.linalg.norm(axis)
        tilt = cv2.Rodrigues(axis * np.deg2rad(rng.uniform(0, max_tilt_deg)))[0]
        roll = cv2.Rodrigues(np.array([0.0, 0.0, np.deg2rad(rng.uniform(-20, 20))]))[0]
        R_w = _facing(eye - p) @ tilt @ roll
        t_w = p - R_w @ centre_b
        images: list[np.ndarray | None] = []
        corners = np.full((len(rig), len(target.corners_m), 2), np.nan)
        for c, cam in enumerate(rig):
            R = cam.R @ R_w
            t = cam.R @ t_w + cam.t
            edge = cam.project(outline @ R_w.T + t_w)
            w, h = cam.size
            m = settings.margin_px
            seen = (np.isfinite(edge).all() and ((outline @ R.T + t)[:, 2] > 0).all()
                    and (edge >= m).all() and (edge[:, 0] <= w - 1 - m).all()
                    and (edge[:, 1] <= h - 1 - m).all())
            if not seen:
                images.append(None)
                continue
            images.append(render_board(rays[c], cam, target, R, t, rng, settings))
            corners[c] = cam.project(target.corners_m @ R_w.T + t_w)
        views.append(SharedBoardView(tuple(images), corners, R_w, t_w))
    return views
