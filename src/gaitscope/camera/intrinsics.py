"""Intrinsic calibration of one camera from views of a checkerboard or ChArUco board.

Seed 002 §5.2.1 calibrates each webcam with Bouguet's toolbox from images of a planar
checkerboard at different orientations and reports ``fc``, ``cc`` and ``kc`` with ±
uncertainties.  :class:`IntrinsicCalibration` does the same with OpenCV: corners are
found and refined to sub-pixel accuracy (:mod:`gaitscope.camera._board_views`), the
camera is fitted with ``cv2.calibrateCameraExtended``, and views whose reprojection
error stays above a threshold after a fit are dropped one by one (worst first) and the
fit is repeated.  Like Bouguet's toolbox the ± values are **three standard deviations**
(``3 σ``) of each parameter, from the fit's covariance, and ``k3`` is not estimated by
default (``kc(5) = 0``).

A camera whose board is found is never refused for having few or soft views; it is
calibrated with what there is, and the report says how weak the set is
(:func:`calibration_report`):

- *Soft views* are judged against the camera's own sharpest view, not a fixed
  threshold: a view is soft when its board's edges are more than ``soft_edge_ratio``
  times as wide (in pixels) as in the sharpest view.  Soft views are set aside only when
  ``min_views`` sharp ones remain; otherwise they are used (their corners are still
  located to a few hundredths of a pixel by ``cv2.cornerSubPix`` on the twin's photos
  blurred by 2–4 px, and a view that does not fit is dropped by its reprojection error).
- *Few views*: from three views on, the full model is fitted (``fx, fy, cx, cy, k1,
  k2, p1, p2``); with two, we assume the principal point at the image centre and no
  tangential distortion; with one, also square pixels (``fx = fy``) and ``k2 = 0``.
  These are assumptions of the weakest sets only: a portrait HD camera's principal
  point lies within a few pixels of the centre and modern lenses have ~no tangential
  distortion, while two planar views cannot separate the principal point from the
  focal length (Zhang's two constraints per view).  The ± values are then those of the
  reduced model, and the report names the parameters held fixed.

From a video, :meth:`IntrinsicCalibration.select_views` picks sharp views that differ
in where the board is in the image, how large it appears and how it is tilted (greedy
farthest-point sampling), so that a calibration does not rest on near-duplicate frames.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Iterable, Sequence

import cv2
import numpy as np

from gaitscope.camera._board_views import (
    NOT_FOUND,
    BoardDetection,
    board_detector,
    gray_view,
    open_views,
    select_diverse,
)
from gaitscope.camera._intrinsic_report import (
    PARAMETER_NAMES,
    UNCERTAINTY_SIGMAS,
    calibration_report,
)
from gaitscope.camera._lens_fit import fit_views, fixed_parameters
from gaitscope.data.camera import Camera
from gaitscope.errors import CalibrationError, InvalidInput

__all__ = ["IntrinsicCalibration", "calibration_report", "PARAMETER_NAMES",
           "UNCERTAINTY_SIGMAS", "fixed_parameters"]

_SOURCE = "IntrinsicCalibration"
_NO_BOARD = "no board found"


class IntrinsicCalibration:
    """Calibrate a camera's intrinsics and lens distortion from board views.

    Parameters
    ----------
    board
        ``"checkerboard"`` or ``"charuco"`` (OpenCV's default ChArUco layout).
    inner_corners
        ``(columns, rows)`` of inner corners (OpenCV's ``patternSize``); a ChArUco
        board of ``(columns + 1) × (rows + 1)`` squares has these.
    square_m
        Side of a square, metres.
    marker_m
        ChArUco marker side, metres; default ``0.75 · square_m``.
    dictionary
        ``cv2.aruco`` predefined dictionary of the ChArUco markers.
    max_view_error_px
        A view whose RMS reprojection error exceeds this after a fit is dropped
        (the worst one first) and the camera refitted; the corners of a camera's
        last view must fit within it.
    min_views
        Views a calibration should have: with fewer sharp ones, soft views are used
        too; with fewer in all, the camera is still calibrated, with a warning (and
        below three views with fewer lens parameters, see :func:`fixed_parameters`).
    min_corners
        Fewest ChArUco corners a view needs to be used.
    soft_edge_ratio
        A view is soft when its board's edges are more than this many times as wide
        as in the camera's sharpest view.
    fix_k3
        Keep ``k3 = 0`` (Bouguet's default); otherwise it is estimated too.
    video_views
        Number of views :meth:`calibrate` selects from a video file.
    """

    def __init__(self, board: str = "checkerboard", inner_corners: tuple[int, int] = (9, 6),
                 square_m: float = 0.025, *, marker_m: float | None = None,
                 dictionary: str = "DICT_4X4_50", max_view_error_px: float = 1.0,
                 min_views: int = 6, min_corners: int = 8, soft_edge_ratio: float = 1.5,
                 fix_k3: bool = True, video_views: int = 20) -> None:
        self.board = board
        self.inner_corners = inner_corners
        self.square_m = square_m
        self.marker_m = marker_m
        self.dictionary = dictionary
        self.max_view_error_px = max_view_error_px
        self.min_views = min_views
        self.min_corners = min_corners
        self.soft_edge_ratio = soft_edge_ratio
        self.fix_k3 = fix_k3
        self.video_views = video_views

    # -- public --------------------------------------------------------------------
    def clone(self) -> IntrinsicCalibration:
        """An unfitted calibration with the same parameters.

        Only the ``__init__`` parameters are carried over; fitted attributes (ending
        in ``_``) are not, so one configured object can seed a calibration per camera.
        """
        names = inspect.signature(type(self).__init__).parameters
        return type(self)(**{k: getattr(self, k) for k in names if k != "self"})

    def calibrate(self, source: str | os.PathLike[str] | Sequence[np.ndarray] | np.ndarray, *,
                  size: tuple[int, int] | None = None, name: str = "cam0"
                  ) -> IntrinsicCalibration:
        """Find the board in every view and fit the camera.

        Parameters
        ----------
        source
            Images ``(n, H, W)`` / ``(n, H, W, 3)`` (grey or BGR ``uint8``, or a list
            of such images), a folder of images (all are used), or a video file (the
            :attr:`video_views` best views are chosen by :meth:`select_views`).
        size
            Image ``(width, height)``; checked against the images when given.
        name
            Name of the resulting camera.

        Returns
        -------
        IntrinsicCalibration
            ``self``, with ``camera_`` (``R = I``, ``t = 0``), ``rms_px_``,
            ``per_view_error_px_ (n_used,)``, ``used_views_ (n_used,)`` (indices into
            the source's frames), ``rejected_views_`` (index → reason: no board
            found, soft and not needed, or reprojection error above
            ``max_view_error_px``; video frames that :meth:`select_views` passes over
            are in neither), ``views_found_`` (views with a board), ``edge_px_
            (n,)`` (width of each view's board edges, NaN without a board),
            ``soft_views_`` (the used views that are soft), ``fixed_`` (the
            parameters held fixed, :func:`fixed_parameters`), ``uncertainty_``
            (parameter → ± 3 σ; 0 when fixed, fy tied to fx sharing its ±),
            ``corners_px_`` (per used view,
            ``(k, 2)``), ``board_R_ (n_used, 3, 3)`` and ``board_t_m_ (n_used, 3)``.

        Raises
        ------
        CalibrationError
            No board in any view (naming the source), or no view whose corners fit
            within ``max_view_error_px``.
        InvalidInput
            Bad parameters, unreadable source or images of differing sizes.
        """
        self._check()
        label, frames, is_video = open_views(source)
        detect = self._detector()
        detections, shape = [], None
        for i, image in enumerate(frames):
            gray = gray_view(image, label, i)
            if shape is None:
                shape = gray.shape
            elif gray.shape != shape:
                raise InvalidInput(f"view {i} is {gray.shape[1]}×{gray.shape[0]}, the first "
                                   f"is {shape[1]}×{shape[0]}", source=label, field="images")
            detections.append(detect(gray))
        if shape is None:
            raise InvalidInput("no images to calibrate from", source=label, field="images")
        found = (shape[1], shape[0])
        if size is not None and _size(size) != found:
            raise InvalidInput(f"size {tuple(size)} does not match the images' {found}",
                               source=label, field="size")
        candidates = None
        if is_video:
            candidates = self._select(detections, self.video_views, found)
        return self._fit(detections, found, name, label, candidates)

    def calibrate_corners(self, corners_px: Sequence[np.ndarray | None], *,
                          size: tuple[int, int], ids: Sequence[np.ndarray | None] | None = None,
                          name: str = "cam0") -> IntrinsicCalibration:
        """Fit the camera to corners found elsewhere (no sharpness check).

        Parameters
        ----------
        corners_px
            Per view, corners ``(n, 2)`` in pixels, or None where no board was found.
            Checkerboard: all ``columns · rows`` corners, row-major.
        size
            Image ``(width, height)``, pixels.
        ids
            ChArUco only: the corner ids ``(n,)`` of each view.
        name
            Name of the resulting camera.

        Returns
        -------
        IntrinsicCalibration
            ``self``, with the results listed in :meth:`calibrate`.
        """
        self._check()
        objects = self._object_points()
        detections = []
        for i, c in enumerate(corners_px):
            if c is None:
                detections.append(NOT_FOUND)
                continue
            c = np.asarray(c, dtype=float).reshape(-1, 2)
            if self.board == "charuco":
                if ids is None or i >= len(ids) or ids[i] is None:
                    raise InvalidInput(f"view {i}: ChArUco corners need their ids",
                                       source=_SOURCE, field="ids")
                obj = objects[np.asarray(ids[i], dtype=int).reshape(-1)]
            else:
                obj = objects
            if obj.shape[0] != c.shape[0]:
                raise InvalidInput(f"view {i}: {c.shape[0]} corners for {obj.shape[0]} board "
                                   "points", source=_SOURCE, field="corners_px")
            detections.append(BoardDetection(c, obj, np.nan))
        return self._fit(detections, _size(size), name, "corners", None)

    def select_views(self, frames: Iterable[np.ndarray], *, n: int = 20) -> np.ndarray:
        """Indices of up to ``n`` sharp, diverse views among ``frames``.

        Frames with a board that are not soft (see ``soft_edge_ratio``; all frames with
        a board when fewer than ``min_views`` are sharp) are described by the board's
        centre in the image (fractions of width and height), its apparent size (√area
        / width) and its tilt (the x, y components of its normal, from a pose found
        with a rough camera guess ``f = width``); the sharpest is taken first, then
        repeatedly the one farthest from all taken.

        Parameters
        ----------
        frames
            Grey ``(H, W)`` or BGR ``(H, W, 3)`` ``uint8`` frames, read once, in order.
        n
            Most views to return.

        Returns
        -------
        numpy.ndarray
            ``(k,)`` increasing frame indices, ``k ≤ n``.
        """
        self._check()
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise InvalidInput(f"expected a whole number ≥ 1, got {n!r}", source=_SOURCE,
                               field="n")
        detect = self._detector()
        detections, size = [], (0, 0)
        for i, frame in enumerate(frames):
            gray = gray_view(frame, "select_views", i)
            size = (gray.shape[1], gray.shape[0])
            detections.append(detect(gray))
        return self._select(detections, int(n), size)

    def find_board(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The board in one image, or None where it is not found.

        Parameters
        ----------
        image
            Grey ``(H, W)`` or BGR ``(H, W, 3)`` ``uint8``.

        Returns
        -------
        tuple or None
            ``(corners_px (n, 2), board_points_m (n, 3))``: a checkerboard's
            ``columns · rows`` corners row-major, or the ChArUco corners found.
        """
        self._check()
        d = self._detector()(gray_view(image, "find_board", 0))
        return None if d.corners_px is None else (d.corners_px, d.object_m)

    # -- detection -----------------------------------------------------------------
    def _check(self) -> None:
        if self.board not in ("checkerboard", "charuco"):
            raise InvalidInput(f"expected 'checkerboard' or 'charuco', got {self.board!r}",
                               source=_SOURCE, field="board")
        try:
            cols, rows = (int(v) for v in self.inner_corners)
            ok = cols >= 2 and rows >= 2 and np.allclose(self.inner_corners, (cols, rows))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InvalidInput(f"expected two whole numbers ≥ 2, got {self.inner_corners!r}",
                               source=_SOURCE, field="inner_corners")
        for field in ("square_m", "max_view_error_px"):
            v = getattr(self, field)
            if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) \
                    or v <= 0:
                raise InvalidInput(f"expected a finite number > 0, got {v!r}", source=_SOURCE,
                                   field=field)
        v = self.soft_edge_ratio
        if isinstance(v, bool) or not isinstance(v, int | float) or not v >= 1:
            raise InvalidInput(f"expected a number ≥ 1, got {v!r}", source=_SOURCE,
                               field="soft_edge_ratio")
        for field, low in (("min_views", 3), ("min_corners", 4), ("video_views", 1)):
            v = getattr(self, field)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
                raise InvalidInput(f"expected a whole number ≥ {low}, got {v!r}",
                                   source=_SOURCE, field=field)
        if self.marker_m is not None and not 0 < self.marker_m < self.square_m:
            raise InvalidInput(f"expected 0 < marker_m < square_m, got {self.marker_m!r}",
                               source=_SOURCE, field="marker_m")

    def _charuco_board(self) -> cv2.aruco.CharucoBoard:
        code = getattr(cv2.aruco, str(self.dictionary), None)
        if not str(self.dictionary).startswith("DICT_") or not isinstance(code, int):
            raise InvalidInput(f"unknown ArUco dictionary {self.dictionary!r}", source=_SOURCE,
                               field="dictionary")
        cols, rows = (int(v) + 1 for v in self.inner_corners)
        marker = 0.75 * self.square_m if self.marker_m is None else self.marker_m
        return cv2.aruco.CharucoBoard((cols, rows), float(self.square_m), float(marker),
                                      cv2.aruco.getPredefinedDictionary(code))

    def _object_points(self) -> np.ndarray:
        if self.board == "charuco":
            return np.asarray(self._charuco_board().getChessboardCorners(),
                              dtype=float).reshape(-1, 3)
        cols, rows = (int(v) for v in self.inner_corners)
        j, i = np.mgrid[0:rows, 0:cols]
        return np.stack([i.ravel(), j.ravel(), np.zeros(i.size)], -1) * float(self.square_m)

    def _detector(self) -> Callable[[np.ndarray], BoardDetection]:
        """A function finding this board in a grey image ``(H, W)``."""
        pattern = tuple(int(v) for v in self.inner_corners)
        charuco = self._charuco_board() if self.board == "charuco" else None
        return board_detector(pattern, self._object_points(), charuco=charuco,
                              min_corners=self.min_corners)

    def _edge_ratio(self, detections: list[BoardDetection]) -> np.ndarray:
        """Each view's edge width over the sharpest view's ``(n,)`` (NaN where unknown)."""
        edge = np.array([d.edge_px if d.corners_px is not None else np.nan
                         for d in detections], dtype=float)
        if not np.isfinite(edge).any():
            return edge
        return edge / np.nanmin(edge)

    def _usable(self, detections: list[BoardDetection]) -> tuple[list[int], list[int]]:
        """(sharp, soft) indices of the views with a board; unknown sharpness is sharp."""
        ratio = self._edge_ratio(detections)
        found = [i for i, d in enumerate(detections) if d.corners_px is not None]
        soft = [i for i in found if ratio[i] > self.soft_edge_ratio]
        return [i for i in found if i not in soft], soft

    def _select(self, detections: list[BoardDetection], n: int, size: tuple[int, int]
                ) -> np.ndarray:
        sharp, soft = self._usable(detections)
        good = sharp if len(sharp) >= self.min_views else sorted(sharp + soft)
        return select_diverse(detections, good, n, size)

    # -- fitting -------------------------------------------------------------------
    def _fit(self, detections: list[BoardDetection], size: tuple[int, int], name: str,
             label: str, candidates: np.ndarray | None) -> IntrinsicCalibration:
        n = len(detections)
        rejected: dict[int, str] = {i: _NO_BOARD for i, d in enumerate(detections)
                                    if d.corners_px is None}
        if len(rejected) == n:
            cols, rows = self.inner_corners
            raise CalibrationError(f"{label}: no {self.board} board ({cols}×{rows} inner "
                                   f"corners) found in any of the {n} views")
        ratio = self._edge_ratio(detections)
        sharp, soft = self._usable(detections)
        pool = sorted(sharp + soft) if candidates is None else [int(i) for i in candidates]
        kept = [i for i in pool if i not in soft]
        reserve = [i for i in pool if i in soft] if len(kept) >= self.min_views else []
        if reserve:
            pool = kept
            for i in reserve:
                rejected[i] = (f"soft: edges {ratio[i]:.1f}× as wide as in the sharpest view; "
                               f"set aside, {len(kept)} sharp views suffice")
        while True:
            fixed = fixed_parameters(len(pool), fix_k3=self.fix_k3)
            fit = fit_views([detections[i] for i in pool], size, label, fixed)
            errors = fit[-1]
            worst = int(np.argmax(errors))
            if errors[worst] <= self.max_view_error_px:
                break
            if len(pool) == 1:
                raise CalibrationError(f"{label}: the board's corners fit the lens model to "
                                       f"{errors[worst]:.2f} px at best (RMS over a view), "
                                       f"more than {self.max_view_error_px} px")
            rejected[pool[worst]] = (f"reprojection error {errors[worst]:.2f} px > "
                                     f"{self.max_view_error_px} px after a fit of {len(pool)} "
                                     "views")
            pool.pop(worst)
            if reserve and len(pool) < self.min_views:          # the soft views are needed
                for i in reserve:
                    del rejected[i]
                pool, reserve = sorted(pool + reserve), []
        rms, K, dist, rvecs, tvecs, sd, errors = fit
        K = np.array([[K[0, 0], 0.0, K[0, 2]], [0.0, K[1, 1], K[1, 2]], [0.0, 0.0, 1.0]])
        try:
            self.camera_ = Camera(name, size, K, dist, np.eye(3), np.zeros(3))
        except InvalidInput as exc:
            raise CalibrationError(f"{label}: the fit diverged ({exc})") from None
        self.rms_px_ = float(rms)
        self.per_view_error_px_ = errors
        self.used_views_ = np.asarray(pool, dtype=int)
        self.rejected_views_ = dict(sorted(rejected.items()))
        self.views_found_ = n - sum(r == _NO_BOARD for r in rejected.values())
        self.edge_px_ = np.array([d.edge_px for d in detections], dtype=float)
        self.soft_views_ = np.array([i for i in pool if i in soft], dtype=int)
        self.edge_ratio_ = ratio
        self.fixed_ = fixed
        self.uncertainty_ = {k: 0.0 if k in fixed and k != "fy"
                             else float(UNCERTAINTY_SIGMAS * v)
                             for k, v in zip(PARAMETER_NAMES, sd, strict=True)}
        self.corners_px_ = [detections[i].corners_px for i in pool]
        self.board_R_ = np.stack([cv2.Rodrigues(r)[0] for r in rvecs])
        self.board_t_m_ = np.stack([np.asarray(t, float).reshape(3) for t in tvecs])
        return self


def _size(size: object) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)  # type: ignore[union-attr]
        ok = w > 0 and h > 0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInput(f"expected (width, height) in pixels > 0, got {size!r}",
                           source=_SOURCE, field="size")
    return w, h
