"""Intrinsic calibration of one camera from views of a checkerboard or ChArUco board.

Seed 002 §5.2.1 calibrates each webcam with Bouguet's toolbox from images of a planar
checkerboard at different orientations and reports ``fc``, ``cc`` and ``kc`` with ±
uncertainties.  :class:`IntrinsicCalibration` does the same with OpenCV: corners are
found (``cv2.findChessboardCorners`` + ``cv2.cornerSubPix``, falling back to
``cv2.findChessboardCornersSB``; ``cv2.aruco.CharucoDetector`` for ChArUco), views
without a board or blurred views are set aside, the camera is fitted with
``cv2.calibrateCameraExtended`` and views whose reprojection error stays above a
threshold after a first fit are dropped one by one (worst first) and the fit is
repeated.  Like Bouguet's toolbox the ± values are **three standard deviations**
(``3 σ``) of each parameter, from the fit's covariance, and ``k3`` is not estimated by
default (``kc(5) = 0``).

From a video, :meth:`IntrinsicCalibration.select_views` picks sharp views that differ
in where the board is in the image, how large it appears and how it is tilted (greedy
farthest-point sampling), so that a calibration does not rest on near-duplicate frames.
"""

from __future__ import annotations

import inspect
import os
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from gaitscope.data.camera import Camera
from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.io.video import iter_frames

__all__ = ["IntrinsicCalibration", "calibration_report", "PARAMETER_NAMES",
           "UNCERTAINTY_SIGMAS"]

#: Names of the intrinsic parameters, in the order of OpenCV's ``stdDeviationsIntrinsics``.
PARAMETER_NAMES = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")
#: The ± values are this many standard deviations (Bouguet's toolbox reports 3 σ).
UNCERTAINTY_SIGMAS = 3.0

_SOURCE = "IntrinsicCalibration"
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-5)
_FIT = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-12)
_CLASSIC = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
_NO_BOARD = "no board found"


