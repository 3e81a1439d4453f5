"""Outlier views of :func:`gaitscope.camera.triangulate.triangulate` (private).

A point seen by ``k`` views has ``2k − 3`` redundant image coordinates.  With Gaussian
detection noise of standard deviation ``σ / √conf_c`` per coordinate in view ``c``, the
weighted sum of its squared pixel residuals ``S = Σ_c conf_c |r_c|²`` is, to first
order, ``σ²`` times a χ² variable with ``2k − 3`` degrees of freedom (Hartley &
Zisserman, *Multiple View Geometry*, §5.1.3).  Hence:

- the **noise scale** ``σ²`` of each keypoint is the median over the frames of
  ``S / m(2k − 3)``, ``m`` the median of that χ² (each point's ratio has median ``σ²``
  whatever its ``k``, so the pooled median does too), over the points whose views all
  lie within the pixel cap: a minority of outliers then moves it little, and a camera
  wrong in every frame not at all (the cap is assumed several noise scales wide, so
  that it truncates the clean residuals negligibly);
- a point's views are **consistent** when ``S ≤ σ² q(2k − 3)``, ``q`` the χ² quantile
  of the chosen tail, and no view is beyond the pixel cap.  Where the cap is narrower
  than ``sd`` noise scales (``sd`` the tail in standard deviations) it would cut into
  the clean residuals: that keypoint's scale is then measured on all its points and
  its cap widened to ``sd · σ`` (the detections are noisier than the cap assumes);
- an inconsistent point with more than ``min_cameras`` views is re-solved without each
  of its views in turn (**leave one out**); the exclusion with the smallest ``S`` wins,
  and the search repeats on the remaining views while they are still inconsistent;
- the point is **withheld** (NaN) when no subset of at least ``min_cameras`` views is
  consistent, or, for a point of three views, when the runner-up exclusion is
  consistent too and explains the data almost as well (``ΔS < σ² · sd²``, a likelihood
  ratio below ``exp(sd² / 2)``): its views then cannot say which one is wrong (with
  four views or more the best exclusion is kept, the three or more views left
  agreeing; see :func:`_best_deletion`).  A two-view point is never repaired: one
  error moves the point along the epipolar plane and only its component across the
  epipolar lines shows in ``S``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from itertools import combinations

import numpy as np

from gaitscope.camera import _triangulate_kernels as _k

# Assumed floor of the noise scale: below any detector's precision, it keeps the test
# finite on exact (simulated) projections.
_MIN_NOISE_PX = 0.01
# A keypoint with fewer usable frames takes the scale pooled over all keypoints.
_MIN_SCALE_POINTS = 20


@lru_cache(maxsize=32)
def chi2_tables(n_cameras: int, sd: float) -> tuple[np.ndarray, np.ndarray]:
    """Median and upper quantile of χ² with ``2k − 3`` degrees of freedom, indexed by
    the number of views ``k = 0 … n_cameras`` (``(n_cameras + 1,)`` each, NaN below
    two views); the quantile's tail is the two-sided normal tail beyond ``sd``."""
    from scipy.special import chdtri  # slow to import: on use

    dof = 2.0 * np.arange(n_cameras + 1) - 3.0
    ok = dof >= 1
    med, q = np.full(dof.shape, np.nan), np.full(dof.shape, np.nan)
    med[ok] = chdtri(dof[ok], 0.5)
    q[ok] = chdtri(dof[ok], math.erfc(sd / math.sqrt(2.0)))
    return med, q


def weighted_ssr(e2: np.ndarray, weights: np.ndarray, used: np.ndarray):
    """``S`` ``(N,)`` and the largest squared residual ``(N,)`` over the views ``used``,
    from squared pixel residuals ``e2`` and confidences ``weights`` ``(C, N)``."""
    s = np.where(used, weights * e2, 0.0).sum(axis=0)
    worst = np.where(used, e2, 0.0).max(axis=0)
    return s, worst


