"""TUM RGB-D benchmark folders (Sturm et al. 2012): colour/depth pairs and mocap poses.

Layout: ``rgb/*.png`` (8-bit colour), ``depth/*.png`` (16-bit, 5000 units per metre,
0 = no return), ``rgbd_assoc.txt`` (``t_rgb rgb/… t_depth depth/…`` per line) and
``groundtruth.txt`` (``timestamp tx ty tz qx qy qz qw``: camera → world, metres).

The same rows, one per frame, are gaitscope's camera-pose table (``poses.txt`` of a
room's map frames): :func:`read_tum_poses` and :func:`write_tum_poses`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_text, existing_file

__all__ = ["TumSequence", "read_tum_sequence", "TUM_FR1_CAMERA", "poses_from_tum_rows",
           "tum_rows", "read_tum_poses", "write_tum_poses"]

TUM_FR1_CAMERA = Camera("tum_fr1", (640, 480),
                        np.array([[517.3, 0.0, 318.6], [0.0, 516.5, 255.3], [0.0, 0.0, 1.0]]),
                        np.array([0.2624, -0.9531, -0.0054, 0.0026, 1.1633]),
                        np.eye(3), np.zeros(3))
"""The published intrinsics and distortion of the TUM RGB-D benchmark's freiburg1 sensor."""


class TumSequence(NamedTuple):
    """Frames of a TUM RGB-D benchmark folder with their motion-capture poses.

    ``color (F, H, W, 3)`` uint8 BGR, ``depth_m (F, H, W)`` float32 (NaN: no return),
    ``times_s (F,)`` colour timestamps, ``R (F, 3, 3)``, ``t (F, 3)`` ground-truth
    world → camera poses (nearest mocap sample), ``gt_dt_s (F,)`` the time to it.
    """

    color: np.ndarray
    depth_m: np.ndarray
    times_s: np.ndarray
    R: np.ndarray
    t: np.ndarray
    gt_dt_s: np.ndarray


def read_tum_sequence(folder: str | os.PathLike[str], *, depth_scale: float = 5000.0
                      ) -> TumSequence:
    """Read a TUM RGB-D folder: ``rgbd_assoc.txt`` pairs and ``groundtruth.txt`` poses.

    ``groundtruth.txt`` rows are ``timestamp tx ty tz qx qy qz qw``, camera → world;
    each colour frame gets the sample nearest in time.

    Parameters
    ----------
    folder
        Holds ``rgbd_assoc.txt`` (``t_rgb rgb/… t_depth depth/…``), the images and
        ``groundtruth.txt``.
    depth_scale
        Raw depth units per metre (TUM: 5000).
    """
    # on use: the image readers import OpenCV, which io.tum does not need otherwise
    from gaitscope.io.depth import read_depth_png
    from gaitscope.io.video import read_image

    root = Path(folder)
    try:
        assoc = [ln.split() for ln in (root / "rgbd_assoc.txt").read_text().splitlines()
                 if ln.strip() and not ln.startswith("#")]
        gt = np.loadtxt(root / "groundtruth.txt", comments="#", ndmin=2)
    except (OSError, ValueError) as exc:
        raise InvalidInput(f"cannot read the TUM sequence ({exc})", source=root) from None
    if not assoc or any(len(a) < 4 for a in assoc) or gt.shape[1] != 8:
        raise InvalidInput("expected 4 columns per association and 8 per ground-truth row",
                           source=root, field="rgbd_assoc.txt")
    color = np.stack([read_image(root / a[1]) for a in assoc])
    depth = np.stack([read_depth_png(root / a[3], scale=depth_scale).astype(np.float32)
                      for a in assoc])
    times = np.array([float(a[0]) for a in assoc])
    near = np.abs(times[:, None] - gt[None, :, 0]).argmin(axis=1)
    R, t = poses_from_tum_rows(gt[near])
    return TumSequence(color, depth, times, R, t, np.abs(gt[near, 0] - times))


def poses_from_tum_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World → camera ``R (F, 3, 3)``, ``t (F, 3)`` from TUM rows ``(F, 8)``
    (``id tx ty tz qx qy qz qw``: the camera's position and orientation in the world,
    scalar-last unit quaternion)."""
    from scipy.spatial.transform import Rotation  # slow to import (~0.7 s): on use

    R_cw = Rotation.from_quat(rows[:, 4:8]).as_matrix()
    R = np.swapaxes(R_cw, 1, 2)
    return R, -np.einsum("fij,fj->fi", R, rows[:, 1:4])


def tum_rows(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """TUM rows ``(F, 8)`` (``frame tx ty tz qx qy qz qw``, camera → world) of world →
    camera poses ``R (F, 3, 3)``, ``t (F, 3)``; the inverse of
    :func:`poses_from_tum_rows`."""
    from scipy.spatial.transform import Rotation  # slow to import (~0.7 s): on use

    R_cw = np.swapaxes(R, 1, 2)
    centre = -np.einsum("fij,fj->fi", R_cw, t)
    return np.column_stack([np.arange(len(R)), centre, Rotation.from_matrix(R_cw).as_quat()])


def read_tum_poses(path: str | os.PathLike[str], n_frames: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """World → camera poses ``(R (F, 3, 3), t (F, 3))`` from a table of TUM rows, one per
    frame (``#`` comments); ``n_frames`` rows are expected.

    Raises
    ------
    InvalidInput
        Naming the file: not a table, not 8 finite numbers per row, another number of
        rows, or quaternions that are not unit length.
    """
    p = existing_file(path)
    try:
        rows = np.loadtxt(p, comments="#", ndmin=2)
    except ValueError as exc:
        raise InvalidInput(f"not a pose table ({exc})", source=p) from None
    if rows.shape[1] != 8 or not np.isfinite(rows).all():
        raise InvalidInput(f"expected 8 finite numbers per row, got {rows.shape[1]}",
                           source=p, field="rows")
    if len(rows) != n_frames:
        raise InvalidInput(f"{len(rows)} poses for {n_frames} frames", source=p,
                           field="rows")
    norm = np.linalg.norm(rows[:, 4:8], axis=1)
    if not (np.abs(norm - 1) < 1e-3).all():
        raise InvalidInput("quaternions are not unit length", source=p, field="qx qy qz qw")
    return poses_from_tum_rows(rows)


def write_tum_poses(path: str | os.PathLike[str], R: np.ndarray, t: np.ndarray) -> Path:
    """Write world → camera poses as TUM rows (:func:`tum_rows`), atomically."""
    lines = ["# frame tx ty tz qx qy qz qw (camera -> world)"]
    lines += [" ".join(f"{v:.9f}" for v in row) for row in tum_rows(R, t)]
    return atomic_text(path, "\n".join(lines) + "\n")
