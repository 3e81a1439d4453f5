"""Multi-camera triangulation: batched DLT, outlier-camera rejection, 3D covariance.

Every point of every frame is solved at once.  The linear (DLT) system of a point seen
by cameras ``c`` at undistorted normalised image coordinates ``(x_c, y_c)`` stacks two
rows per camera (Hartley & Zisserman, *Multiple View Geometry*, §12.2)::

    (x_c P_c³ − P_c¹) X = 0,   (y_c P_c³ − P_c²) X = 0,     P_c = [R_c | t_c]

and ``X = (X₁, X₂, X₃, 1)`` minimises ``Xᵀ M X`` with ``M = Σ_c w_c (a_c1 a_c1ᵀ +
a_c2 a_c2ᵀ)`` the weighted normal matrix: for all points at once, ``M`` by four matrix
products and the 3 × 3 normal equations by Cramer's rule.  That is several times faster
than the eigenvector of a batched ``numpy.linalg.eigh`` of ``M`` or a batched SVD of the
``(N, 2C, 4)`` systems, at the same accuracy (``bench/triangulation_speed.py``).

A row's residual is the depth ``z_c`` times the normalised image error, so a second
pass re-weights the rows by ``f_c² / z_c²`` (the iterative linear method of Hartley &
Sturm 1997): the algebraic cost then equals the pixel reprojection cost to first order,
and the estimate is the linearised maximum-likelihood one whose covariance
:func:`triangulate` reports.

Seed 002 §5.4 triangulates a calibrated stereo pair with Bouguet's
``stereo_triangulation``; :func:`stereo_triangulation` keeps that function's signature
and outputs on top of :func:`triangulate`.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from gaitscope.data.camera import Camera, CameraRig
from gaitscope.data.keypoints import Keypoints2D
from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput

__all__ = ["Triangulation", "triangulate", "stereo_triangulation"]

_SOURCE = "camera.triangulate"


@dataclass(frozen=True, eq=False)
class Triangulation:
    """The result of :func:`triangulate`.

    Parameters
    ----------
    motion
        Triangulated points ``(frames, points, 3)`` in the rig's world frame (metres,
        ``frame="world"``); NaN where fewer than ``min_cameras`` views were usable.
    reprojection_px
        ``(frames, points)``: RMS over the cameras used of the pixel distance between
        the detection and the projection (with lens distortion) of the solution.
    n_cameras
        ``(frames, points)``: number of cameras used (0 where the point is NaN).
    cameras_used
        ``(cameras, frames, points)`` booleans: which views entered the solution.
    covariance_m2
        ``(frames, points, 3, 3)``: covariance of the position in m², propagated from
        the pixel noise ``noise_px`` through the linearised projections.
    """

    motion: Motion
    reprojection_px: np.ndarray
    n_cameras: np.ndarray
    cameras_used: np.ndarray
    covariance_m2: np.ndarray


# -- linear algebra ----------------------------------------------------------------------
def _normalised_cameras(rig: CameraRig) -> tuple[np.ndarray, np.ndarray, float]:
    """``[R | t]`` of every camera in a centred, scaled world: ``(C, 3, 4)``, centre, scale.

    ``X = scale · X' + centre`` with the centre at the mean optical centre and the scale
    the RMS distance of the optical centres from it, which keeps the 4×4 systems well
    conditioned whatever the length unit.
    """
    centres = np.stack([c.center for c in rig])
    c0 = centres.mean(axis=0)
    s = float(np.sqrt(((centres - c0) ** 2).sum(axis=1).mean()))
    s = s if s > 0 else 1.0
    P = np.stack([np.hstack([s * c.R, (c.R @ c0 + c.t)[:, None]]) for c in rig])
    return P, c0, s


def _normal_matrices(xn: np.ndarray, P: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``M = Σ_c w_c (a_c1 a_c1ᵀ + a_c2 a_c2ᵀ)`` of every point, ``(N, 4, 4)``.

    With ``a_c1 = x_c p₃ − p₁`` and ``a_c2 = y_c p₃ − p₂`` (``p_i`` the rows of ``P_c``),
    ``M`` is a sum of four fixed per-camera ``4 × 4`` matrices with per-point
    coefficients; ``xn (C, N, 2)`` (NaN where ``w = 0``), ``P (C, 3, 4)``, ``w (C, N)``.
    The sum is one ``einsum`` (no BLAS call: multithreaded BLAS on these thin products
    is slower than a plain loop, and much slower on a loaded machine).
    """
    x, y = np.nan_to_num(xn[..., 0]), np.nan_to_num(xn[..., 1])
    p1, p2, p3 = P[:, 0], P[:, 1], P[:, 2]

    def outer(a, b):
        return (a[:, :, None] * b[:, None, :]).reshape(len(P), 16)

    coef = np.stack([w * (x * x + y * y), -w * x, -w * y, w])                 # (4, C, N)
    Q = np.stack([outer(p3, p3), outer(p1, p3) + outer(p3, p1),
                  outer(p2, p3) + outer(p3, p2), outer(p1, p1) + outer(p2, p2)])  # (4, C, 16)
    return np.einsum("tcn,tck->nk", coef, Q).reshape(-1, 4, 4)