def noise_scale2(ssr: np.ndarray, k: np.ndarray, med: np.ndarray, n_points: int,
                 fallback2: float) -> np.ndarray:
    """Robust ``σ²`` per keypoint ``(points,)`` in px², from ``S`` and the view counts
    ``k`` ``(frames · points,)`` (points with fewer than two views, or NaN ``S``, do not
    count); ``fallback2`` for every keypoint if no point counts."""
    with np.errstate(invalid="ignore"):
        ratio = (ssr / med[k]).reshape(-1, n_points)                  # (frames, points)
    valid = np.isfinite(ratio)
    if not valid.any():
        return np.full(n_points, max(fallback2, _MIN_NOISE_PX ** 2))
    count = valid.sum(axis=0)
    r = np.sort(np.where(valid, ratio, np.inf), axis=0)
    cols = np.arange(n_points)
    lo, hi = r[np.maximum(count - 1, 0) // 2, cols], r[count // 2, cols]
    with np.errstate(invalid="ignore"):
        s2 = np.where(count >= _MIN_SCALE_POINTS, 0.5 * (lo + hi), np.median(ratio[valid]))
    return np.maximum(s2, _MIN_NOISE_PX ** 2)


def _leave_out(ra, x, y, metric, weights, used, r, s2, q, max_e2, margin):
    """Every point ``(C, m)`` re-solved without each combination of ``r`` of its views
    ``used`` (those points with more than ``r + 1`` views).

    Returns the views of the best subset ``(C, m)``, its solution ``(3, m)`` and
    information ``(6, m)`` (:func:`~._triangulate_kernels.solve`), whether it is
    consistent ``(m,)`` and whether it is ambiguous ``(m,)``: the runner-up is
    consistent too and its ``S`` within ``margin · σ²`` of the best.  A point without
    a subset to try is neither.
    """
    C, m = used.shape
    out = np.zeros((C, m), dtype=bool)
    combos = np.array(list(combinations(range(C), r)))                 # (J, r)
    drop = np.zeros((len(combos), C), dtype=bool)
    drop[np.arange(len(combos))[:, None], combos] = True
    k = used.sum(axis=0)
    eligible = used[combos].all(axis=1) & (k > r + 1)                   # (J, m)
    j, pt = np.nonzero(eligible)                                        # the candidates
    if not len(pt):
        return (out, np.full((3, m), np.nan), np.full((6, m), np.nan), np.zeros(m, bool),
                np.zeros(m, bool))
    keep = used[:, pt] & ~drop[j].T
    xs, ys, ws = x[:, pt], y[:, pt], np.where(keep, weights[:, pt], 0.0)
    ms = _columns(metric, pt)
    X, info = _k.solve(ra, xs, ys, ws, ms)
    ssr, worst = weighted_ssr(_k.residuals(ra, X, xs, ys, ms), ws, keep)
    with np.errstate(invalid="ignore"):
        ok = (ssr <= s2[pt] * q[k[pt] - r]) & (worst <= max_e2[pt])
    S = np.full(eligible.shape, np.inf)
    S[j, pt] = np.where(np.isfinite(ssr), ssr, np.inf)
    at = np.zeros(eligible.shape, dtype=int)
    at[j, pt] = np.arange(len(pt))
    cols = np.arange(m)
    best = np.argmin(S, axis=0)
    S1 = S[best, cols]
    S[best, cols] = np.inf
    second = np.argmin(S, axis=0)
    S2 = S[second, cols]
    first = at[best, cols]
    found = np.isfinite(S1)
    best_ok = found & ok[first]
    with np.errstate(invalid="ignore"):
        ambiguous = best_ok & np.isfinite(S2) & ok[at[second, cols]] & \
            (S2 - S1 < margin * s2)
    out[:, found] = keep[:, first[found]]
    return out, X[:, first], info[:, first], best_ok, ambiguous


def _columns(metric, cols):
    """The columns ``cols`` of a pixel metric (planes, or per-camera columns as is)."""
    return tuple(b if b.shape[1] == 1 else b[:, cols] for b in metric)


def deletion_gain(ra, X, x, y, metric, weights, used, info):
    """The drop of ``S`` when each view is left out, ``(C, m)`` (−inf for views not used).

    For weighted least squares, leaving out the rows of view ``c`` (weight ``W_c``,
    design ``N_c``, residual ``ρ_c``) lowers the weighted sum of squares by
    ``ρ_cᵀ (W_c⁻¹ − N_c M⁻¹ N_cᵀ)⁻¹ ρ_c`` (Cook & Weisberg 1982, *Residuals and
    Influence in Regression*, §4.2), ``M`` the normal matrix: every exclusion is
    scored without re-solving.  Here ``N_c`` are the two DLT rows of the view (their
    first three columns), ``ρ_c`` their algebraic residual ``z_c (x_c − m_c)``,
    ``W_c = conf_c B_c / z_c²`` and ``M`` the information ``info (6, m)`` of the second
    DLT pass at ``X (3, m)``; the depths are those of ``X``, so the score is exact to
    first order in the change of depth.
    """
    C, m = used.shape
    P = ra.P
    pc = _k.matmul(ra.P3, X).reshape(C, 3, m)
    pc += ra.Pt
    z = pc[:, 2]
    rx = x * z - pc[:, 0]
    ry = y * z - pc[:, 1]
    a, b, c, d, e, f = info
    with np.errstate(divide="ignore", invalid="ignore"):
        adj = (d * f - e * e, c * e - b * f, b * e - c * d, a * f - c * c, b * c - a * e,
               a * d - b * b)
        inv = 1.0 / (a * adj[0] + b * adj[1] + c * adj[2])
        m00, m01, m02, m11, m12, m22 = (t * inv for t in adj)
        Mi = ((m00, m01, m02), (m01, m11, m12), (m02, m12, m22))
        n1 = [x * P[:, 2, j:j + 1] - P[:, 0, j:j + 1] for j in range(3)]
        n2 = [y * P[:, 2, j:j + 1] - P[:, 1, j:j + 1] for j in range(3)]
        g1 = [Mi[j][0] * n1[0] + Mi[j][1] * n1[1] + Mi[j][2] * n1[2] for j in range(3)]
        g2 = [Mi[j][0] * n2[0] + Mi[j][1] * n2[1] + Mi[j][2] * n2[2] for j in range(3)]
        h11 = n1[0] * g1[0] + n1[1] * g1[1] + n1[2] * g1[2]
        h12 = n1[0] * g2[0] + n1[1] * g2[1] + n1[2] * g2[2]
        h22 = n2[0] * g2[0] + n2[1] * g2[1] + n2[2] * g2[2]
        v = weights / (z * z)
        b11, b12, b22 = metric
        w11, w12, w22 = v * b11, v * b12, v * b22
        dw = w11 * w22 - w12 * w12
        d11, d12, d22 = w22 / dw - h11, -w12 / dw - h12, w11 / dw - h22
        gain = (rx * rx * d22 - 2.0 * rx * ry * d12 + ry * ry * d11) / (d11 * d22 - d12 * d12)
    return np.where(used & np.isfinite(gain), gain, -np.inf)


def _best_deletion(ra, x, y, metric, weights, used, X, info, s2, q, max_e2):
    """The points ``(C, m)`` re-solved without the view whose deletion lowers ``S`` most
    (:func:`deletion_gain`): the views left ``(C, m)``, the solution ``(3, m)`` and its
    information ``(6, m)``, and whether it is consistent ``(m,)``.

    No ambiguity test here: the views left are three or more and agree; a runner-up
    deletion that would agree too means the point was only marginally inconsistent, and
    its estimate is assumed to lie within the noise of this one.
    """
    m = used.shape[1]
    gain = deletion_gain(ra, X, x, y, metric, weights, used, info)
    keep = used.copy()
    keep[np.argmax(gain, axis=0), np.arange(m)] = False
    w = np.where(keep, weights, 0.0)
    X, info = _k.solve(ra, x, y, w, metric)
    s, worst = weighted_ssr(_k.residuals(ra, X, x, y, metric), w, keep)
    with np.errstate(invalid="ignore"):
        ok = (s <= s2 * q[keep.sum(axis=0)]) & (worst <= max_e2)
    return keep, X, info, ok


def reject(ra, x, y, metric, weights, used, X, info, s2, q, max_e2, min_cameras, margin,
           ssr, worst):
    """Outlier views of the points ``(C, n)``, in place on ``used (C, n)``, ``X (3, n)``
    and ``info (6, n)``.

    ``x, y`` the undistorted detections and ``metric`` their pixel metric; ``weights``
    the confidences (0: not used); ``ssr`` and ``worst`` ``(n,)`` the weighted sum and
    the largest of the squared pixel residuals of ``X``; ``s2 (n,)`` the noise scale of
    each point, ``q`` the χ² quantiles by view count, ``max_e2 (n,)`` the squared pixel cap,
    ``margin`` the ambiguity margin in units of ``σ²``.  An inconsistent point of four
    views or more first loses the view whose deletion lowers ``S`` most (scored for
    all views at once, then re-solved: the score is exact to first order, and the
    runner-up keeps the outlier, far above the noise), kept if consistent.  Otherwise,
    and for three views (whose two-view subsets are told apart only at the noise level,
    below the score's precision), the subsets are solved from the largest down (one
    view left out, then two …), the first size with a consistent subset deciding.
    Returns the indices of the points whose views changed ``(r,)`` and the points
    withheld ``(n,)`` booleans (the caller blanks them).
    """
    k = used.sum(axis=0)
    with np.errstate(invalid="ignore"):
        fails = ~((ssr <= s2 * q[k]) & (worst <= max_e2))
    fails &= np.isfinite(X[0]) & (k >= 2)
    withheld = fails & (k <= min_cameras)
    todo = np.flatnonzero(fails & (k > min_cameras))
    four = todo[k[todo] >= 4]
    repaired = []
    if four.size:
        sub, Xb, Ib, ok = _best_deletion(
            ra, x[:, four], y[:, four], _columns(metric, four), weights[:, four],
            used[:, four], X[:, four], info[:, four], s2[four], q, max_e2[four])
        done = four[ok]
        used[:, done], X[:, done], info[:, done] = sub[:, ok], Xb[:, ok], Ib[:, ok]
        repaired.append(done)
        todo = np.setdiff1d(todo, four[ok], assume_unique=True)
    r = 1
    while todo.size:
        sub, Xb, Ib, ok, ambiguous = _leave_out(
            ra, x[:, todo], y[:, todo], _columns(metric, todo), weights[:, todo],
            used[:, todo], r, s2[todo], q, max_e2[todo], margin)
        good = ok & ~ambiguous
        done = todo[good]
        used[:, done], X[:, done], info[:, done] = sub[:, good], Xb[:, good], Ib[:, good]
        more = ~ok & (k[todo] - r > min_cameras)
        withheld[todo[~(good | more)]] = True
        repaired.append(done)
        todo = todo[more]
        r += 1
    return (np.concatenate(repaired) if repaired else todo), withheld
