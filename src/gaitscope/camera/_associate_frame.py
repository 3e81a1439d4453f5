"""One frame of multi-person association across cameras (see :mod:`.associate`).

Geometry only: fundamental matrices of the rig, the symmetric epipolar distance of
every pair of detections of two cameras, and the greedy grouping of detections into
people by the reprojection of candidate skeletons triangulated from camera pairs.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from gaitscope.camera.triangulate import triangulate
from gaitscope.data.camera import CameraRig
from gaitscope.data.keypoints import Keypoints2D


@dataclass(frozen=True, eq=False)
class FrameViews:
    """The detections of one frame, per camera (lists of length ``cameras``).

    ``uv`` raw pixels ``(people, points, 2)``; ``ideal`` undistorted pixels ``(people,
    points, 3)`` homogeneous; ``weight`` ``(people, points)``: the confidence where the
    point is usable (≥ ``min_confidence``), else 0.
    """

    uv: list[np.ndarray]
    ideal: list[np.ndarray]
    weight: list[np.ndarray]


@dataclass(frozen=True, eq=False)
class Cluster:
    """One person in one frame: ``members[c]`` the detection index in camera ``c`` or -1;
    ``X`` the triangulated skeleton ``(points, 3)``; mean pairwise ``epipolar_px`` and
    median ``reprojection_px`` over its views."""

    members: np.ndarray
    X: np.ndarray
    epipolar_px: float
    reprojection_px: float


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def fundamental_matrices(rig: CameraRig) -> dict[tuple[int, int], np.ndarray]:
    """``F[i, j] (3, 3)`` for every camera pair ``i < j``: ``x_jᵀ F x_i = 0`` on ideal pixels.

    ``F = K_j⁻ᵀ [t]ₓ R K_i⁻¹`` with ``R = R_j R_iᵀ``, ``t = t_j − R t_i`` (Hartley &
    Zisserman, eq. 9.2), scaled to unit Frobenius norm.
    """
    out = {}
    for i, j in combinations(range(len(rig)), 2):
        a, b = rig[i], rig[j]
        R = b.R @ a.R.T
        t = b.t - R @ a.t
        F = np.linalg.inv(b.K).T @ _skew(t) @ R @ np.linalg.inv(a.K)
        out[i, j] = F / np.linalg.norm(F)
    return out


def _masked_mean(d: np.ndarray, ok: np.ndarray, min_points: int) -> np.ndarray:
    """Mean of ``d`` over the last axis where ``ok``; inf with fewer than ``min_points``."""
    n = ok.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.where(ok, d, 0.0).sum(axis=-1) / n
    return np.where(n >= min_points, m, np.inf)


def masked_median(d: np.ndarray, ok: np.ndarray, min_points: int) -> np.ndarray:
    """Median of ``d`` over the last axis where ``ok``; inf with fewer than ``min_points``."""
    if d.size == 0:
        return np.full(d.shape[:-1], np.inf)
    n = ok.sum(axis=-1)
    srt = np.sort(np.where(ok, d, np.inf), axis=-1)
    lo = np.take_along_axis(srt, (np.maximum(n - 1, 0) // 2)[..., None], axis=-1)[..., 0]
    hi = np.take_along_axis(srt, np.minimum(n // 2, d.shape[-1] - 1)[..., None], axis=-1)[..., 0]
    return np.where(n >= max(min_points, 1), 0.5 * (lo + hi), np.inf)


def epipolar_costs(xi: np.ndarray, wi: np.ndarray, xj: np.ndarray, wj: np.ndarray,
                   F: np.ndarray, min_points: int) -> np.ndarray:
    """Mean symmetric epipolar distance (px) of detections of cameras ``i`` and ``j``.

    ``xi (n_i, P, 3)``, ``xj (n_j, P, 3)`` homogeneous ideal (undistorted) pixels with
    usability weights ``wi (n_i, P)``, ``wj (n_j, P)``; ``F`` maps image ``i`` to lines
    of image ``j``.  Returns ``(n_i, n_j)``: for each pair, the mean over the points
    usable in both of ``(d(x_j, F x_i) + d(x_i, Fᵀ x_j)) / 2`` (point-to-line
    distances); inf where fewer than ``min_points`` points are shared.
    """
    li = np.nan_to_num(xi) @ F.T                                      # lines in image j
    lj = np.nan_to_num(xj) @ F                                        # lines in image i
    num = np.abs(np.einsum("apk,bpk->abp", li, np.nan_to_num(xj)))
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 0.5 * (1.0 / np.linalg.norm(li[..., :2], axis=-1)[:, None]
                     + 1.0 / np.linalg.norm(lj[..., :2], axis=-1)[None])
    ok = (wi > 0)[:, None] & (wj > 0)[None] & np.isfinite(inv)
    with np.errstate(invalid="ignore"):
        return _masked_mean(np.where(ok, num * inv, 0.0), ok, min_points)


def _triangulate(rig: CameraRig, uv: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Skeletons ``(K, P, 3)`` from pixels ``uv (C, K, P, 2)`` weighted by ``w (C, K, P)``
    (0: view not used), by :func:`~gaitscope.camera.triangulate.triangulate`."""
    use = w > 0
    xy = np.where(use[..., None], uv, np.nan)
    names = tuple(f"p{i}" for i in range(uv.shape[2]))
    kp = Keypoints2D(xy, np.where(use, np.minimum(w, 1.0), np.nan), names, 1.0, rig.names)
    return triangulate(kp, rig).motion.positions


