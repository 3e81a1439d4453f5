"""Multi-camera triangulation: batched DLT, outlier-view rejection, 3D covariance.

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
through the whole first pass (the kernels are in :mod:`._triangulate_kernels`): lens
inversion by Newton's method (which also gives the lens derivative at each detection),
the two-pass DLT with every view, the pixel residuals and the Fisher information.  The
outlier-view rejection (:mod:`._triangulate_outliers`) then measures each keypoint's
detection noise on the whole trial and re-solves only the points whose views disagree
beyond it.

Seed 002 §5.4 triangulates a calibrated stereo pair with Bouguet's
``stereo_triangulation``; :func:`stereo_triangulation` keeps that function's signature
and outputs on top of :func:`triangulate`.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from gaitscope.camera import _triangulate_kernels as _k
from gaitscope.camera import _triangulate_outliers as _o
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
        ``frame="world"``); NaN where fewer than ``min_cameras`` views were usable or
        the point was withheld.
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
    withheld
        ``(frames, points)`` booleans: points seen by enough cameras but left NaN
        because their views disagree and no subset of them can be trusted (all False
        without outlier rejection).
    noise_sd_px
        ``(points,)``: the detection noise measured on the trial for each keypoint,
        per image coordinate of a view of confidence 1, px (NaN without outlier
        rejection).
    """

    motion: Motion
    reprojection_px: np.ndarray
    n_cameras: np.ndarray
    cameras_used: np.ndarray
    covariance_m2: np.ndarray
    withheld: np.ndarray
    noise_sd_px: np.ndarray


@dataclass(eq=False)
class _Pass:
    """The first pass over all points ``n``.

    Detections ``x, y`` ``(C, n)`` and their pixel metric ``metric`` (three ``(C, n)``
    planes, or the rig's columns without a lens) are kept only for the outlier search;
    ``weights (C, n)`` the confidences (0: not used); ``X (3, n)`` the solutions
    (normalised world) and ``info (6, n)`` their information; ``ssr``, ``worst`` and
    ``sq`` ``(n,)`` the confidence-weighted sum, the largest and the sum of the squared
    pixel residuals over the views used.
    """

    x: np.ndarray | None
    y: np.ndarray | None
    metric: tuple | None
    weights: np.ndarray
    X: np.ndarray
    info: np.ndarray
    ssr: np.ndarray
    worst: np.ndarray
    sq: np.ndarray

    @classmethod
    def empty(cls, ra: _k.RigArrays, n: int, keep_views: bool) -> _Pass:
        C = ra.P.shape[0]

        def plane():
            return np.empty((C, n)) if keep_views else None

        if not keep_views:
            metric = None
        elif ra.has_lens:
            metric = (plane(), plane(), plane())
        else:
            metric = tuple(ra.KtK)
        return cls(plane(), plane(), metric, np.empty((C, n)), np.empty((3, n)),
                   np.empty((6, n)), np.empty(n), np.empty(n), np.empty(n))


def _first_pass(out: _Pass, sl: slice, ra, uv, conf, confidence_weighting) -> None:
    """Undistort, solve with every view and score the points ``sl`` of ``uv (C, n, 2)``,
    into ``out``."""
    u, v = np.ascontiguousarray(uv[:, sl, 0]), np.ascontiguousarray(uv[:, sl, 1])
    x, y, lens = _k.undistort(ra, u, v)
    seen = np.isfinite(x)
    seen &= np.isfinite(y)
    if confidence_weighting:
        c = conf[:, sl]
        weights = np.where(seen & (c > 0), c, 0.0)
    else:
        weights = seen.astype(float)
    hidden = ~seen
    if hidden.any():
        for a in (x, y) if lens is None else (x, y, *lens):
            np.copyto(a, 0.0, where=hidden)
    metric = _k.pixel_metric(ra, lens)
    X, info = _k.solve(ra, x, y, weights, metric)
    e2 = _k.residuals(ra, X, x, y, metric)
    np.copyto(e2, 0.0, where=weights <= 0)
    if out.x is not None:
        out.x[:, sl], out.y[:, sl] = x, y
        if lens is not None:
            for b, bl in zip(out.metric, metric, strict=True):
                b[:, sl] = bl
    out.weights[:, sl], out.X[:, sl], out.info[:, sl] = weights, X, info
    out.sq[sl] = e2.sum(axis=0)
    out.worst[sl] = e2.max(axis=0)
    e2 *= weights
    out.ssr[sl] = e2.sum(axis=0)


