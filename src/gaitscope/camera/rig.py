"""A camera rig calibrated from a folder of board and rod images (seed 002 §5.1).

The folder holds, per camera (cameras are named by their sub-folders, sorted)::

    intrinsic/<camera>/*.png   board views for the lens (or intrinsic/<camera>.mp4)
    extrinsic/<camera>/*.png   synchronised views of one board seen by several cameras:
                               files of the same name are the same moment
    rod/<camera>.png           optional: the marked rod lying on the walkway

Steps: intrinsics per camera (:class:`~gaitscope.camera.IntrinsicCalibration`: view
selection, rejection, Bouguet-style ± uncertainty); the cameras' poses from the shared
views (:class:`~gaitscope.camera.ExtrinsicCalibration`, bundle-adjusted, metric from the
board's squares); then, with rod images, the world frame of seed 002 §5.1.3 (origin at
the rod's first marker, x along the rod, z up from the floor), and the rod's own scale
as a check on the board's (or, with ``scale="rod"``, applied).

The rod's markers are bright blobs (:class:`~gaitscope.detect.BlobDetector`), ordered
along the rod's image line.  Which end is the first marker cannot be told from
equally spaced markers: we take the end at the left of the first camera's image
(smallest x), and order the other cameras' markers the way that triangulates
consistently (the smaller reprojection error).  A rod on the floor fixes the floor's
line but not its tilt about the rod: "up" is taken as the cameras' mean image-up
direction (cameras standing upright on tripods).  Both are assumptions, stated in the
report.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope.camera.extrinsics import ExtrinsicCalibration
from gaitscope.camera.intrinsics import IntrinsicCalibration, calibration_report
from gaitscope.camera.scale import RodScale, scale_rig, transform_rig, world_from_rod
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import Camera, CameraRig, Keypoints2D
from gaitscope.detect import BlobDetector
from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.io.video import IMAGE_SUFFIXES, read_image

__all__ = ["RigCalibration", "calibrate_folder", "rig_report"]

_SOURCE = "camera.rig"
_VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")


@dataclass
class RigCalibration:
    """A calibrated rig and everything needed to judge it.

    Attributes
    ----------
    rig
        The cameras in metres, in the world frame (the rod's, else camera 0's).
    intrinsics
        Camera name → fitted :class:`~gaitscope.camera.IntrinsicCalibration`.
    extrinsics
        The fitted :class:`~gaitscope.camera.ExtrinsicCalibration` (None for one camera).
    shared_views
        ``(cameras, cameras)`` number of extrinsic views each pair of cameras shares.
    rod
        With rod images: ``points_m`` (markers, 3) in the world frame, ``pixels``
        (cameras, markers, 2), ``reprojection_px``, ``scale_ratio`` (rod scale / board
        scale), ``residual_rms_m``, ``scale_applied``.
    warnings
        Plain-language notes: each camera's (few or soft views, views that did not fit,
        poor coverage, an uncertain focal length: :func:`~gaitscope.camera.
        calibration_report`), then high extrinsic errors and scale disagreement.
    """

    rig: CameraRig
    intrinsics: dict[str, IntrinsicCalibration]
    extrinsics: ExtrinsicCalibration | None
    shared_views: np.ndarray
    rod: dict[str, object] | None = None
    warnings: list[str] = field(default_factory=list)


def _cameras_in(folder: Path) -> list[tuple[str, Path]]:
    """(name, source) per camera of an ``intrinsic`` folder, sorted by name."""
    if not folder.is_dir():
        raise InvalidInput("no intrinsic/ folder (one sub-folder or video per camera)",
                           source=folder.parent, field="intrinsic")
    found = {}
    for p in sorted(folder.iterdir()):
        if p.is_dir():
            found[p.name] = p
        elif p.is_file() and p.suffix.lower() in _VIDEO_SUFFIXES:
            found.setdefault(p.stem, p)
    if not found:
        raise InvalidInput("holds no camera sub-folder or video", source=folder,
                           field="intrinsic")
    return sorted(found.items())


def _extrinsic_corners(folder: Path, names: list[str], finder, columns: int
                       ) -> tuple[list, list[str]]:
    """Corners ``[camera][view]`` of the shared views, matched by file stem."""
    files: dict[str, dict[str, Path]] = {}
    for name in names:
        sub = folder / name
        if not sub.is_dir():
            raise InvalidInput(f"no extrinsic views for camera {name!r}", source=folder,
                               field=name)
        files[name] = {p.stem: p for p in sub.iterdir()
                       if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES}
    stems = sorted(set().union(*(f.keys() for f in files.values())))
    if not stems:
        raise InvalidInput("holds no images", source=folder, field="extrinsic")
    corners: list[list[np.ndarray | None]] = [[] for _ in names]
    for c, name in enumerate(names):
        for stem in stems:
            path = files[name].get(stem)
            found = finder(read_image(path)) if path is not None else None
            corners[c].append(None if found is None else _canonical(found[0], columns))
    return corners, stems


def _canonical(corners: np.ndarray, columns: int) -> np.ndarray:
    """Corners in the one order every camera agrees on.

    A checkerboard of unequal sides looks the same turned by 180°, and OpenCV reports
    its corners from either end; for shared views the order must match across cameras.
    We take the order whose first row runs to the right of the image (upright cameras
    looking at one face of the board all see it so) and reverse the array otherwise.
    """
    if corners[columns - 1, 0] - corners[0, 0] < 0:
        return corners[::-1].copy()
    return corners


def _rod_pixels(folder: Path, names: list[str], n_markers: int) -> np.ndarray:
    """``(cameras, markers, 2)`` rod marker centres, ordered along each image's line."""
    out = np.full((len(names), n_markers, 2), np.nan)
    for c, name in enumerate(names):
        paths = [folder / f"{name}{s}" for s in IMAGE_SUFFIXES if (folder / f"{name}{s}").is_file()]
        if not paths:
            continue
        image = read_image(paths[0], gray=True)
        xy = BlobDetector().detect(image).centroids_
        if len(xy) != n_markers:
            raise CalibrationError(f"{paths[0]}: found {len(xy)} bright markers, the rod has "
                                   f"{n_markers}")
        direction = np.linalg.svd(xy - xy.mean(axis=0))[2][0]
        if direction[0] < 0:
            direction = -direction
        out[c] = xy[np.argsort((xy - xy.mean(axis=0)) @ direction)]
    return out


