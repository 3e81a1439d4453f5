"""Triangulation speed and accuracy: gaitscope against aniposelib and a Pose2Sim-like loop.

Run from the repository root::

    .venv/bin/python bench/triangulation_speed.py [--frames 1000] [--cameras 4]

On the same data (the twin's 40 markers and joints seen by a 90° arc of cameras, 0.3 px
noise) and in the same run, two scenes: ``clean``, and ``outliers`` where 5 % of the
detected views are moved 20–40 px in a random direction.  For each method it prints
points per second, our ratio to it, the RMSE against the truth (mm, over the points it
triangulated among those seen by two or more cameras), the share of those points it
triangulated and the median reprojection error (px, its own definition):

- ``triangulate``: gaitscope's full call (undistortion, two-pass weighted DLT,
  outlier-view rejection: the noise measured per keypoint, a χ² test of each point's
  views against it and a 3 px cap, the worst view left out and re-solved, points whose
  views cannot be reconciled withheld; reprojection errors, covariance); median of
  ``reprojection_px`` (RMS over the views used).  Also without rejection.  In the
  ``outliers`` scene it also prints the recall and precision of the moved views among
  those it left out.
- aniposelib's ``CameraGroup.triangulate(points, undistort=True)`` (JAX, vmapped
  SVD DLT, no outlier rejection), timed after a JIT warm-up on the same array, best of
  several; median of ``CameraGroup.reprojection_error(p3d, p2d, mean=True)`` (mean
  over the views).  aniposelib is not a project dependency and its wheel pulls
  ``opencv-contrib-python`` (which would overwrite our ``cv2``), so install it apart
  and put it on the path::

      .venv/bin/pip install --no-deps --target /tmp/anipose aniposelib numba llvmlite \\
          tqdm jax jaxlib ml_dtypes opt_einsum
      PYTHONPATH=/tmp/anipose .venv/bin/python bench/triangulation_speed.py

- a Pose2Sim-like loop: Pose2Sim is not installed, so this is a re-implementation of
  its ``triangulation_from_best_cameras`` (not its code): per point, a likelihood-
  weighted DLT solved by SVD in pixel units (``P = K [R | t]``, points undistorted by
  OpenCV), the mean reprojection error (``cv2.projectPoints``, lens included) and, while
  that exceeds the threshold (3 px here), the same for every combination of cameras
  with 1, 2 … excluded, keeping the best; NaN when none reaches it.  Timed once on the
  first ``--loop-points`` points; its RMSE is over those.
"""

from __future__ import annotations

import argparse
import time
from itertools import combinations

import cv2
import numpy as np

from gaitscope.camera.triangulate import triangulate
from gaitscope.data import Keypoints2D, Motion
from gaitscope.sim import walk
from gaitscope.sim.cameras import project_markers, stereo_rig

THRESHOLD_PX = 3.0