def _inverse3(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Adjugate ``(N, 3, 3)`` and determinant ``(N,)`` of symmetric ``S (N, 3, 3)``.

    Closed form, elementwise over ``N``: LAPACK's per-matrix overhead dominates
    ``numpy.linalg.inv`` / ``solve`` for millions of 3 × 3 systems.
    """
    a, b, c = S[:, 0, 0], S[:, 0, 1], S[:, 0, 2]
    d, e, f = S[:, 1, 1], S[:, 1, 2], S[:, 2, 2]
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    adj = np.stack([np.stack([c00, c01, c02], -1), np.stack([c01, c11, c12], -1),
                    np.stack([c02, c12, c22], -1)], axis=1)
    return adj, a * c00 + b * c01 + c * c02


def _solve_normal(M: np.ndarray) -> np.ndarray:
    """Minimiser ``(N, 3)`` of ``(X, 1) M (X, 1)ᵀ``: ``M₃₃ X = −m₄`` by Cramer's rule.

    The inhomogeneous form of the DLT (``X₄ = 1``), exact for noiseless views and, once
    the rows are divided by the depths, the linear least-squares step of the
    reprojection cost (Hartley & Sturm 1997, "Iterative-LS").  NaN where ``M₃₃`` is
    (nearly) singular: fewer than two usable views or rays that are parallel.
    """
    adj, det = _inverse3(M[:, :3, :3])
    scale = np.trace(M[:, :3, :3], axis1=1, axis2=2) ** 3
    with np.errstate(divide="ignore", invalid="ignore"):
        X = np.einsum("nij,nj->ni", adj, -M[:, :3, 3]) / det[:, None]
    X[~(np.abs(det) > 1e-12 * scale)] = np.nan
    return X


def _solve(xn: np.ndarray, P: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Weighted two-pass DLT: normalised-world points ``(N, 3)``, NaN if degenerate.

    ``w (C, N)`` are the squared row weights (0 for a view not used), already holding
    ``f_c²``; the second pass divides them by the squared depths of the first solution.
    """
    X = _solve_normal(_normal_matrices(xn, P, w))
    depth = np.einsum("ci,ni->cn", P[:, 2, :3], X) + P[:, 2, 3:4]
    with np.errstate(divide="ignore", invalid="ignore"):
        w2 = np.where(w > 0, w / depth ** 2, 0.0)
    X2 = _solve_normal(_normal_matrices(xn, P, np.where(np.isfinite(w2), w2, w)))
    return np.where(np.isfinite(X2), X2, X)


def _errors(X: np.ndarray, uv: np.ndarray, rig: CameraRig) -> np.ndarray:
    """Pixel reprojection distances ``(C, N)`` of world points ``X (N, 3)``."""
    return np.linalg.norm(rig.project(X) - uv, axis=-1)


# -- outlier rejection ---------------------------------------------------------------------
def _consensus(xn, P, w, to_world, uv, rig, threshold, min_cameras):
    """Views agreeing with the best camera pair of each point: ``(C, N)`` booleans.

    Every pair of cameras (exhaustive RANSAC, deterministic) proposes a point; the pair
    with the most views within ``threshold`` px wins, ties going to the smaller mean
    error.  Points where no pair reaches ``min_cameras`` inliers keep all their views.
    """
    seen = w > 0
    n = seen.shape[1]
    best_count = np.zeros(n, dtype=int)
    best_err = np.full(n, np.inf)
    best = seen.copy()
    for i, j in combinations(range(seen.shape[0]), 2):
        pair = np.zeros_like(w)
        pair[[i, j]] = w[[i, j]]
        ok = seen[i] & seen[j]
        if not ok.any():
            continue
        X = to_world(_solve(xn[:, ok], P, pair[:, ok]))
        err = _errors(X, uv[:, ok], rig)
        inl = seen[:, ok] & (err < threshold)
        count = inl.sum(axis=0)
        with np.errstate(invalid="ignore"):
            mean = np.where(inl, err, 0.0).sum(axis=0) / np.maximum(count, 1)
        idx = np.flatnonzero(ok)
        better = (count > best_count[idx]) | ((count == best_count[idx]) & (mean < best_err[idx]))
        better &= count >= min_cameras
        best_count[idx[better]] = count[better]
        best_err[idx[better]] = mean[better]
        best[:, idx[better]] = inl[:, better]
    return best


def _gate(X, used, xn, P, w, to_world, uv, rig, threshold, min_cameras):
    """Drop each point's worst view while its error exceeds ``threshold`` (in place)."""
    for _ in range(used.shape[0]):
        err = np.where(used, _errors(X, uv, rig), -np.inf)
        worst = np.argmax(err, axis=0)
        cols = np.arange(used.shape[1])
        bad = (err[worst, cols] > threshold) & (used.sum(axis=0) > min_cameras)
        if not bad.any():
            break
        used[worst[bad], cols[bad]] = False
        X[bad] = to_world(_solve(xn[:, bad], P, np.where(used[:, bad], w[:, bad], 0.0)))
    return X


# -- covariance ------------------------------------------------------------------------------
def _jacobian(cam: Camera, X: np.ndarray) -> np.ndarray:
    """``(N, 2, 3)`` derivative of ``cam.project`` (pixels per metre) at world ``X (N, 3)``.

    Chain rule through the model of :class:`~gaitscope.data.camera.Camera`: pixels ←
    ``K[:2, :2]`` ← Brown–Conrady distortion ← perspective division ← ``R``.
    """
    pc = cam.to_camera(X)
    with np.errstate(divide="ignore", invalid="ignore"):
        iz = 1.0 / pc[:, 2]
    x, y = pc[:, 0] * iz, pc[:, 1] * iz
    k1, k2, p1, p2, k3 = cam.dist
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    dr = k1 + r2 * (2 * k2 + 3 * k3 * r2)                                  # d radial / d r²
    D = np.stack([np.stack([radial + 2 * x * x * dr + 2 * p1 * y + 6 * p2 * x,
                            2 * x * y * dr + 2 * p1 * x + 2 * p2 * y], -1),
                  np.stack([2 * x * y * dr + 2 * p1 * x + 2 * p2 * y,
                            radial + 2 * y * y * dr + 6 * p1 * y + 2 * p2 * x], -1)], axis=1)
    zero = np.zeros_like(x)
    persp = np.stack([np.stack([iz, zero, -x * iz], -1), np.stack([zero, iz, -y * iz], -1)],
                     axis=1)                                                   # (N, 2, 3)
    return cam.K[:2, :2] @ D @ persp @ cam.R


def _covariance(X, used, weights, rig, noise_px):
    """``(N, 3, 3)`` covariance ``σ² (Σ_c w_c J_cᵀ J_c)⁻¹`` with ``J_c`` the ``(2, 3)``
    Jacobian of camera ``c``'s projection (lens included) at ``X (N, 3)``."""
    info = np.zeros((len(X), 3, 3))
    for c, cam in enumerate(rig):
        J = np.nan_to_num(_jacobian(cam, X)) * np.sqrt(np.where(used[c], weights[c], 0.0)
                                                       )[:, None, None]
        info += np.swapaxes(J, 1, 2) @ J
    adj, det = _inverse3(info)
    with np.errstate(divide="ignore", invalid="ignore"):
        cov = noise_px ** 2 * adj / det[:, None, None]
    cov[~np.isfinite(X).all(axis=1) | ~(det > 0)] = np.nan
    return cov


# -- public API --------------------------------------------------------------------------------
def _check(keypoints, rig, min_cameras, max_reprojection_px, noise_px) -> CameraRig:
    if not isinstance(keypoints, Keypoints2D):
        raise InvalidInput(f"expected Keypoints2D, got {type(keypoints).__name__}",
                           source=_SOURCE, field="keypoints")
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected CameraRig, got {type(rig).__name__}",
                           source=_SOURCE, field="rig")
    if len(rig) != keypoints.n_cameras:
        raise InvalidInput(f"keypoints have {keypoints.n_cameras} cameras, the rig {len(rig)}",
                           source=_SOURCE, field="cameras")
    if set(rig.names) == set(keypoints.camera_names):
        rig = rig.select(keypoints.camera_names)
    elif rig.names != keypoints.camera_names:
        raise InvalidInput(f"keypoints' cameras {keypoints.camera_names} are not the rig's "
                           f"{rig.names}", source=_SOURCE, field="camera_names")
    if isinstance(min_cameras, bool) or not isinstance(min_cameras, (int, np.integer)) \
            or min_cameras < 2:
        raise InvalidInput(f"expected a whole number ≥ 2, got {min_cameras!r}",
                           source=_SOURCE, field="min_cameras")
    if max_reprojection_px is not None and not (np.isfinite(max_reprojection_px)
                                                and max_reprojection_px > 0):
        raise InvalidInput(f"expected None or a number > 0, got {max_reprojection_px!r}",
                           source=_SOURCE, field="max_reprojection_px")
    if not (np.isfinite(noise_px) and noise_px > 0):
        raise InvalidInput(f"expected a number > 0, got {noise_px!r}",
                           source=_SOURCE, field="noise_px")
    return rig


