"""TUM RGB-D benchmark folders (Sturm et al. 2012): colour/depth pairs and mocap poses.

Layout: ``rgb/*.png`` (8-bit colour), ``depth/*.png`` (16-bit, 5000 units per metre,
0 = no return), ``rgbd_assoc.txt`` (``t_rgb rgb/… t_depth depth/…`` per line) and
``groundtruth.txt`` (``timestamp tx ty tz qx qy qz qw``: camera → world, metres).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput

__all__ = ["TumSequence", "read_tum_sequence", "TUM_FR1_CAMERA"]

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
    from scipy.spatial.transform import Rotation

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
    R_cw = Rotation.from_quat(gt[near, 4:8]).as_matrix()
    R = np.swapaxes(R_cw, 1, 2)
    t = -np.einsum("fij,fj->fi", R, gt[near, 1:4])
    return TumSequence(color, depth, times, R, t, np.abs(gt[near, 0] - times))