class _Detection(NamedTuple):
    corners_px: np.ndarray | None
    """Found corners ``(n, 2)``, pixels; None when no usable board was found."""
    object_m: np.ndarray | None
    """Their board coordinates ``(n, 3)``, metres."""
    sharpness: float
    """Variance of the Laplacian over the board region (NaN when unknown)."""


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
        (the worst one first) and the camera refitted.
    min_views
        Fewest usable views a calibration accepts.
    min_corners
        Fewest ChArUco corners a view needs to be used.
    min_sharpness_ratio
        A view is blurry, and not used, when the variance of the Laplacian over its
        board region is below this fraction of the median over all views with a board.
    fix_k3
        Keep ``k3 = 0`` (Bouguet's default); otherwise it is estimated too.
    video_views
        Number of views :meth:`calibrate` selects from a video file.
    """

    def __init__(self, board: str = "checkerboard", inner_corners: tuple[int, int] = (9, 6),
                 square_m: float = 0.025, *, marker_m: float | None = None,
                 dictionary: str = "DICT_4X4_50", max_view_error_px: float = 1.0,
                 min_views: int = 6, min_corners: int = 8, min_sharpness_ratio: float = 0.4,
                 fix_k3: bool = True, video_views: int = 20) -> None:
        self.board = board
        self.inner_corners = inner_corners
        self.square_m = square_m
        self.marker_m = marker_m
        self.dictionary = dictionary
        self.max_view_error_px = max_view_error_px
        self.min_views = min_views
        self.min_corners = min_corners
        self.min_sharpness_ratio = min_sharpness_ratio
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
            found, blurry, or reprojection error above ``max_view_error_px``; video
            frames that :meth:`select_views` passes over are in neither),
            ``uncertainty_`` (parameter → ± 3 σ), ``corners_px_`` (per used view,
            ``(k, 2)``), ``board_R_ (n_used, 3, 3)`` and ``board_t_m_ (n_used, 3)``.

        Raises
        ------
        CalibrationError
            No board in any view (naming the source), or fewer than ``min_views``
            usable views (saying how many were found).
        InvalidInput
            Bad parameters, unreadable source or images of differing sizes.
        """
        self._check()
        label, frames, is_video = _open(source)
        detect = self._detector()
        detections, shape = [], None
        for i, image in enumerate(frames):
            gray = _gray(image, label, i)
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
        """Fit the camera to corners found elsewhere (no blur check).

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
                detections.append(_Detection(None, None, np.nan))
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
            detections.append(_Detection(c, obj, np.nan))
        return self._fit(detections, _size(size), name, "corners", None)

    def select_views(self, frames: Iterable[np.ndarray], *, n: int = 20) -> np.ndarray:
        """Indices of up to ``n`` sharp, diverse views among ``frames``.

        Frames with a board that are not blurry (see ``min_sharpness_ratio``) are
        described by the board's centre in the image (fractions of width and height),
        its apparent size (√area / width) and its tilt (the x, y components of its
        normal, from a pose found with a rough camera guess ``f = width``); the
        sharpest is taken first, then repeatedly the one farthest from all taken.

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
            gray = _gray(frame, "select_views", i)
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
        d = self._detector()(_gray(image, "find_board", 0))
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
        for field in ("square_m", "max_view_error_px", "min_sharpness_ratio"):
            v = getattr(self, field)
            if not isinstance(v, int | float) or not np.isfinite(v) or v < 0 \
                    or (v == 0 and field != "min_sharpness_ratio"):
                raise InvalidInput(f"expected a finite number > 0, got {v!r}", source=_SOURCE,
                                   field=field)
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

    def _detector(self) -> Callable[[np.ndarray], _Detection]:
        """A function finding this board in a grey image ``(H, W)``."""
        pattern = tuple(int(v) for v in self.inner_corners)
        objects = self._object_points()
        if self.board == "charuco":
            charuco = cv2.aruco.CharucoDetector(self._charuco_board())

            def detect(gray: np.ndarray) -> _Detection:
                corners, ids, _, _ = charuco.detectBoard(gray)
                if ids is None or len(ids) < self.min_corners:
                    return _Detection(None, None, np.nan)
                corners = corners.reshape(-1, 2).astype(float)
                obj = objects[ids.reshape(-1)]
                if np.linalg.matrix_rank(obj[:, :2] - obj[:, :2].mean(0), tol=1e-9) < 2:
                    return _Detection(None, None, np.nan)        # collinear: no homography
                return _Detection(corners, obj, _sharpness(gray, corners))
            return detect

        def detect(gray: np.ndarray) -> _Detection:
            ok, corners = cv2.findChessboardCorners(gray, pattern, flags=_CLASSIC)
            if ok:
                half = int(np.clip(round(0.35 * _min_spacing(corners, pattern)), 2, 5))
                corners = cv2.cornerSubPix(gray, corners.astype(np.float32), (half, half),
                                           (-1, -1), _SUBPIX)
            else:
                ok, corners = cv2.findChessboardCornersSB(
                    gray, pattern, flags=cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY)
            if not ok:
                return _Detection(None, None, np.nan)
            corners = corners.reshape(-1, 2).astype(float)
            return _Detection(corners, objects, _sharpness(gray, corners))
        return detect

    def _select(self, detections: list[_Detection], n: int, size: tuple[int, int]
                ) -> np.ndarray:
        good = self._sharp(detections)
        if not good:
            return np.zeros(0, dtype=int)
        feats = np.array([_features(detections[i], size) for i in good])
        sharp = np.array([detections[i].sharpness for i in good])
        chosen = [int(np.nanargmax(sharp)) if np.isfinite(sharp).any() else 0]
        gap = np.linalg.norm(feats - feats[chosen[0]], axis=1)
        while len(chosen) < min(n, len(good)):
            k = int(np.argmax(gap))
            if gap[k] <= 0:
                break                                               # only duplicates left
            chosen.append(k)
            gap = np.minimum(gap, np.linalg.norm(feats - feats[k], axis=1))
        return np.sort(np.asarray(good)[chosen])

    def _sharp(self, detections: list[_Detection]) -> list[int]:
        """Indices of views with a board that are not blurry."""
        found = [i for i, d in enumerate(detections) if d.corners_px is not None]
        s = np.array([detections[i].sharpness for i in found])
        if not np.isfinite(s).any():
            return found
        limit = self.min_sharpness_ratio * float(np.nanmedian(s))
        return [i for i, v in zip(found, s, strict=True) if not v < limit]

    # -- fitting -------------------------------------------------------------------
    def _fit(self, detections: list[_Detection], size: tuple[int, int], name: str,
             label: str, candidates: np.ndarray | None) -> IntrinsicCalibration:
        n = len(detections)
        rejected: dict[int, str] = {i: _NO_BOARD for i, d in enumerate(detections)
                                    if d.corners_px is None}
        if len(rejected) == n:
            cols, rows = self.inner_corners
            raise CalibrationError(f"{label}: no {self.board} board ({cols}×{rows} inner "
                                   f"corners) found in any of the {n} views")
        sharp = self._sharp(detections)
        keep = set(sharp)
        found = [d.sharpness for d in detections if d.corners_px is not None]
        for i, d in enumerate(detections):
            if d.corners_px is not None and i not in keep:
                rejected[i] = (f"blurry: sharpness {d.sharpness:.0f} < {self.min_sharpness_ratio}"
                               f" × median {np.nanmedian(found):.0f}")
        pool = sharp if candidates is None else [int(i) for i in candidates]
        while True:
            if len(pool) < self.min_views:
                why = ", ".join(f"{c} {r}" for r, c in
                                Counter(_reason_kind(r) for r in rejected.values()).items())
                raise CalibrationError(f"{label}: only {len(pool)} usable views of {n} found, "
                                       f"need at least {self.min_views}"
                                       + (f" (rejected: {why})" if why else ""))
            fit = self._calibrate([detections[i] for i in pool], size, label)
            errors = fit[-1]
            worst = int(np.argmax(errors))
            if errors[worst] <= self.max_view_error_px:
                break
            rejected[pool[worst]] = (f"reprojection error {errors[worst]:.2f} px > "
                                     f"{self.max_view_error_px} px after a fit of {len(pool)} "
                                     "views")
            pool.pop(worst)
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
        self.uncertainty_ = {k: float(UNCERTAINTY_SIGMAS * v)
                             for k, v in zip(PARAMETER_NAMES, sd, strict=True)}
        self.corners_px_ = [detections[i].corners_px for i in pool]
        self.board_R_ = np.stack([cv2.Rodrigues(r)[0] for r in rvecs])
        self.board_t_m_ = np.stack([np.asarray(t, float).reshape(3) for t in tvecs])
        return self

    def _calibrate(self, views: list[_Detection], size: tuple[int, int], label: str):
        flags = cv2.CALIB_FIX_K3 if self.fix_k3 else 0
        obj = [d.object_m.astype(np.float32) for d in views]
        img = [d.corners_px.astype(np.float32).reshape(-1, 1, 2) for d in views]
        try:
            rms, K, dist, rvecs, tvecs, sdi, _, pve = cv2.calibrateCameraExtended(
                obj, img, size, None, None, flags=flags, criteria=_FIT)
        except cv2.error as exc:
            raise CalibrationError(f"{label}: OpenCV calibration failed "
                                   f"({str(exc).strip()[:200]})") from None
        dist = np.asarray(dist, float).reshape(-1)[:5]
        sd = np.asarray(sdi, float).reshape(-1)[:9]
        if not (np.isfinite(K).all() and np.isfinite(dist).all() and np.isfinite(rms)):
            raise CalibrationError(f"{label}: the fit diverged (non-finite parameters)")
        return rms, K, dist, rvecs, tvecs, sd, np.asarray(pve, float).reshape(-1)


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


def _reason_kind(reason: str) -> str:
    if reason.startswith("reprojection"):
        return "reprojection error too high"
    return reason.split(":")[0]


def _open(source: object) -> tuple[str, Iterable[np.ndarray], bool]:
    """(label, frames, is_video) of a calibration source."""
    if isinstance(source, str | os.PathLike):
        path = Path(source)
        if path.is_dir():
            return str(path), iter_frames(path, gray=True), False
        return str(path), iter_frames(path, gray=True), True
    if isinstance(source, np.ndarray):
        if source.ndim not in (3, 4):
            raise InvalidInput(f"expected (n, H, W) or (n, H, W, 3) images, got shape "
                               f"{source.shape}", source="images", field="images")
        return "images", list(source), False
    if isinstance(source, Sequence):
        return "images", source, False
    raise InvalidInput(f"expected images, a folder or a video file, got "
                       f"{type(source).__name__}", source=_SOURCE, field="source")


def _gray(image: object, label: str, i: int) -> np.ndarray:
    a = np.asarray(image)
    if a.dtype != np.uint8 or a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] != 3) \
            or 0 in a.shape:
        raise InvalidInput(f"view {i}: expected a (H, W) or (H, W, 3) uint8 image, got "
                           f"{a.dtype} {a.shape}", source=label, field="images")
    return cv2.cvtColor(a, cv2.COLOR_BGR2GRAY) if a.ndim == 3 else a