def triangulate(keypoints: Keypoints2D, rig: CameraRig, *, min_cameras: int = 2,
                confidence_weighting: bool = True, max_reprojection_px: float | None = None,
                noise_px: float = 1.0) -> Triangulation:
    """Triangulate 2D keypoints seen by a calibrated rig into 3D trajectories.

    Parameters
    ----------
    keypoints
        ``xy`` ``(cameras, frames, points, 2)`` pixels, NaN where not detected, and
        ``confidence`` ``(cameras, frames, points)``.  Cameras are matched to the rig by
        name (same order if the names differ only in order).
    rig
        The calibrated cameras (lens distortion is removed before the DLT).
    min_cameras
        Points with fewer usable views (≥ 2) are NaN.
    confidence_weighting
        Weight each view by its confidence (as an inverse variance: the squared DLT row
        weights and the covariance weights are proportional to it); views of confidence
        0 are dropped.  Otherwise every detected view counts equally.
    max_reprojection_px
        Outlier-camera rejection, off when ``None``.  With three or more cameras the
        views are first chosen by consensus over every camera pair (the pair with the
        most views reprojecting within this many pixels); then, for every point, the
        view with the largest reprojection error is dropped and the point re-solved
        while that error exceeds the threshold and more than ``min_cameras`` views
        remain.  An error along the epipolar lines of the remaining views cannot be
        seen: a two-view point is never repaired, nor a three-view one whose bad view is
        off along the epipolar lines of both pairs it forms.
    noise_px
        Standard deviation of the detection noise per image coordinate, in pixels, of
        a view of confidence 1; scales ``covariance_m2``.

    Returns
    -------
    Triangulation
        ``motion`` ``(frames, points, 3)`` in the world frame, ``reprojection_px`` and
        ``n_cameras`` ``(frames, points)``, ``cameras_used`` ``(cameras, frames,
        points)``, ``covariance_m2`` ``(frames, points, 3, 3)``.

    Raises
    ------
    InvalidInput
        Naming the field: ``keypoints``, ``rig``, ``cameras`` (count mismatch),
        ``camera_names``, ``min_cameras``, ``max_reprojection_px`` or ``noise_px``.
    """
    rig = _check(keypoints, rig, min_cameras, max_reprojection_px, noise_px)
    C, F, N = keypoints.xy.shape[:3]
    uv = keypoints.xy.reshape(C, F * N, 2)
    conf = keypoints.confidence.reshape(C, F * N)
    xn = np.stack([cam.undistort_points(uv[c]) for c, cam in enumerate(rig)])
    seen = np.isfinite(xn).all(axis=-1)
    if confidence_weighting:
        weights = np.where(seen & (np.nan_to_num(conf) > 0), np.nan_to_num(conf), 0.0)
    else:
        weights = seen.astype(float)
    focal2 = np.array([c.K[0, 0] * c.K[1, 1] for c in rig])[:, None]
    w = weights * focal2

    P, c0, s = _normalised_cameras(rig)

    def to_world(Xn: np.ndarray) -> np.ndarray:
        return s * Xn + c0

    used = w > 0
    if max_reprojection_px is not None and C >= 3:
        used = _consensus(xn, P, w, to_world, uv, rig, max_reprojection_px, min_cameras)
    X = to_world(_solve(xn, P, np.where(used, w, 0.0)))
    if max_reprojection_px is not None:
        X = _gate(X, used, xn, P, w, to_world, uv, rig, max_reprojection_px, min_cameras)

    n_used = used.sum(axis=0)
    X[n_used < min_cameras] = np.nan
    used &= np.isfinite(X).all(axis=1)
    n_used = used.sum(axis=0)
    err = _errors(X, uv, rig)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(np.where(used, err ** 2, 0.0).sum(axis=0) / n_used)
    rms[n_used == 0] = np.nan
    cov = _covariance(X, used, weights, rig, float(noise_px))

    motion = Motion(X.reshape(F, N, 3), keypoints.names, keypoints.rate_hz, "world",
                    keypoints.t0_s)
    return Triangulation(motion, rms.reshape(F, N), n_used.reshape(F, N),
                         used.reshape(C, F, N), cov.reshape(F, N, 3, 3))


