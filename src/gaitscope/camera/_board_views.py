"""Finding a calibration board in one image: its corners to sub-pixel accuracy, and how
sharp it is (for :class:`~gaitscope.camera.IntrinsicCalibration`).

Corners: a checkerboard is searched with ``cv2.findChessboardCorners`` (fast on sharp
images, and with ``CALIB_CB_FAST_CHECK`` quick to give up on an image without the
board: ~0.01 s where a full search takes ~3 s on a 360 × 640 image), then
``cv2.findChessboardCornersSB`` with ``CALIB_CB_ACCURACY`` (robust on soft, noisy and
JPEG images: it finds a 9 × 6 board blurred by σ = 3 px that plain SB misses, and the
strongly tilted soft boards that the fast check turns away),
on the image reduced to at most :data:`SEARCH_SIDE_PX` on its long side (an HD image's
search is ~30 × faster there, and a failed one does not take minutes); where the board
is too small for that, SB searches the full image.  Every board's corners are then
refined by ``cv2.cornerSubPix`` on the full image, with a window of 0.4 × the smallest
corner spacing (3 to 20 px half-width): on the twin's blurred HD photos a window that
large locates corners to ~0.03 px RMS, where a 5-px one leaves 0.06 px and, on a board
blurred by 4 px, up to 0.3 px.  ChArUco boards use ``cv2.aruco.CharucoDetector`` and its
own refinement (a larger window would take in the markers' edges).

Sharpness is measured as the width of the board's black-to-white edges in pixels, a
blur measure that does not depend on how large the board appears:
``cv2.estimateChessboardSharpness`` (10–90 % rise distance, the mean over the board's
horizontal and vertical edges) for a checkerboard; for a ChArUco board, whose white
squares hold markers, the contrast over the board (5th–95th percentile) divided by the
99th percentile of the gradient magnitude inside it (a Gaussian edge of SD σ gives
σ √(2π) ≈ 2.5 σ).  A view is judged against the camera's other views, not a fixed
threshold (:class:`~gaitscope.camera.IntrinsicCalibration`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.io.video import iter_frames

__all__ = ["BoardDetection", "NOT_FOUND", "board_detector", "select_diverse", "open_views",
           "gray_view", "SEARCH_SIDE_PX"]

SEARCH_SIDE_PX = 960
"""Longest image side the board is first searched at, pixels."""

_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-5)
_CLASSIC = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
_WINDOW_FRACTION = 0.4
_WINDOW_PX = (3, 20)


class BoardDetection(NamedTuple):
    """The board in one view."""

    corners_px: np.ndarray | None
    """Found corners ``(n, 2)``, pixels; None when no usable board was found."""
    object_m: np.ndarray | None
    """Their board coordinates ``(n, 3)``, metres."""
    edge_px: float
    """Width of the board's edges, pixels (larger is softer; NaN when unknown)."""


NOT_FOUND = BoardDetection(None, None, float("nan"))
"""A view without a usable board."""


def board_detector(pattern: tuple[int, int], objects: np.ndarray, *,
                   charuco: cv2.aruco.CharucoBoard | None = None, min_corners: int = 8
                   ) -> Callable[[np.ndarray], BoardDetection]:
    """A function finding the board in a grey ``uint8`` image ``(H, W)``.

    Parameters
    ----------
    pattern
        ``(columns, rows)`` of inner corners.
    objects
        Board coordinates of every corner ``(columns · rows, 3)``, metres, row-major
        (the ChArUco corner ids index them).
    charuco
        The ChArUco board; None for a checkerboard.
    min_corners
        Fewest ChArUco corners a view needs.
    """
    if charuco is not None:
        detector = cv2.aruco.CharucoDetector(charuco)

        def detect_charuco(gray: np.ndarray) -> BoardDetection:
            corners, ids, _, _ = detector.detectBoard(gray)
            if ids is None or len(ids) < min_corners:
                return NOT_FOUND
            obj = objects[ids.reshape(-1)]
            if np.linalg.matrix_rank(obj[:, :2] - obj[:, :2].mean(0), tol=1e-9) < 2:
                return NOT_FOUND                                 # collinear: no homography
            corners = corners.reshape(-1, 2).astype(float)        # refined by OpenCV
            return BoardDetection(corners, obj, _gradient_edge_px(gray, corners))
        return detect_charuco

    def detect(gray: np.ndarray) -> BoardDetection:
        corners = _find_checkerboard(gray, pattern)
        if corners is None:
            return NOT_FOUND
        corners = _refine(gray, corners)
        return BoardDetection(corners, objects, _checkerboard_edge_px(gray, pattern, corners))
    return detect