def _orient_rod(pixels: np.ndarray, rig: CameraRig) -> tuple[np.ndarray, np.ndarray]:
    """Flip each camera's marker order to agree with camera 0's; triangulate."""

    def solve(px: np.ndarray):
        conf = np.where(np.isfinite(px[..., 0]), 1.0, np.nan)[:, None]
        kp = Keypoints2D(px[:, None], conf, tuple(f"rod{i}" for i in range(px.shape[1])), 1.0,
                         rig.names)
        return triangulate(kp, rig, max_reprojection_px=None)

    seen = np.flatnonzero(np.isfinite(pixels).all(axis=(1, 2)))
    if len(seen) < 2:
        raise CalibrationError(f"the rod is found in {len(seen)} camera(s); it must be seen "
                               "by at least two")
    px = pixels.copy()
    ref = seen[0]
    for c in seen[1:]:
        errs = []
        for order in (px[c], px[c][::-1]):
            trial = np.full_like(px, np.nan)
            trial[ref], trial[c] = px[ref], order
            errs.append(np.nanmean(solve(trial).reprojection_px))
        if errs[1] < errs[0]:
            px[c] = px[c][::-1]
    tri = solve(px)
    return px, tri


def calibrate_folder(folder: str | os.PathLike[str], *, board: str = "checkerboard",
                     inner_corners: tuple[int, int] = (9, 6), square_m: float = 0.06,
                     rod_spacing_m: Sequence[float] = (0.0, 0.25, 0.5, 0.75, 1.0),
                     scale: str = "board", max_view_error_px: float = 1.0) -> RigCalibration:
    """Calibrate every camera of a calibration folder (layout in the module docstring).

    Parameters
    ----------
    folder
        The calibration folder.
    board, inner_corners, square_m
        The calibration board (see :class:`~gaitscope.camera.IntrinsicCalibration`);
        extrinsics need a checkerboard.
    rod_spacing_m
        Marker positions along the rod, metres (seed 002 §5.1.3).
    scale
        ``"board"``: metres from the board's squares (the rod is a check); ``"rod"``:
        rescale the rig so the rod's markers are at ``rod_spacing_m``.
    max_view_error_px
        Intrinsic views above this RMS reprojection error are rejected.

    Returns
    -------
    RigCalibration

    Raises
    ------
    CalibrationError
        A camera with no usable board view, cameras that share no extrinsic view, a rod
        image without the rod's markers.
    InvalidInput
        A missing folder, unreadable images, bad options.
    """
    root = Path(folder)
    if not root.is_dir():
        raise InvalidInput("is not a folder", source=root, field="folder")
    if scale not in ("board", "rod"):
        raise InvalidInput(f"expected 'board' or 'rod', got {scale!r}", source=_SOURCE,
                           field="scale")
    calib = IntrinsicCalibration(board, tuple(inner_corners), float(square_m),
                                 max_view_error_px=max_view_error_px)
    intrinsics: dict[str, IntrinsicCalibration] = {}
    warnings: list[str] = []
    cams: list[Camera] = []
    for name, source in _cameras_in(root / "intrinsic"):
        fit = calib.clone().calibrate(source, name=name)
        intrinsics[name] = fit
        cams.append(fit.camera_)
        warnings.extend(calibration_report(fit)["warnings"])
    names = [c.name for c in cams]
    extrinsics = None
    shared = np.zeros((len(cams), len(cams)), dtype=int)
    rig = CameraRig(tuple(cams))
    if len(cams) > 1:
        if board != "checkerboard":
            raise InvalidInput("extrinsic calibration needs a checkerboard", source=_SOURCE,
                               field="board")
        if not (root / "extrinsic").is_dir():
            raise CalibrationError(f"{root}: {len(cams)} cameras but no extrinsic/ folder of "
                                   "shared board views")
        corners, _ = _extrinsic_corners(root / "extrinsic", names, calib.find_board,
                                        int(inner_corners[0]))
        seen = np.array([[c is not None for c in cc] for cc in corners])
        shared = (seen[:, None, :] & seen[None, :, :]).sum(axis=-1)
        extrinsics = ExtrinsicCalibration(tuple(inner_corners), float(square_m)).calibrate(
            corners, rig)
        rig = extrinsics.rig_
        if extrinsics.rms_px_ > 1.0:
            warnings.append(f"extrinsic reprojection error {extrinsics.rms_px_:.2f} px > 1 px")
    rod = None
    if (root / "rod").is_dir() and len(cams) > 1:
        rig, rod = _apply_rod(rig, root / "rod", names, np.asarray(rod_spacing_m, float),
                              scale, warnings)
    return RigCalibration(rig, intrinsics, extrinsics, shared, rod, warnings)