def reprojection_costs(rig: CameraRig, views: FrameViews, X: np.ndarray,
                       min_points: int) -> list[np.ndarray]:
    """Median pixel error of skeletons ``X (K, P, 3)`` against each camera's detections:
    a list over cameras of ``(K, people_c)``, inf with too few shared points."""
    out = []
    for c, cam in enumerate(rig):
        uv = views.uv[c]
        proj = cam.project(X)                                          # (K, P, 2)
        d = np.linalg.norm(proj[:, None] - uv[None], axis=-1)          # (K, n, P)
        ok = np.isfinite(d) & (views.weight[c] > 0)[None]
        out.append(masked_median(d, ok, min_points))
    return out


def build_cluster(rig: CameraRig, F: dict, views: FrameViews, members: np.ndarray, *,
                  max_reprojection_px: float, min_points: int) -> Cluster | None:
    """Triangulate the detections ``members (cameras,)`` (index or -1) as one person.

    While the view with the largest median reprojection error exceeds
    ``max_reprojection_px`` and more than two views remain, it is dropped and the
    skeleton re-solved (a view sharing fewer than ``min_points`` triangulated points
    counts as beyond the gate).  ``None`` if fewer than two views are left or two views
    share too few points.
    """
    C = len(rig)
    P = views.weight[0].shape[1]
    members = np.array(members)
    while (members >= 0).sum() >= 2:
        uv = np.full((C, 1, P, 2), np.nan)
        w = np.zeros((C, 1, P))
        used = np.flatnonzero(members >= 0)
        for c in used:
            uv[c, 0], w[c, 0] = views.uv[c][members[c]], views.weight[c][members[c]]
        X = _triangulate(rig, uv, w)[0]
        w = w[:, 0]
        err = np.full(C, -np.inf)
        for c in used:
            d = np.linalg.norm(rig[c].project(X) - views.uv[c][members[c]], axis=-1)
            err[c] = masked_median(d[None], (np.isfinite(d) & (w[c] > 0))[None], min_points)[0]
        worst = int(np.argmax(err))
        if len(used) == 2 and not np.isfinite(err[worst]):
            return None                        # too few points in common to check
        if err[worst] <= max_reprojection_px or len(used) == 2:
            epi = np.array([epipolar_costs(views.ideal[i][members[i]][None], w[i][None],
                                           views.ideal[j][members[j]][None], w[j][None],
                                           F[i, j], min_points)[0, 0]
                            for i, j in combinations(used, 2)])
            epi = float(epi[np.isfinite(epi)].mean()) if np.isfinite(epi).any() else np.nan
            return Cluster(members, X, epi, float(np.median(err[used])))
        members[worst] = -1
    return None


def associate_frame(rig: CameraRig, F: dict, views: FrameViews, free: list[np.ndarray], *,
                    max_epipolar_px: float, max_reprojection_px: float,
                    min_points: int) -> list[Cluster]:
    """Group one frame's free detections into people seen by two or more cameras.

    Every pair of free detections of two cameras within ``max_epipolar_px`` proposes a
    skeleton (triangulated from the pair); its support is the number of cameras with a
    free detection within ``max_reprojection_px`` (median over points) of its
    reprojection.  The best-supported proposal (ties: smallest mean error) takes its
    detections (see :func:`build_cluster`), and so on until no proposal is left.
    ``free`` (cameras × ``(people,)`` booleans) is updated in place.
    """
    C = len(rig)
    P = views.weight[0].shape[1]
    cand = []
    for i, j in combinations(range(C), 2):
        if not free[i].any() or not free[j].any():
            continue
        E = epipolar_costs(views.ideal[i], views.weight[i], views.ideal[j], views.weight[j],
                           F[i, j], min_points)
        E[~free[i]] = np.inf
        E[:, ~free[j]] = np.inf
        for a, b in zip(*np.nonzero(E < max_epipolar_px), strict=True):
            cand.append((i, int(a), j, int(b)))
    if not cand:
        return []
    K = len(cand)
    uv = np.full((C, K, P, 2), np.nan)
    w = np.zeros((C, K, P))
    for k, (i, a, j, b) in enumerate(cand):
        uv[i, k], w[i, k] = views.uv[i][a], views.weight[i][a]
        uv[j, k], w[j, k] = views.uv[j][b], views.weight[j][b]
    X = _triangulate(rig, uv, w)
    err = reprojection_costs(rig, views, X, min_points)               # C × (K, n_c)
    own = np.array([[c in (i, j) for c in range(C)] for i, _, j, _ in cand])   # (K, C)
    own_det = np.array([[a if c == i else b if c == j else 0 for c in range(C)]
                        for i, a, j, b in cand])
    rows = np.arange(K)
    alive = np.ones(K, dtype=bool)
    clusters = []
    while alive.any():
        best = np.full((K, C), np.inf)
        pick = np.full((K, C), -1)
        for c in range(C):
            if len(free[c]) == 0:
                continue
            e = np.where(free[c][None], err[c], np.inf)
            pick[:, c] = np.where(own[:, c], own_det[:, c], np.argmin(e, axis=1))
            best[:, c] = err[c][rows, pick[:, c]]
        hit = (best < max_reprojection_px) | own
        support = hit.sum(axis=1)
        with np.errstate(invalid="ignore"):
            mean_err = np.where(hit & np.isfinite(best), best, 0.0).sum(axis=1) / support
        score = support - np.minimum(mean_err, max_reprojection_px) / (2 * max_reprojection_px)
        k = int(np.argmax(np.where(alive, score, -np.inf)))
        alive[k] = False
        cl = build_cluster(rig, F, views, np.where(hit[k], pick[k], -1),
                           max_reprojection_px=max_reprojection_px, min_points=min_points)
        if cl is None:
            continue
        for c in np.flatnonzero(cl.members >= 0):
            free[c][cl.members[c]] = False
        alive &= np.array([free[i][a] and free[j][b] for i, a, j, b in cand])
        clusters.append(cl)
    return clusters