def _outliers(p: _Pass, ra, n_points, max_reprojection_px, consistency_sd, min_cameras):
    """The outlier-view search on the first pass ``p`` (in place); the views used
    ``(C, n)``, the points withheld ``(n,)`` and the noise scale ``σ (points,)`` px."""
    used = p.weights > 0
    C, n = used.shape
    med, q = _o.chi2_tables(C, float(consistency_sd))
    k = used.sum(axis=0)
    ssr = np.where(np.isfinite(p.X[0]), p.ssr, np.nan)
    max_e2, sd2 = float(max_reprojection_px) ** 2, float(consistency_sd) ** 2
    # no point within the cap: the cap is taken for consistency_sd noise scales
    s2 = _o.noise_scale2(np.where(p.worst <= max_e2, ssr, np.nan), k, med, n_points,
                         max_e2 / sd2)
    wide = max_e2 >= sd2 * s2                     # the cap truncates the noise negligibly
    if not wide.all():
        s2 = np.where(wide, s2, _o.noise_scale2(ssr, k, med, n_points, max_e2 / sd2))
    cap2 = np.tile(np.maximum(max_e2, sd2 * s2), n // n_points)
    repaired, withheld = _o.reject(ra, p.x, p.y, p.metric, p.weights, used, p.X, p.info,
                                   np.tile(s2, n // n_points), q,
                                   cap2, min_cameras, sd2, ssr, p.worst)
    if repaired.size:
        r = repaired
        e2 = _k.residuals(ra, p.X[:, r], p.x[:, r], p.y[:, r], _o._columns(p.metric, r))
        p.sq[r] = np.where(used[:, r], e2, 0.0).sum(axis=0)
    return used, withheld, np.sqrt(s2)


# -- public API --------------------------------------------------------------------------------
def _check(keypoints, rig, min_cameras, max_reprojection_px, consistency_sd,
           noise_px) -> CameraRig:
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
    if isinstance(consistency_sd, bool) or not (np.isfinite(consistency_sd)
                                                and consistency_sd > 0):
        raise InvalidInput(f"expected a number > 0, got {consistency_sd!r}",
                           source=_SOURCE, field="consistency_sd")
    if not (np.isfinite(noise_px) and noise_px > 0):
        raise InvalidInput(f"expected a number > 0, got {noise_px!r}",
                           source=_SOURCE, field="noise_px")
    return rig


def triangulate(keypoints: Keypoints2D, rig: CameraRig, *, min_cameras: int = 2,
                confidence_weighting: bool = True, max_reprojection_px: float | None = None,
                consistency_sd: float = 4.0, noise_px: float = 1.0) -> Triangulation:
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
        Outlier-view rejection, off when ``None``; otherwise no view used lies farther
        than this many pixels from the solution's projection.  The rejection also
        measures each keypoint's detection noise over the frames (robustly: the median
        of its normalised residuals, on the points within this cap) and tests a point's
        views against it (see ``consistency_sd``).  Where the detections are noisier
        than the cap allows (it is narrower than ``consistency_sd`` noise scales) that
        keypoint's noise is measured on all its points and its cap widened to
        ``consistency_sd`` noise scales.  A point whose views disagree is re-solved
        without each of them in turn, keeping the best, while more than
        ``min_cameras`` views remain; a point no subset of which agrees, or a
        three-view one whose best and runner-up exclusions explain the views about
        equally well, is withheld (NaN, ``withheld``).  A
        two-view point whose views disagree is withheld; one error along the epipolar
        lines cannot be seen by two views, nor by three whose epipolar lines run alike.
    consistency_sd
        How far the views of a point may disagree, in standard deviations of the
        measured noise: their weighted squared residuals, a χ² with ``2k − 3`` degrees
        of freedom for ``k`` views, are tested at the two-sided normal tail beyond this
        (4: 6e-5, one clean point in 16 000 re-solved).  The runner-up exclusion is
        "about equally good" within ``consistency_sd²`` in the same units (a
        likelihood ratio below ``exp(consistency_sd² / 2)``).
    noise_px
        Standard deviation of the detection noise per image coordinate, in pixels, of
        a view of confidence 1; scales ``covariance_m2``.

    Returns
    -------
    Triangulation
        ``motion`` ``(frames, points, 3)`` in the world frame, ``reprojection_px``,
        ``n_cameras`` and ``withheld`` ``(frames, points)``, ``cameras_used``
        ``(cameras, frames, points)``, ``covariance_m2`` ``(frames, points, 3, 3)``,
        ``noise_sd_px`` ``(points,)``.

    Raises
    ------
    InvalidInput
        Naming the field: ``keypoints``, ``rig``, ``cameras`` (count mismatch),
        ``camera_names``, ``min_cameras``, ``max_reprojection_px``,
        ``consistency_sd`` or ``noise_px``.

    Notes
    -----
    The pixel residuals are computed through the lens derivative at each detection,
    exact to first order in the residual (see :func:`._triangulate_kernels.residuals`).
    The noise is assumed Gaussian, independent between views and of one scale per
    keypoint over the trial (scaled by ``1 / √confidence`` per view); a keypoint seen
    in fewer than 20 frames takes the scale pooled over all keypoints.
    """
    rig = _check(keypoints, rig, min_cameras, max_reprojection_px, consistency_sd, noise_px)
    C, F, N = keypoints.xy.shape[:3]
    n = F * N
    uv = keypoints.xy.reshape(C, n, 2)
    conf = keypoints.confidence.reshape(C, n)
    ra = _rig_arrays(rig)
    reject = max_reprojection_px is not None
    p = _Pass.empty(ra, n, reject)
    step = max(256, _BLOCK // C)
    for i in range(0, n, step):
        _first_pass(p, slice(i, i + step), ra, uv, conf, confidence_weighting)
    if reject:
        used, withheld, noise_sd = _outliers(p, ra, N, max_reprojection_px, consistency_sd,
                                             min_cameras)
    else:
        used, withheld, noise_sd = p.weights > 0, np.zeros(n, dtype=bool), np.full(N, np.nan)
    X = p.X
    n_used = used.sum(axis=0)
    X[:, (n_used < min_cameras) | withheld] = np.nan
    used &= np.isfinite(X[0])
    n_used = used.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(p.sq / n_used)
    rms[n_used == 0] = np.nan
    cov = _k.covariance(p.info, X, float(noise_px) ** 2 * ra.s ** 2)
    X *= ra.s
    X += ra.c0[:, None]
    motion = Motion(X.T.reshape(F, N, 3), keypoints.names, keypoints.rate_hz, "world",
                    keypoints.t0_s)
    return Triangulation(motion, rms.reshape(F, N), n_used.reshape(F, N),
                         used.reshape(C, F, N), cov.reshape(F, N, 3, 3),
                         withheld.reshape(F, N), noise_sd)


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