def _features(d: _Detection, size: tuple[int, int]) -> np.ndarray:
    """Board centre (fractions of width, height), √area / width and normal (x, y) ``(5,)``."""
    w, h = size
    c = d.corners_px
    K = np.array([[w, 0, (w - 1) / 2], [0, w, (h - 1) / 2], [0, 0, 1.0]])
    ok, rvec, _ = cv2.solvePnP(d.object_m, c, K, None)
    normal = cv2.Rodrigues(rvec)[0][:2, 2] if ok else np.zeros(2)
    area = float(cv2.contourArea(cv2.convexHull(c.astype(np.float32))))
    return np.concatenate([c.mean(axis=0) / (w, h), [np.sqrt(area) / w], normal])


def _min_spacing(corners: np.ndarray, pattern: tuple[int, int]) -> float:
    g = corners.reshape(pattern[1], pattern[0], 2)
    dx = np.linalg.norm(np.diff(g, axis=1), axis=-1)
    dy = np.linalg.norm(np.diff(g, axis=0), axis=-1)
    return float(min(dx.min(), dy.min()))


def _sharpness(gray: np.ndarray, corners: np.ndarray) -> float:
    """Variance of the Laplacian over the corners' bounding box (the board region)."""
    h, w = gray.shape
    x0, y0 = np.clip(np.floor(corners.min(axis=0)).astype(int), 0, [w - 1, h - 1])
    x1, y1 = np.clip(np.ceil(corners.max(axis=0)).astype(int) + 1, 1, [w, h])
    roi = gray[y0:y1, x0:x1]
    if min(roi.shape) < 3:
        return float("nan")
    return float(cv2.Laplacian(roi, cv2.CV_64F).var())


