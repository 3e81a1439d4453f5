"""Multi-camera triangulation: batched DLT, outlier-camera rejection, 3D covariance.

Every point of every frame is solved together.  The linear (DLT) system of a point seen
by cameras ``c`` at undistorted normalised image coordinates ``(x_c, y_c)`` stacks two
rows per camera (Hartley & Zisserman, *Multiple View Geometry*, §12.2)::

    (x_c P_c³ − P_c¹) X = 0,   (y_c P_c³ − P_c²) X = 0,     P_c = [R_c | t_c]

and ``X = (X₁, X₂, X₃, 1)`` minimises ``Xᵀ M X`` with ``M = Σ_c w_c (a_c1 a_c1ᵀ +
a_c2 a_c2ᵀ)`` the weighted normal matrix: for all points at once, ``M`` by one matrix
product (it is linear in four coefficients per view) and the 3 × 3 normal equations by
Cramer's rule.  That is several times faster than the eigenvector of a batched
``numpy.linalg.eigh`` of ``M`` or a batched SVD of the ``(N, 2C, 4)`` systems, at the
same accuracy; ``bench/triangulation_speed.py`` measures the whole call against
aniposelib and a Pose2Sim-like loop.

A row's residual is the depth ``z_c`` times the normalised image error, so a second
pass re-weights the rows by ``f_c² / z_c²`` (the iterative linear method of Hartley &
Sturm 1997): the algebraic cost then equals the pixel reprojection cost to first order,
and the estimate is the linearised maximum-likelihood one whose covariance
:func:`triangulate` reports.

The points run in blocks small enough for every temporary to stay in cache, each block
through the whole pipeline (the kernels are in :mod:`._triangulate_kernels`): lens
inversion by Newton's method, the two-pass DLT with every view, reprojection errors and
the Fisher information (lens included) in one pass.  Only the points some view of which
then reprojects beyond ``max_reprojection_px`` go through the outlier-camera search.

Seed 002 §5.4 triangulates a calibrated stereo pair with Bouguet's
``stereo_triangulation``; :func:`stereo_triangulation` keeps that function's signature
and outputs on top of :func:`triangulate`.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from gaitscope.camera import _triangulate_kernels as _k
from gaitscope.data.camera import Camera, CameraRig
from gaitscope.data.keypoints import Keypoints2D
from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput

__all__ = ["Triangulation", "triangulate", "stereo_triangulation"]

_SOURCE = "camera.triangulate"
_BLOCK = 24576          # views per block: the temporaries of a block stay in cache
_RIGS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()   # rig → its constants


def _rig_arrays(rig: CameraRig) -> _k.RigArrays:
    """The constants of ``rig``, gathered once per rig (rigs and cameras are frozen)."""
    ra = _RIGS.get(rig)
    if ra is None:
        ra = _RIGS[rig] = _k.rig_arrays(rig)
    return ra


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


# -- outlier rejection (the few points whose all-view solution fails the gate) ----------
def _consensus(ra, x, y, w, u, v, threshold, min_cameras):
    """Views agreeing with the best camera pair of each point: ``(C, n)`` booleans.

    Every pair of cameras (exhaustive RANSAC, deterministic) proposes a point; the pair
    with the most views within ``threshold`` px wins, ties going to the smaller mean
    error, then to the first pair.  Points where no pair reaches ``min_cameras`` inliers
    keep all their views.  All pairs of all points are solved in one batch.
    """
    seen = w > 0
    C, n = seen.shape
    pairs = np.array(list(combinations(range(C), 2)))                   # (K, 2)
    both = seen[pairs[:, 0]].T & seen[pairs[:, 1]].T                    # (n, K)
    p, k = np.nonzero(both)                                             # the pairs to try
    if len(p) == 0:
        return seen
    mask = np.zeros((C, len(pairs)))
    mask[pairs[:, 0], np.arange(len(pairs))] = mask[pairs[:, 1], np.arange(len(pairs))] = 1
    err = np.empty((C, len(p)))
    step = max(256, _BLOCK // C)                                        # stay in cache
    for i in range(0, len(p), step):
        pi, ki = p[i:i + step], k[i:i + step]
        err[:, i:i + step] = _k.reproject(
            ra, _k.solve(ra, x[:, pi], y[:, pi], w[:, pi] * mask[:, ki]), u[:, pi], v[:, pi])
    inl = seen[:, p] & (err < threshold)                                # (C, tries)
    count = np.full(both.shape, -1)
    count[p, k] = inl.sum(axis=0)
    mean = np.full(both.shape, np.inf)
    with np.errstate(invalid="ignore"):
        mean[p, k] = np.where(inl, err, 0.0).sum(axis=0) / np.maximum(count[p, k], 1)
    valid = count >= min_cameras
    top = np.where(valid, count, -1).max(axis=1, keepdims=True)
    mean = np.where(valid & (count == top), mean, np.inf)
    pick = np.argmax(mean == mean.min(axis=1, keepdims=True), axis=1)   # first of the best
    where = np.full(both.shape, -1)
    where[p, k] = np.arange(len(p))
    chosen = inl[:, np.maximum(where[np.arange(n), pick], 0)]
    return np.where(valid.any(axis=1), chosen, seen)


def _gate(X, used, ra, x, y, w, u, v, threshold, min_cameras):
    """Drop each point's worst view while its error exceeds ``threshold`` (in place)."""
    cols = np.arange(used.shape[1])
    for _ in range(used.shape[0]):
        err = np.where(used, _k.reproject(ra, X, u, v), -np.inf)
        worst = np.argmax(err, axis=0)
        bad = (err[worst, cols] > threshold) & (used.sum(axis=0) > min_cameras)
        if not bad.any():
            break
        used[worst[bad], cols[bad]] = False
        X[:, bad] = _k.solve(ra, x[:, bad], y[:, bad], np.where(used[:, bad], w[:, bad], 0.0))
    return X


