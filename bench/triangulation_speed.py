"""Triangulation speed: gaitscope's batched DLT against per-point and peer solvers.

Run from the repository root::

    .venv/bin/python bench/triangulation_speed.py [--frames 1000] [--cameras 4]

Prints points per second of, in the same run and on the same data (the twin's 40
markers and joints seen by a 90° arc of cameras, 0.3 px noise):

- ``triangulate`` (undistortion, two-pass weighted DLT, reprojection errors and
  covariance), with outlier-camera rejection, and its DLT core alone (closed-form
  3 × 3 normal equations);
- the same two-pass DLT solved homogeneously by one batched ``eigh`` of the
  ``(N, 4, 4)`` normal matrices, and by one batched SVD of the ``(N, 2C, 4)`` systems;
- a per-point loop (Pose2Sim-like: one ``numpy.linalg.svd`` per point, weighted rows);
- aniposelib's ``CameraGroup.triangulate`` (JAX, vmapped DLT), if importable.  It is
  not a project dependency and its wheel pulls ``opencv-contrib-python`` (which would
  overwrite our ``cv2``), so install it apart and put it on the path::

      .venv/bin/pip install --no-deps --target /tmp/anipose aniposelib numba llvmlite \\
          tqdm jax jaxlib ml_dtypes opt_einsum
      PYTHONPATH=/tmp/anipose .venv/bin/python bench/triangulation_speed.py

Ratios are against the per-point loop, plus the accuracy (RMSE vs truth) of each.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from gaitscope.camera.triangulate import (
    _normal_matrices,
    _normalised_cameras,
    _solve,
    triangulate,
)
from gaitscope.data import Keypoints2D, Motion
from gaitscope.sim import walk
from gaitscope.sim.cameras import project_markers, stereo_rig


def best_of(fn, repeat: int = 7) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def two_pass(first, xn, P, w):
    """The two-pass weighted DLT of ``_solve`` with a homogeneous solver ``first``."""
    Xh = first(xn, P, w)
    depth = np.einsum("ci,ni->cn", P[:, 2], Xh)
    with np.errstate(divide="ignore", invalid="ignore"):
        w2 = np.nan_to_num(w * (Xh[:, 3] / depth) ** 2)
        Xh = first(xn, P, w2)
        return Xh[:, :3] / Xh[:, 3:4]


def homogeneous_eigh(xn, P, w):
    """Smallest eigenvector of the normal matrices, one batched ``eigh`` ``(N, 4, 4)``."""
    return np.linalg.eigh(_normal_matrices(xn, P, w))[1][..., 0]


def homogeneous_svd(xn, P, w):
    """Last right singular vector of the stacked ``(N, 2C, 4)`` systems, batched SVD."""
    x = np.nan_to_num(xn)
    rows = x[..., :, None] * P[:, None, 2:3, :] - P[:, None, :2, :]       # (C, N, 2, 4)
    A = (np.sqrt(w)[..., None, None] * rows).transpose(1, 0, 2, 3)
    return np.linalg.svd(A.reshape(A.shape[0], -1, 4))[2][:, -1]


def per_point_loop(xn: np.ndarray, Rt: np.ndarray, conf: np.ndarray) -> np.ndarray:
    """Pose2Sim-style: for each point, stack the rows of its views and take one SVD."""
    out = np.full((xn.shape[1], 3), np.nan)
    for n in range(xn.shape[1]):
        rows = []
        for c in range(xn.shape[0]):
            if np.isfinite(xn[c, n, 0]) and conf[c, n] > 0:
                x, y = xn[c, n]
                rows.append(conf[c, n] * (x * Rt[c, 2] - Rt[c, 0]))
                rows.append(conf[c, n] * (y * Rt[c, 2] - Rt[c, 1]))
        if len(rows) >= 4:
            v = np.linalg.svd(np.array(rows))[2][-1]
            out[n] = v[:3] / v[3]
    return out


def anipose_group(rig):
    try:
        from aniposelib.cameras import Camera as ACamera
        from aniposelib.cameras import CameraGroup
    except ImportError as exc:
        print(f"aniposelib: not importable ({exc}); see the module docstring")
        return None
    return CameraGroup([ACamera(name=c.name, size=c.size, matrix=c.K, dist=c.dist,
                                rvec=c.rvec, tvec=c.t) for c in rig])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--cameras", type=int, default=4)
    args = parser.parse_args()

    m = walk().motion                         # 4 s in front of the rig, repeated
    idx = np.arange(args.frames) % m.n_frames
    motion = Motion(m.positions[idx], m.names, m.rate_hz, m.frame)
    rig = stereo_rig(n_cameras=args.cameras, rng=np.random.default_rng(0))
    kp: Keypoints2D = project_markers(motion, rig, noise_px=0.3, occlusion=False,
                                      rng=np.random.default_rng(1)).keypoints
    C, F, N = kp.xy.shape[:3]
    n_points = F * N
    truth = motion.positions.reshape(-1, 3)
    print(f"{C} cameras × {F} frames × {N} points = {n_points} points; "
          f"{np.isfinite(kp.xy).all(-1).sum(0).mean():.2f} views per point on average")

    uv = kp.xy.reshape(C, -1, 2)
    conf = kp.confidence.reshape(C, -1)
    xn = np.stack([cam.undistort_points(uv[c]) for c, cam in enumerate(rig)])
    P, c0, s = _normalised_cameras(rig)
    f2 = np.array([c.K[0, 0] * c.K[1, 1] for c in rig])[:, None]
    w = np.where(np.isfinite(xn).all(-1), np.nan_to_num(conf), 0.0) * f2
    Rt = np.stack([np.hstack([c.R, c.t[:, None]]) for c in rig])

    two = (w > 0).sum(axis=0) >= 2

    def rmse(X):
        e = np.linalg.norm(np.asarray(X).reshape(-1, 3)[two] - truth[two], axis=1)
        return np.sqrt(np.nanmean(e ** 2)) * 1000.0

    rows = []
    t, res = best_of(lambda: triangulate(kp, rig))
    rows.append(("triangulate (full)", t, rmse(res.motion.positions)))
    t, res = best_of(lambda: triangulate(kp, rig, max_reprojection_px=3.0), 3)
    rows.append(("triangulate, pair consensus + gating", t, rmse(res.motion.positions)))
    t, X = best_of(lambda: s * _solve(xn, P, w) + c0)
    rows.append(("DLT core, normal equations (used)", t, rmse(X)))
    t, X = best_of(lambda: s * two_pass(homogeneous_eigh, xn, P, w) + c0)
    rows.append(("DLT core, batched eigh", t, rmse(X)))
    t, X = best_of(lambda: s * two_pass(homogeneous_svd, xn, P, w) + c0)
    rows.append(("DLT core, batched SVD", t, rmse(X)))
    t, X = best_of(lambda: per_point_loop(xn, Rt, np.where(np.isfinite(conf), conf, 0)), 1)
    rows.append(("per-point SVD loop (Pose2Sim-like)", t, rmse(X)))
    loop_t = t
    group = anipose_group(rig)
    if group is not None:
        group.triangulate(uv[:, :100].copy())                  # JIT warm-up
        t, X = best_of(lambda: group.triangulate(uv.copy()))
        rows.append(("aniposelib CameraGroup.triangulate", t, rmse(X)))

    print(f"{'method':38s} {'points/s':>12s} {'× loop':>8s} {'RMSE mm':>8s}")
    for name, t, err in rows:
        print(f"{name:38s} {n_points / t:12.0f} {loop_t / t:8.1f} {err:8.3f}")


if __name__ == "__main__":
    main()