def calibration_report(result: IntrinsicCalibration, *, grid: tuple[int, int] = (8, 6)
                       ) -> dict[str, object]:
    """A plain-data summary of a calibration, for the CLI or a JSON file.

    Parameters
    ----------
    result
        A fitted :class:`IntrinsicCalibration`.
    grid
        ``(columns, rows)`` of equal cells the image is divided into for coverage.

    Returns
    -------
    dict
        ``camera``, ``size`` ``[width, height]``, ``rms_px``, ``views_used``,
        ``per_view_error_px`` (view index → RMS px), ``rejected_views`` (index →
        reason), ``coverage`` (fraction of the grid's cells holding at least one
        used corner) with ``coverage_grid``, ``parameters`` (name → value) and
        ``uncertainty`` (name → ± value) with ``uncertainty_sigmas`` (3).

    Raises
    ------
    InvalidInput
        If ``result`` has not been fitted, or ``grid`` is not two whole numbers ≥ 1.
    """
    if not isinstance(result, IntrinsicCalibration) or not hasattr(result, "camera_"):
        raise InvalidInput("expected a fitted IntrinsicCalibration (call calibrate first)",
                           source="calibration_report", field="result")
    try:
        gc, gr = (int(v) for v in grid)
        ok = gc >= 1 and gr >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInput(f"expected two whole numbers ≥ 1, got {grid!r}",
                           source="calibration_report", field="grid")
    cam = result.camera_
    w, h = cam.size
    pts = np.concatenate(result.corners_px_)
    col = np.clip(((pts[:, 0] + 0.5) / w * gc).astype(int), 0, gc - 1)
    row = np.clip(((pts[:, 1] + 0.5) / h * gr).astype(int), 0, gr - 1)
    cells = np.zeros((gr, gc), dtype=bool)
    cells[row, col] = True
    k1, k2, p1, p2, k3 = (float(v) for v in cam.dist)
    values = (cam.K[0, 0], cam.K[1, 1], cam.K[0, 2], cam.K[1, 2], k1, k2, p1, p2, k3)
    return {
        "camera": cam.name,
        "size": [w, h],
        "rms_px": result.rms_px_,
        "views_used": int(result.used_views_.size),
        "per_view_error_px": {int(i): float(e) for i, e in
                              zip(result.used_views_, result.per_view_error_px_, strict=True)},
        "rejected_views": {int(i): r for i, r in result.rejected_views_.items()},
        "coverage": float(cells.mean()),
        "coverage_grid": [gc, gr],
        "parameters": {k: float(v) for k, v in zip(PARAMETER_NAMES, values, strict=True)},
        "uncertainty": dict(result.uncertainty_),
        "uncertainty_sigmas": UNCERTAINTY_SIGMAS,
    }