def _repair(X, used, ra, x, y, w, u, v, threshold, min_cameras):
    """Outlier rejection of the points ``(3, n)`` whose views ``used`` do not all
    reproject within ``threshold``: consensus (three or more cameras), then gating."""
    if used.shape[0] >= 3:
        used = _consensus(ra, x, y, w, u, v, threshold, min_cameras)
        X = _k.solve(ra, x, y, np.where(used, w, 0.0))
    return _gate(X, used, ra, x, y, w, u, v, threshold, min_cameras), used


def _block(out, sl, ra, uv, conf, confidence_weighting, threshold, min_cameras, noise2):
    """Triangulate the points ``sl`` of ``uv (C, n, 2)`` into the arrays ``out``.

    Each block (``_BLOCK`` views) runs the whole pipeline while its temporaries are in
    cache: undistortion, two-pass DLT with every view, reprojection and information;
    then the outlier-camera search for the few points some view of which reprojects
    beyond ``threshold``.
    """
    u, v = np.ascontiguousarray(uv[:, sl, 0]), np.ascontiguousarray(uv[:, sl, 1])
    conf = conf[:, sl]
    x, y = _k.undistort(ra, u, v)
    seen = np.isfinite(x)
    seen &= np.isfinite(y)
    if confidence_weighting:
        weights = np.where(seen & (conf > 0), conf, 0.0)
    else:
        weights = seen.astype(float)
    hidden = ~seen
    if hidden.any():
        x[hidden] = 0.0
        y[hidden] = 0.0
    w = weights * ra.focal2
    used = w > 0
    X = _k.solve(ra, x, y, w)
    err, info = _k.reproject(ra, X, u, v, weights)
    if threshold is not None:
        fails = ~(err < threshold)
        fails &= used
        # a point with no more than min_cameras views has no view to spare
        bad = fails.any(axis=0) & np.isfinite(X[0]) & (used.sum(axis=0) > min_cameras)
        if bad.any():
            sub = (a[:, bad] for a in (x, y, w, u, v))
            Xb, ub = _repair(X[:, bad], used[:, bad], ra, *sub, threshold, min_cameras)
            X[:, bad], used[:, bad] = Xb, ub
            err[:, bad], info[:, bad] = _k.reproject(ra, Xb, u[:, bad], v[:, bad],
                                                     np.where(ub, weights[:, bad], 0.0))
    n_used = used.sum(axis=0)
    X[:, n_used < min_cameras] = np.nan
    used &= np.isfinite(X[0])
    n_used = used.sum(axis=0)
    err *= err
    err[~used] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(err.sum(axis=0) / n_used)
    rms[n_used == 0] = np.nan
    positions, rms_out, n_out, used_out, cov_out = out
    cov_out[sl] = _k.covariance(info, X, noise2)
    X *= ra.s
    X += ra.c0[:, None]
    positions[sl] = X.T
    rms_out[sl], n_out[sl], used_out[:, sl] = rms, n_used, used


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
    if rig.names == keypoints.camera_names:
        pass
    elif set(rig.names) == set(keypoints.camera_names):
        rig = rig.select(keypoints.camera_names)
    else:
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
        Outlier-camera rejection, off when ``None``.  A point all of whose views
        reproject within this many pixels of the solution from every view keeps them
        all.  For the others, with three or more cameras, the views are first chosen by
        consensus over every camera pair (the pair with the most views reprojecting
        within the threshold); then the view with the largest reprojection error is
        dropped and the point re-solved while that error exceeds the threshold and
        more than ``min_cameras`` views remain.  An error along the epipolar lines of
        the remaining views cannot be seen: a two-view point is never repaired, nor a
        three-view one whose bad view is off along the epipolar lines of both pairs it
        forms.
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
    n = F * N
    uv = keypoints.xy.reshape(C, n, 2)
    conf = keypoints.confidence.reshape(C, n)
    ra = _rig_arrays(rig)
    out = (np.empty((n, 3)), np.empty(n), np.empty(n, dtype=int), np.empty((C, n), dtype=bool),
           np.empty((n, 3, 3)))
    step = max(256, _BLOCK // C)
    for i in range(0, n, step):
        _block(out, slice(i, i + step), ra, uv, conf, confidence_weighting,
               max_reprojection_px, min_cameras, float(noise_px) ** 2)
    positions, rms, n_used, used, cov = out
    motion = Motion(positions.reshape(F, N, 3), keypoints.names, keypoints.rate_hz, "world",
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