def _apply_rod(rig: CameraRig, folder: Path, names: list[str], spacing: np.ndarray,
               scale: str, warnings: list[str]) -> tuple[CameraRig, dict[str, object]]:
    pixels = _rod_pixels(folder, names, len(spacing))
    pixels, tri = _orient_rod(pixels, rig)
    points = tri.motion.positions[0]
    fit = RodScale(spacing).fit(points)
    ratio = fit.scale_
    if scale == "rod":
        rig = scale_rig(rig, ratio)
        points = points * ratio
    elif abs(ratio - 1) > 0.01:
        warnings.append(f"the rod measures {100 * (1 / ratio - 1):+.1f} % against the board's "
                        "scale; check square and rod sizes")
    # the rod alone leaves the floor's tilt about it open: take "up" as the cameras'
    # mean image-up direction (cameras stand upright, as on tripods)
    up = -np.mean([cam.R[1] for cam in rig], axis=0)
    R, t = world_from_rod(points, up=up)
    rig = transform_rig(rig, R, t)
    return rig, {"points_m": points @ R.T + t, "pixels": pixels,
                 "reprojection_px": tri.reprojection_px[0], "scale_ratio": ratio,
                 "residual_rms_m": fit.rms_m_, "scale_applied": scale == "rod",
                 "first_marker": "leftmost in the first camera's image (assumed)"}


def rig_report(result: RigCalibration) -> dict[str, object]:
    """Plain data for the calibration report (JSON): per camera, extrinsics, rod."""
    out: dict[str, object] = {"cameras": {}, "warnings": list(result.warnings)}
    for cam in result.rig:
        rep = calibration_report(result.intrinsics[cam.name])
        rep["position_m"] = cam.center.tolist()
        out["cameras"][cam.name] = rep
    if result.extrinsics is not None:
        ex = result.extrinsics
        names = result.rig.names
        out["extrinsic"] = {
            "rms_px": ex.rms_px_, "initial_rms_px": ex.initial_rms_px_,
            "iterations": ex.n_iterations_,
            "shared_views": {f"{a}-{b}": int(result.shared_views[i, j])
                             for i, a in enumerate(names) for j, b in enumerate(names) if j > i},
            "per_view_error_px": {n: [None if not np.isfinite(e) else float(e) for e in row]
                                  for n, row in zip(names, ex.per_view_error_px_, strict=True)},
            "baselines_m": {f"{a}-{b}": float(np.linalg.norm(result.rig[i].center
                                                             - result.rig[j].center))
                            for i, a in enumerate(names) for j, b in enumerate(names) if j > i},
        }
    if result.rod is not None:
        r = result.rod
        out["rod"] = {"points_m": np.asarray(r["points_m"]).tolist(),
                      "reprojection_px": float(np.nanmax(r["reprojection_px"])),
                      "scale_ratio": float(r["scale_ratio"]),
                      "residual_rms_mm": 1000 * float(r["residual_rms_m"]),
                      "scale_applied": bool(r["scale_applied"]),
                      "first_marker": r["first_marker"]}
        out["world_frame"] = "rod: origin at its first marker, x along it, z up"
    else:
        out["world_frame"] = f"camera {result.rig.names[0]}"
    return out