def _find_checkerboard(gray: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """Corners ``(n, 2)`` in full-image pixels (not yet refined), or None."""
    scale = min(1.0, SEARCH_SIDE_PX / max(gray.shape))
    small = gray if scale == 1.0 else cv2.resize(gray, None, fx=scale, fy=scale,
                                                 interpolation=cv2.INTER_AREA)
    ok, corners = cv2.findChessboardCorners(small, pattern, flags=_CLASSIC)
    if not ok:                        # ACCURACY: found on soft boards that SB misses
        ok, corners = cv2.findChessboardCornersSB(
            small, pattern, flags=cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY)
    if ok:
        # pixel centres: x_full + 1/2 = (x_small + 1/2) / scale
        return (corners.reshape(-1, 2).astype(float) + 0.5) / scale - 0.5
    if scale < 1.0:                                    # a board too small for the search
        ok, corners = cv2.findChessboardCornersSB(gray, pattern,
                                                  flags=cv2.CALIB_CB_NORMALIZE_IMAGE)
        if ok:
            return corners.reshape(-1, 2).astype(float)
    return None


def _spacing_px(corners: np.ndarray) -> float:
    """Smallest distance between two corners, pixels."""
    d = np.linalg.norm(corners[:, None] - corners[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def _refine(gray: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """``cv2.cornerSubPix`` with a window scaled to the corner spacing; ``(n, 2)``."""
    half = int(np.clip(round(_WINDOW_FRACTION * _spacing_px(corners)), *_WINDOW_PX))
    refined = cv2.cornerSubPix(gray, corners.astype(np.float32).reshape(-1, 1, 2),
                               (half, half), (-1, -1), _SUBPIX)
    return refined.reshape(-1, 2).astype(float)


def _checkerboard_edge_px(gray: np.ndarray, pattern: tuple[int, int],
                          corners: np.ndarray) -> float:
    c = corners.astype(np.float32).reshape(-1, 1, 2)
    try:
        widths = [cv2.estimateChessboardSharpness(gray, pattern, c, 0.8, vertical)[0][0]
                  for vertical in (False, True)]
    except cv2.error:
        return _gradient_edge_px(gray, corners)
    widths = [w for w in widths if np.isfinite(w) and w > 0]
    return float(np.mean(widths)) if widths else _gradient_edge_px(gray, corners)


def _gradient_edge_px(gray: np.ndarray, corners: np.ndarray) -> float:
    """Contrast / 99th-percentile gradient over the corners' convex hull, pixels."""
    hull = cv2.convexHull(corners.astype(np.float32)).astype(np.int32)
    x, y, w, h = cv2.boundingRect(hull)
    if min(w, h) < 5:
        return float("nan")
    roi = gray[y:y + h, x:x + w].astype(np.float32)
    mask = np.zeros((h, w), np.uint8)
    cv2.fillConvexPoly(mask, hull - [x, y], 1)
    inside = mask.astype(bool)
    gx = cv2.Sobel(roi, cv2.CV_32F, 1, 0, ksize=3) / 8
    gy = cv2.Sobel(roi, cv2.CV_32F, 0, 1, ksize=3) / 8
    grad = float(np.percentile(np.hypot(gx, gy)[inside], 99))
    lo, hi = np.percentile(roi[inside], [5, 95])
    return float((hi - lo) / grad) if grad > 0 else float("nan")


def select_diverse(detections: list[BoardDetection], good: list[int], n: int,
                   size: tuple[int, int]) -> np.ndarray:
    """Up to ``n`` of the views ``good`` that differ most (increasing indices ``(k,)``).

    Each view is described by :func:`_features`; the sharpest (narrowest edges) is taken
    first, then repeatedly the one farthest from all taken (greedy farthest-point
    sampling), stopping early when only duplicates are left.
    """
    if not good:
        return np.zeros(0, dtype=int)
    feats = np.array([_features(detections[i], size) for i in good])
    edge = np.array([detections[i].edge_px for i in good])
    chosen = [int(np.nanargmin(edge)) if np.isfinite(edge).any() else 0]
    gap = np.linalg.norm(feats - feats[chosen[0]], axis=1)
    while len(chosen) < min(n, len(good)):
        k = int(np.argmax(gap))
        if gap[k] <= 0:
            break                                                   # only duplicates left
        chosen.append(k)
        gap = np.minimum(gap, np.linalg.norm(feats - feats[k], axis=1))
    return np.sort(np.asarray(good)[chosen])


def _features(d: BoardDetection, size: tuple[int, int]) -> np.ndarray:
    """Board centre (fractions of width, height), √area / width and normal (x, y) ``(5,)``,
    the normal from a pose found with a rough camera guess ``f = width``."""
    w, h = size
    c = d.corners_px
    K = np.array([[w, 0, (w - 1) / 2], [0, w, (h - 1) / 2], [0, 0, 1.0]])
    ok, rvec, _ = cv2.solvePnP(d.object_m, c, K, None)
    normal = cv2.Rodrigues(rvec)[0][:2, 2] if ok else np.zeros(2)
    area = float(cv2.contourArea(cv2.convexHull(c.astype(np.float32))))
    return np.concatenate([c.mean(axis=0) / (w, h), [np.sqrt(area) / w], normal])


def open_views(source: object) -> tuple[str, Iterable[np.ndarray], bool]:
    """(label, frames, is_video) of a calibration source: images ``(n, H, W[, 3])``, a
    sequence of images, a folder of images or a video file."""
    if isinstance(source, str | os.PathLike):
        path = Path(source)
        return str(path), iter_frames(path, gray=True), not path.is_dir()
    if isinstance(source, np.ndarray):
        if source.ndim not in (3, 4):
            raise InvalidInput(f"expected (n, H, W) or (n, H, W, 3) images, got shape "
                               f"{source.shape}", source="images", field="images")
        return "images", list(source), False
    if isinstance(source, Sequence):
        return "images", source, False
    raise InvalidInput(f"expected images, a folder or a video file, got "
                       f"{type(source).__name__}", source="IntrinsicCalibration",
                       field="source")


def gray_view(image: object, label: str, i: int) -> np.ndarray:
    """View ``i`` of ``label`` as a grey ``uint8`` image ``(H, W)``."""
    a = np.asarray(image)
    if a.dtype != np.uint8 or a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] != 3) \
            or 0 in a.shape:
        raise InvalidInput(f"view {i}: expected a (H, W) or (H, W, 3) uint8 image, got "
                           f"{a.dtype} {a.shape}", source=label, field="images")
    return cv2.cvtColor(a, cv2.COLOR_BGR2GRAY) if a.ndim == 3 else a
