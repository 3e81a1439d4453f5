"""The lens fit of an intrinsic calibration: which parameters a set of views can carry,
and OpenCV's fit with its standard deviations."""

from __future__ import annotations

import cv2
import numpy as np

from gaitscope.camera._board_views import BoardDetection
from gaitscope.errors import CalibrationError

__all__ = ["fixed_parameters", "fit_views"]

_FIT = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-12)
_FLAGS = {"k3": cv2.CALIB_FIX_K3, "p1": cv2.CALIB_ZERO_TANGENT_DIST, "p2": 0,
          "cx": cv2.CALIB_FIX_PRINCIPAL_POINT, "cy": 0, "k2": cv2.CALIB_FIX_K2,
          "fy": cv2.CALIB_FIX_ASPECT_RATIO}
"""OpenCV's flag holding each parameter (or pair: p1 with p2, cx with cy) fixed."""


def fixed_parameters(n_views: int, *, fix_k3: bool) -> tuple[str, ...]:
    """The parameters a calibration from ``n_views`` views holds fixed (module notes).

    ``k3`` (= 0) when ``fix_k3``; below three views also ``p1, p2`` (= 0) and ``cx, cy``
    (the image centre); with one view also ``k2`` (= 0) and ``fy`` (= ``fx``).
    """
    out = ("k3",) if fix_k3 else ()
    if n_views < 3:
        out += ("p1", "p2", "cx", "cy")
    if n_views < 2:
        out += ("k2", "fy")
    return out


def fit_views(views: list[BoardDetection], size: tuple[int, int], label: str,
              fixed: tuple[str, ...]) -> tuple:
    """``cv2.calibrateCameraExtended`` on the views, ``fixed`` parameters held.

    Returns
    -------
    tuple
        ``(rms_px, K (3, 3), dist (5,), rvecs, tvecs, sd (9,), per_view_error_px (n,))``;
        where ``fy`` is held to ``fx``, both share the focal length's SD.

    Raises
    ------
    CalibrationError
        OpenCV fails or the fit diverges (naming ``label``).
    """
    flags = 0
    for k in fixed:
        flags |= _FLAGS[k]
    obj = [d.object_m.astype(np.float32) for d in views]
    img = [d.corners_px.astype(np.float32).reshape(-1, 1, 2) for d in views]
    # without an intrinsic guess OpenCV takes only fx / fy from this (square pixels
    # where the aspect ratio is fixed) and holds a fixed principal point at the centre
    K0 = np.eye(3)
    try:
        rms, K, dist, rvecs, tvecs, sdi, _, pve = cv2.calibrateCameraExtended(
            obj, img, size, K0, None, flags=flags, criteria=_FIT)
    except cv2.error as exc:
        raise CalibrationError(f"{label}: OpenCV calibration failed "
                               f"({str(exc).strip()[:200]})") from None
    dist = np.asarray(dist, float).reshape(-1)[:5]
    sd = np.asarray(sdi, float).reshape(-1)[:9].copy()
    if "fy" in fixed:         # fx = fy: OpenCV fits fy and reports its SD there alone
        sd[0] = sd[1] = max(sd[0], sd[1])
    if not (np.isfinite(K).all() and np.isfinite(dist).all() and np.isfinite(rms)):
        raise CalibrationError(f"{label}: the fit diverged (non-finite parameters)")
    return rms, K, dist, rvecs, tvecs, sd, np.asarray(pve, float).reshape(-1)