def best_of(fns: dict, repeat: int) -> dict:
    """Best time and last output of each callable, timed in turn (interleaved), so a
    change in the machine's load hits every method alike."""
    best = {k: (np.inf, None) for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t = time.perf_counter()
            out = fn()
            best[k] = (min(best[k][0], time.perf_counter() - t), out)
    return best


def pose2sim_like(uv: np.ndarray, conf: np.ndarray, rig, threshold: float,
                  min_cameras: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Per-point weighted SVD DLT with Pose2Sim's camera-exclusion loop.

    ``uv (C, n, 2)`` raw pixels, ``conf (C, n)``; returns ``(n, 3)`` points and the
    ``(n,)`` mean reprojection errors in px (NaN where not triangulated).
    """
    C, n = uv.shape[:2]
    und = np.stack([cv2.undistortPoints(np.nan_to_num(uv[c]).reshape(-1, 1, 2), cam.K,
                                        cam.dist, None, None, cam.K).reshape(-1, 2)
                    for c, cam in enumerate(rig)])
    P = np.stack([cam.P for cam in rig])
    rvecs = [cam.rvec for cam in rig]
    out, errors = np.full((n, 3), np.nan), np.full(n, np.nan)
    for p in range(n):
        seen = np.isfinite(uv[:, p, 0]) & (np.nan_to_num(conf[:, p]) > 0)
        error_min, Q, off = np.inf, None, 0
        while error_min > threshold and C - off >= min_cameras:
            for excluded in combinations(range(C), off):
                cams = [c for c in range(C) if seen[c] and c not in excluded]
                if len(cams) < 2:
                    continue
                A = np.concatenate([[(P[c, 0] - und[c, p, 0] * P[c, 2]) * conf[c, p],
                                     (P[c, 1] - und[c, p, 1] * P[c, 2]) * conf[c, p]]
                                    for c in cams])
                V = np.linalg.svd(A)[2][-1]
                X = V[:3] / V[3]
                err = np.mean([np.linalg.norm(
                    cv2.projectPoints(X[None], rvecs[c], rig[c].t, rig[c].K, rig[c].dist)[0]
                    .reshape(2) - uv[c, p]) for c in cams])
                if err < error_min:
                    error_min, Q = err, X
            off += 1
        if Q is not None and error_min <= threshold:
            out[p], errors[p] = Q, error_min
    return out, errors


def anipose_group(rig):
    try:
        from aniposelib.cameras import Camera as ACamera
        from aniposelib.cameras import CameraGroup
    except ImportError as exc:
        print(f"aniposelib: not importable ({exc}); see the module docstring")
        return None
    return CameraGroup([ACamera(name=c.name, size=c.size, matrix=c.K, dist=c.dist,
                                rvec=c.rvec, tvec=c.t) for c in rig])


def scene(frames: int, cameras: int, outliers: bool):
    m = walk().motion                         # 4 s in front of the rig, repeated
    idx = np.arange(frames) % m.n_frames
    motion = Motion(m.positions[idx], m.names, m.rate_hz, m.frame)
    rig = stereo_rig(n_cameras=cameras, rng=np.random.default_rng(0))
    kp: Keypoints2D = project_markers(motion, rig, noise_px=0.3, occlusion=False,
                                      rng=np.random.default_rng(1)).keypoints
    if outliers:
        g = np.random.default_rng(2)
        xy = kp.xy.copy()
        hit = np.isfinite(xy[..., 0]) & (g.random(xy.shape[:3]) < 0.05)
        angle = g.uniform(0, 2 * np.pi, hit.sum())
        xy[hit] += g.uniform(20, 40, hit.sum())[:, None] * np.c_[np.cos(angle), np.sin(angle)]
        kp = Keypoints2D(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names)
    else:
        hit = np.zeros(kp.xy.shape[:3], dtype=bool)
    return motion, rig, kp, hit


def run_scene(name: str, args, group_factory) -> None:
    motion, rig, kp, hit = scene(args.frames, args.cameras, name == "outliers")
    C = kp.n_cameras
    uv = kp.xy.reshape(C, -1, 2)
    conf = kp.confidence.reshape(C, -1)
    n_points = uv.shape[1]
    truth = motion.positions.reshape(-1, 3)
    two = (np.isfinite(uv[..., 0]) & (np.nan_to_num(conf) > 0)).sum(axis=0) >= 2

    print(f"\n[{name}] {C} cameras × {kp.n_frames} frames × {kp.xy.shape[2]} points = "
          f"{n_points} points; {np.isfinite(uv[..., 0]).sum(0).mean():.2f} views per point")
    m = min(args.loop_points, n_points)

    def score(X, reproj):
        X = np.asarray(X).reshape(-1, 3)
        ok = two[:len(X)] & np.isfinite(X).all(axis=1)
        e = np.linalg.norm(X - truth[:len(X)], axis=1)
        rmse = [np.sqrt(np.mean(e[:k][ok[:k]] ** 2)) * 1e3 for k in (len(X), m)]
        return (*rmse, ok.sum() / two[:len(X)].sum(), np.nanmedian(reproj))

    fns = {"full": lambda: triangulate(kp, rig, max_reprojection_px=THRESHOLD_PX,
                                       noise_px=0.3),
           "plain": lambda: triangulate(kp, rig, noise_px=0.3)}
    group = group_factory(rig)
    if group is not None:
        group.triangulate(uv.copy())                                 # JIT warm-up
        fns["anipose"] = lambda: group.triangulate(uv.copy(), undistort=True)
    best = best_of(fns, args.repeat)
    ours = n_points / best["full"][0]
    res = best["full"][1]
    rows = [("gaitscope triangulate (full, 3 px rejection)", ours,
             *score(res.motion.positions, res.reprojection_px))]
    within = np.where((res.reprojection_px <= THRESHOLD_PX)[..., None], res.motion.positions,
                      np.nan)
    rows.append(("  the same, points reprojecting ≤ 3 px only", ours,
                 *score(within, res.reprojection_px)))
    rows.append(("gaitscope triangulate (no rejection)", n_points / best["plain"][0],
                 *score(best["plain"][1].motion.positions, best["plain"][1].reprojection_px)))
    if group is not None:
        t, X = best["anipose"]
        reproj = group.reprojection_error(X, uv, mean=True)
        rows.append(("aniposelib CameraGroup.triangulate", n_points / t, *score(X, reproj)))
    t = time.perf_counter()
    X, reproj = pose2sim_like(uv[:, :m], conf[:, :m], rig, THRESHOLD_PX)
    t = time.perf_counter() - t
    rows.append((f"Pose2Sim-like loop (re-implemented, {m} pts)", m / t, *score(X, reproj)))

    if hit.any():
        seen = np.isfinite(kp.xy[..., 0])
        left_out = seen & ~res.cameras_used & (seen.sum(axis=0) >= 2) & ~res.withheld
        one = (hit.sum(axis=0) == 1) & (seen.sum(axis=0) >= 3)
        print(f"moved views left out (recall): {(hit & left_out).sum() / hit.sum():.3f} "
              f"(of those in points with ≥ 3 views and one moved: "
              f"{(hit & left_out)[:, one].sum() / hit[:, one].sum():.3f}); "
              f"views left out that were moved (precision): "
              f"{(hit & left_out).sum() / max(left_out.sum(), 1):.3f}; "
              f"points withheld: {res.withheld.sum()}")
    print(f"{'method':48s} {'points/s':>11s} {'ours ×':>7s} {'RMSE mm':>8s} "
          f"{f'@{m} pts':>9s} {'done %':>7s} {'med px':>7s}")
    for label, rate, rmse, rmse_m, done, med in rows:
        print(f"{label:48s} {rate:11.0f} {ours / rate:7.1f} {rmse:8.3f} {rmse_m:9.3f} "
              f"{100 * done:7.1f} {med:7.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--cameras", type=int, default=4)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--loop-points", type=int, default=4000)
    args = parser.parse_args()
    for name in ("clean", "outliers"):
        run_scene(name, args, anipose_group)


if __name__ == "__main__":
    main()
