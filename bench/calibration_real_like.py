"""Calibration from real-like photos: gaitscope against plain OpenCV, per camera.

The twin's photo lab (:func:`gaitscope.sim.photos.photo_lab`): four portrait HD cameras
(1080 × 1920, f ≈ 1680 px), seven JPEG photos each of a 4 × 7 checkerboard of 60 mm
squares, 1 to 3 of them soft (a defocus disc of 2–4 px radius or a motion streak of
4–9 px), one with the board small (a fifth of the image width) and one strongly tilted
(50–62°).  Per camera it prints the true focal length, gaitscope's (``gaitscope
calibrate``'s intrinsic step, :class:`~gaitscope.camera.IntrinsicCalibration`) with its
± 3 σ, the views used and soft, and plain OpenCV's: ``cv2.findChessboardCorners`` with
its default flags on the full image, ``cv2.cornerSubPix`` with the usual 11 × 11 window,
``cv2.calibrateCamera`` with its default model on every photo where the board was found.
The focal error is ``max(|fx/fx_true − 1|, |fy/fy_true − 1|)``, in %.

Run: ``PYTHONPATH=src .venv/bin/python bench/calibration_real_like.py [seeds]`` (default
seeds 0 1 2; ~1 min a seed on one core).
"""

from __future__ import annotations

import sys
import time

import cv2
import numpy as np

from gaitscope.camera import IntrinsicCalibration
from gaitscope.camera.intrinsics import calibration_report
from gaitscope.errors import CalibrationError
from gaitscope.sim.photos import photo_lab

_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)


def plain_opencv(images: list[np.ndarray], pattern: tuple[int, int], square_m: float
                 ) -> tuple[np.ndarray | None, int]:
    """OpenCV's tutorial calibration: ``(K (3, 3) or None, views with a board)``."""
    cols, rows = pattern
    j, i = np.mgrid[0:rows, 0:cols]
    obj = (np.stack([i.ravel(), j.ravel(), np.zeros(i.size)], -1) * square_m
           ).astype(np.float32)
    objs, imgs = [], []
    for gray in images:
        ok, corners = cv2.findChessboardCorners(gray, pattern, None)
        if ok:
            imgs.append(cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1), _SUBPIX))
            objs.append(obj)
    if len(imgs) < 2:
        return None, len(imgs)
    h, w = images[0].shape
    _, K, *_ = cv2.calibrateCamera(objs, imgs, (w, h), None, None)
    return K, len(imgs)


def focal_error_pct(K: np.ndarray | None, truth: np.ndarray) -> float:
    if K is None:
        return float("nan")
    return 100 * max(abs(K[i, i] / truth[i, i] - 1) for i in (0, 1))


def main(seeds: list[int]) -> None:
    print(__doc__.split("\n\n")[1].replace("\n", " ") + "\n")
    head = (f"{'seed':>4} {'camera':<7} {'fx true':>8} {'gaitscope fx ± 3σ':>19} "
            f"{'err %':>6} {'used/found':>10} {'soft':>4} {'OpenCV fx':>9} {'err %':>6} "
            f"{'found':>5}  warning")
    print(head)
    ours, plain, refused = [], [], 0
    t_ours = t_plain = 0.0
    for seed in seeds:
        lab = photo_lab(seed=seed)
        for cam in lab.rig:
            images = [p.image for p in lab.photos[cam.name]]
            t0 = time.perf_counter()
            try:
                cal = IntrinsicCalibration("checkerboard", lab.inner_corners, lab.square_m
                                           ).calibrate(images, name=cam.name)
            except CalibrationError as exc:
                refused += 1
                print(f"{seed:>4} {cam.name:<7} refused: {exc}")
                continue
            t1 = time.perf_counter()
            K, n_plain = plain_opencv(images, lab.inner_corners, lab.square_m)
            t2 = time.perf_counter()
            t_ours, t_plain = t_ours + t1 - t0, t_plain + t2 - t1
            rep = calibration_report(cal)
            e_ours = focal_error_pct(cal.camera_.K, cam.K)
            e_plain = focal_error_pct(K, cam.K)
            ours.append(e_ours)
            plain.append(e_plain)
            fx = rep["parameters"]["fx"]
            warn = "yes" if rep["warnings"] else "-"
            opencv_fx = "refused" if K is None else f"{K[0, 0]:.1f}"
            print(f"{seed:>4} {cam.name:<7} {cam.K[0, 0]:>8.1f} "
                  f"{fx:>9.1f} ± {rep['uncertainty']['fx']:>6.1f} {e_ours:>6.2f} "
                  f"{rep['views_used']:>5}/{rep['views_found']:<4} "
                  f"{len(rep['views_soft']):>4} {opencv_fx:>9} {e_plain:>6.2f} "
                  f"{n_plain:>5}  {warn}")
    ours_a, plain_a = np.array(ours), np.array(plain)
    print(f"\ncameras: {len(ours) + refused}; gaitscope refused {refused}, plain OpenCV "
          f"refused {int(np.isnan(plain_a).sum())}")
    print(f"focal error %: gaitscope max {np.nanmax(ours_a):.2f}, median "
          f"{np.nanmedian(ours_a):.2f}; plain OpenCV max {np.nanmax(plain_a):.2f}, median "
          f"{np.nanmedian(plain_a):.2f}")
    print(f"cameras within 1 %: gaitscope {(ours_a <= 1).sum()}/{len(ours_a)}, plain "
          f"OpenCV {(plain_a <= 1).sum()}/{len(plain_a)}")
    print(f"time (board search and fit): gaitscope / plain OpenCV = "
          f"{t_ours / t_plain:.2f}")


if __name__ == "__main__":
    main([int(s) for s in sys.argv[1:]] or [0, 1, 2])