def stereo_triangulation(xL: np.ndarray, xR: np.ndarray, om: np.ndarray, T: np.ndarray,
                         fc_left: np.ndarray, cc_left: np.ndarray, kc_left: np.ndarray,
                         alpha_c_left: float, fc_right: np.ndarray, cc_right: np.ndarray,
                         kc_right: np.ndarray, alpha_c_right: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Bouguet's ``stereo_triangulation`` (seed 002 §5.4), computed by :func:`triangulate`.

    Parameters
    ----------
    xL, xR
        ``(2, N)`` pixel coordinates in the left and right images (``[0, 0]`` the centre
        of the upper-left pixel); NaN columns give NaN points.
    om, T
        ``(3,)`` rotation vector and translation of the stereo calibration:
        ``X_R = rodrigues(om) · X_L + T`` (seed 002 §5.2.2), ``T`` in any length unit.
    fc_left, cc_left, kc_left, alpha_c_left
        Left intrinsics: focal lengths ``(2,)`` and principal point ``(2,)`` in pixels,
        distortion ``(5,)`` (or 4), skew coefficient; ``K = [[fc1, alpha_c·fc1, cc1],
        [0, fc2, cc2], [0, 0, 1]]`` (seed 002 eq. (5.1)).
    fc_right, cc_right, kc_right, alpha_c_right
        The same for the right camera.

    Returns
    -------
    XL, XR
        ``(3, N)`` coordinates of the points in the left and right camera frames, in
        the unit of ``T``; ``XR = rodrigues(om) · XL + T``.

    Notes
    -----
    Bouguet intersects the two rays at their midpoint; this uses the weighted DLT of
    :func:`triangulate` (the same result for exact projections; with noise the two
    differ by much less than either's error).
    """
    def camera(name, fc, cc, kc, alpha, om_, t):
        fc, cc = (np.asarray(v, dtype=float).reshape(-1) for v in (fc, cc))
        if fc.shape != (2,) or cc.shape != (2,):
            raise InvalidInput("expected 2 values each", source="stereo_triangulation",
                               field=f"fc_{name}, cc_{name}")
        K = np.array([[fc[0], float(alpha) * fc[0], cc[0]], [0.0, fc[1], cc[1]],
                      [0.0, 0.0, 1.0]])
        size = (max(1, int(np.ceil(2 * cc[0] + 1))), max(1, int(np.ceil(2 * cc[1] + 1))))
        return Camera.from_rvec(name, size, K, np.asarray(kc, dtype=float), om_, t)

    xL, xR = (np.asarray(x, dtype=float) for x in (xL, xR))
    if xL.ndim != 2 or xL.shape[0] != 2 or xR.shape != xL.shape:
        raise InvalidInput(f"expected two (2, N) arrays, got {xL.shape} and {xR.shape}",
                           source="stereo_triangulation", field="xL, xR")
    left = camera("left", fc_left, cc_left, kc_left, alpha_c_left, np.zeros(3), np.zeros(3))
    right = camera("right", fc_right, cc_right, kc_right, alpha_c_right, om, T)
    xy = np.stack([xL.T, xR.T])[:, None]                                   # (2, 1, N, 2)
    kp = Keypoints2D(xy, np.ones(xy.shape[:3]), tuple(f"p{i}" for i in range(xL.shape[1])),
                     1.0, ("left", "right"))
    XL = triangulate(kp, CameraRig((left, right))).motion.positions[0]      # (N, 3)
    XR = right.to_camera(XL)
    return XL.T, XR.T
