"""Batched kernels of :mod:`gaitscope.camera.triangulate` (private).

Every kernel works on ``(C, N)`` planes, one per coordinate (``u``, ``v``, ``x`` …) for
``C`` cameras and ``N`` points, with each camera's constants as ``(C, 1)`` columns that
broadcast along the points.  Separate contiguous planes instead of ``(..., 2)`` or
``(N, 4, 4)`` stacks keep every operation a single unit-stride pass, and the whole
pipeline of :func:`~gaitscope.camera.triangulate.triangulate` runs in blocks of points
small enough to stay in the processor's cache.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data.camera import CameraRig

# Newton steps below this (normalised image units) leave an error below ~1e-14: the
# convergence is quadratic, with a constant well below 1 for the lenses of practice
# (test_lens_inversion_matches_opencv: a strong lens over the whole image, to 1e-12).
_STEP_TOL = 1e-7
_MAX_NEWTON = 20


@dataclass(frozen=True, eq=False)
class RigArrays:
    """Camera constants as ``(C, 1)`` columns, and the normalised ``[R | t]``.

    ``P (C, 3, 4)`` maps the centred, scaled world ``X' = (X − c0) / s`` to camera
    coordinates (see :func:`normalised_cameras`).  ``focal2 (C, 1)`` is ``fx · fy``;
    ``Q`` and ``T`` are the maps of :func:`_dlt_map` and :func:`_rotation_map`;
    ``KtK (3, C, 1)`` the entries ``(xx, xy, yy)`` of ``K₂ᵀ K₂`` (``K₂ = K[:2, :2]``).
    The flags say whether any camera has skew, ``k3``, tangential or radial terms.
    """

    fx: np.ndarray
    fy: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    skew: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    R: np.ndarray
    P: np.ndarray
    c0: np.ndarray
    s: float
    focal2: np.ndarray
    Q: np.ndarray
    T: np.ndarray
    KtK: np.ndarray
    has_skew: bool
    has_k3: bool
    has_tangential: bool
    has_radial: bool


def normalised_cameras(rig: CameraRig) -> tuple[np.ndarray, np.ndarray, float]:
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


def rig_arrays(rig: CameraRig) -> RigArrays:
    """Gather the constants of ``rig`` into a :class:`RigArrays`."""
    K = np.stack([c.K for c in rig])
    dist = np.stack([c.dist for c in rig])

    def col(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=float).reshape(-1, 1)

    P, c0, s = normalised_cameras(rig)
    R = np.stack([c.R for c in rig])
    sk = K[:, 0, 1]
    KtK = np.stack([K[:, 0, 0] ** 2, K[:, 0, 0] * sk, sk ** 2 + K[:, 1, 1] ** 2])[:, :, None]
    return RigArrays(fx=col(K[:, 0, 0]), fy=col(K[:, 1, 1]), cx=col(K[:, 0, 2]),
                     cy=col(K[:, 1, 2]), skew=col(K[:, 0, 1]), k1=col(dist[:, 0]),
                     k2=col(dist[:, 1]), p1=col(dist[:, 2]), p2=col(dist[:, 3]),
                     k3=col(dist[:, 4]), R=R, P=P, c0=c0, s=s,
                     focal2=col(K[:, 0, 0] * K[:, 1, 1]), Q=_dlt_map(P), T=_rotation_map(R),
                     KtK=KtK, has_skew=bool((K[:, 0, 1] != 0).any()),
                     has_k3=bool((dist[:, 4] != 0).any()),
                     has_tangential=bool((dist[:, 2:4] != 0).any()),
                     has_radial=bool((dist[:, [0, 1, 4]] != 0).any()))


def take(ra: RigArrays, cams: np.ndarray) -> RigArrays:
    """The constants of the cameras ``cams`` (indices), as ``(len(cams), 1)`` columns."""
    fields = {k: getattr(ra, k)[cams] for k in ("fx", "fy", "cx", "cy", "skew", "k1", "k2",
                                                "k3", "p1", "p2", "R", "P", "focal2")}
    return RigArrays(**fields, c0=ra.c0, s=ra.s, Q=ra.Q, T=ra.T, KtK=ra.KtK[:, cams],
                     has_skew=ra.has_skew, has_k3=ra.has_k3, has_tangential=ra.has_tangential,
                     has_radial=ra.has_radial)


# upper triangle of a symmetric 3 × 3 matrix, then the last column of the 4 × 4 one
_SYM = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_DLT = _SYM + ((0, 3), (1, 3), (2, 3))


def _dlt_map(P: np.ndarray) -> np.ndarray:
    """``(9, 4 C)`` map from the row coefficients to the normal-matrix entries.

    With ``a_c1 = x_c p₃ − p₁`` and ``a_c2 = y_c p₃ − p₂`` (``p_i`` the rows of ``P_c``),
    ``M = Σ_c w_c (a_c1 a_c1ᵀ + a_c2 a_c2ᵀ)`` is linear in the four coefficients
    ``(w (x² + y²), w x, w y, w)`` of every camera; row ``k`` of the map gives the
    ``k``-th entry of ``_DLT``.
    """
    p1, p2, p3 = P[:, 0], P[:, 1], P[:, 2]
    Q = np.empty((len(_DLT), 4, len(P)))
    for k, (i, j) in enumerate(_DLT):
        Q[k, 0] = p3[:, i] * p3[:, j]
        Q[k, 1] = -(p1[:, i] * p3[:, j] + p3[:, i] * p1[:, j])
        Q[k, 2] = -(p2[:, i] * p3[:, j] + p3[:, i] * p2[:, j])
        Q[k, 3] = p1[:, i] * p1[:, j] + p2[:, i] * p2[:, j]
    return Q.reshape(len(_DLT), -1)


def _rotation_map(R: np.ndarray) -> np.ndarray:
    """``(6, 6 C)`` map from camera-frame symmetric matrices to ``Σ_c R_cᵀ H_c R_c``.

    Inputs are the ``_SYM`` entries of every ``H_c`` with entries 2 and 4 negated (the
    layout of :func:`information`); outputs the ``_SYM`` entries of the sum.
    """
    T = np.empty((6, 6, len(R)))
    for o, (i, j) in enumerate(_SYM):
        for n, (k, m) in enumerate(_SYM):
            T[o, n] = R[:, k, i] * R[:, m, j] + (R[:, m, i] * R[:, k, j] if k != m else 0.0)
    T[:, [2, 4]] *= -1.0
    return T.reshape(6, -1)


# -- lens --------------------------------------------------------------------------------
def _lens(ra: RigArrays, x: np.ndarray, y: np.ndarray, jacobian: bool):
    """Distorted ``(xd, yd)`` of normalised ``(x, y)`` ``(C, N)``, and optionally the
    ``2 × 2`` derivative ``(d11, d12, d22)`` (symmetric: ``d21 = d12``)."""
    x2, y2, xy = x * x, y * y, x * y
    r2 = x2 + y2
    if ra.has_k3:
        radial = 1.0 + r2 * (ra.k1 + r2 * (ra.k2 + r2 * ra.k3))
    else:
        radial = 1.0 + r2 * (ra.k1 + r2 * ra.k2)
    xd, yd = x * radial, y * radial
    if ra.has_tangential:
        xd += 2.0 * ra.p1 * xy + ra.p2 * (r2 + 2.0 * x2)
        yd += ra.p1 * (r2 + 2.0 * y2) + 2.0 * ra.p2 * xy
    if not jacobian:
        return xd, yd
    dr = ra.k1 + r2 * (2.0 * ra.k2 + 3.0 * ra.k3 * r2) if ra.has_k3 \
        else ra.k1 + (2.0 * ra.k2) * r2                               # d radial / d r²
    dr *= 2.0
    d11, d22, d12 = radial + x2 * dr, radial + y2 * dr, xy * dr
    if ra.has_tangential:
        d11 += 2.0 * ra.p1 * y + 6.0 * ra.p2 * x
        d12 += 2.0 * ra.p1 * x + 2.0 * ra.p2 * y
        d22 += 6.0 * ra.p1 * y + 2.0 * ra.p2 * x
    return xd, yd, d11, d12, d22


def _newton(ra: RigArrays, x, y, xd, yd):
    """One Newton step on ``distort(x, y) = (xd, yd)``, in place; the step size."""
    fx, fy, d11, d12, d22 = _lens(ra, x, y, True)
    fx -= xd
    fy -= yd
    det = d11 * d22
    det -= d12 * d12
    dx = d22 * fx
    dx -= d12 * fy
    dx /= det
    dy = d11 * fy
    dy -= d12 * fx
    dy /= det
    x -= dx
    y -= dy
    np.abs(dx, out=dx)
    np.abs(dy, out=dy)
    dx += dy
    return dx


def undistort(ra: RigArrays, u: np.ndarray, v: np.ndarray):
    """Normalised undistorted coordinates ``(x, y)`` ``(C, N)`` of pixels ``(u, v)``.

    Inverts the lens of :class:`~gaitscope.data.camera.Camera` by Newton's method from
    the two-term inverse series of the radial part (Drap & Lefèvre 2016), to an error
    below ~1e-14 (the tolerance of :meth:`Camera.undistort_points`, which iterates
    OpenCV's fixed point instead).  NaN in, NaN out; points where Newton's method does
    not converge (outside the region where the lens is invertible) are NaN.
    """
    yd = (v - ra.cy) / ra.fy
    xd = u - ra.cx
    if ra.has_skew:
        xd -= ra.skew * yd
    xd /= ra.fx
    if not (ra.has_radial or ra.has_tangential):
        return xd, yd
    q = xd * xd + yd * yd
    g = 1.0 + q * (-ra.k1 + q * (3.0 * ra.k1 * ra.k1 - ra.k2))
    x, y = xd * g, yd * g
    _newton(ra, x, y, xd, yd)
    step = _newton(ra, x, y, xd, yd)
    bad = step > _STEP_TOL
    if bad.any():                               # strong distortion: iterate where needed
        ci, ni = np.nonzero(bad)
        sub = take(ra, ci)
        xs, ys, xds, yds = (a[ci, ni][:, None] for a in (x, y, xd, yd))
        for _ in range(_MAX_NEWTON):
            step = _newton(sub, xs, ys, xds, yds)
            if not (step > _STEP_TOL).any():
                break
        ok = ~(step[:, 0] > _STEP_TOL)
        x[ci, ni] = np.where(ok, xs[:, 0], np.nan)
        y[ci, ni] = np.where(ok, ys[:, 0], np.nan)
    return x, y


# -- DLT -----------------------------------------------------------------------------------
def _cramer(M: np.ndarray) -> np.ndarray:
    """``(3, N)`` minimiser of ``(X, 1) M (X, 1)ᵀ`` from the ``_DLT`` entries ``(9, N)``.

    ``M₃₃ X = −m₄`` by Cramer's rule, elementwise; NaN where ``M₃₃`` is (nearly)
    singular: fewer than two usable views or parallel rays.
    """
    a, b, c, d, e, f, g, h, i = M
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    tr = a + d + f
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = -1.0 / det
        inv[~(np.abs(det) > 1e-12 * tr * tr * tr)] = np.nan
    X = np.empty((3, M.shape[1]))
    X[0] = (c00 * g + c01 * h + c02 * i) * inv
    X[1] = (c01 * g + c11 * h + c12 * i) * inv
    X[2] = (c02 * g + c12 * h + c22 * i) * inv
    return X


def _normal(ra: RigArrays, x, y, r2, w) -> np.ndarray:
    """The ``_DLT`` entries ``(9, N)`` of the weighted normal matrices (one GEMM)."""
    W = np.empty((4,) + w.shape)
    np.multiply(w, r2, out=W[0])
    np.multiply(w, x, out=W[1])
    np.multiply(w, y, out=W[2])
    W[3] = w
    return ra.Q @ W.reshape(-1, w.shape[1])


def depths(ra: RigArrays, X: np.ndarray) -> np.ndarray:
    """Depths ``z_c`` ``(C, N)`` of normalised-world points ``X (3, N)``."""
    return ra.P[:, 2, :3] @ X + ra.P[:, 2, 3:4]


def solve(ra: RigArrays, x, y, w) -> np.ndarray:
    """Weighted two-pass DLT: normalised-world points ``(3, N)``, NaN if degenerate.

    ``x, y (C, N)`` undistorted normalised coordinates (finite: 0 where not seen);
    ``w (C, N)`` the squared row weights (0 for a view not used), already holding
    ``f_c²``; the second pass divides them by the squared depths of the first solution
    (Hartley & Sturm 1997, "Iterative-LS").
    """
    r2 = x * x + y * y
    X = _cramer(_normal(ra, x, y, r2, w))
    z = depths(ra, X)
    with np.errstate(divide="ignore", invalid="ignore"):
        z *= z
        w2 = w / z
    bad = ~np.isfinite(w2)
    if bad.any():
        w2[bad] = w[bad]
    X2 = _cramer(_normal(ra, x, y, r2, w2))
    bad = np.isnan(X2)
    if bad.any():
        X2[bad] = X[bad]
    return X2


# -- reprojection and information -----------------------------------------------------------
def reproject(ra: RigArrays, X: np.ndarray, u, v, weights=None):
    """Pixel reprojection distances ``(C, N)`` of normalised-world ``X (3, N)``.

    With ``weights (C, N)`` (inverse variances of the views used, 0 for the others),
    also the ``(6, N)`` ``_SYM`` entries of the Fisher information ``Σ_c w_c J_cᵀ J_c``
    in pixels⁻² · metres⁻² (``J_c`` the ``(2, 3)`` derivative of camera ``c``'s
    projection, lens included, at ``X``): with ``J_c = (K₂ D_c / z_c) [I₂ | −m_c] R_c``
    (``D_c`` the lens derivative, ``m_c`` the normalised projection), ``J_cᵀ J_c`` is
    ``R_cᵀ H_c R_c`` for a camera-frame ``H_c`` built elementwise, and the rotation and
    the sum over cameras are one matrix product.
    """
    C = ra.P.shape[0]
    pc = (ra.P[:, :, :3].reshape(3 * C, 3) @ X).reshape(C, 3, -1)
    pc += ra.P[:, :, 3:]
    z = pc[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        iz = 1.0 / z
    behind = ~(z > 0)
    if behind.any():
        iz[behind] = np.nan
    x = pc[:, 0] * iz
    y = pc[:, 1] * iz
    lens = _lens(ra, x, y, weights is not None)
    xd, yd = lens[0], lens[1]
    du = ra.fx * xd
    if ra.has_skew:
        du += ra.skew * yd
    du += ra.cx
    du -= u
    dv = ra.fy * yd
    dv += ra.cy
    dv -= v
    du *= du
    dv *= dv
    du += dv
    err = np.sqrt(du, out=du)
    if weights is None:
        return err
    d11, d12, d22 = lens[2:]
    kxx, kxy, kyy = ra.KtK
    e11, e12 = kxx * d11, kxx * d12
    e21, e22 = kyy * d12, kyy * d22
    if ra.has_skew:
        e11 += kxy * d12
        e12 += kxy * d22
        e21 += kxy * d11
        e22 += kxy * d12
    wz = iz * iz
    wz *= weights
    H = np.empty((6,) + weights.shape)
    b11, b12, q1, b22, q2, h33 = H
    np.multiply(d11, e11, out=b11)
    b11 += d12 * e21
    np.multiply(d11, e12, out=b12)
    b12 += d12 * e22
    np.multiply(d12, e12, out=b22)
    b22 += d22 * e22
    b11 *= wz
    b12 *= wz
    b22 *= wz
    np.multiply(b11, x, out=q1)
    q1 += b12 * y
    np.multiply(b12, x, out=q2)
    q2 += b22 * y
    np.multiply(x, q1, out=h33)
    h33 += y * q2
    if behind.any():                            # a view behind its camera has no say
        H[:, behind] = 0.0
    return err, ra.T @ H.reshape(6 * C, -1)


def covariance(info: np.ndarray, X: np.ndarray, noise2: float) -> np.ndarray:
    """``(N, 3, 3)`` covariance ``σ² I⁻¹`` from the ``_SYM`` entries ``(6, N)`` of ``I``
    (closed-form adjugate); NaN where ``X (3, N)`` is NaN or ``I`` is not definite."""
    a, b, c, d, e, f = info
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    with np.errstate(divide="ignore", invalid="ignore"):
        k = noise2 / det
    k[~(det > 0) | np.isnan(X[0])] = np.nan
    cov = np.empty((info.shape[1], 3, 3))
    for (i, j), cij in zip(_SYM, (c00, c01, c02, c11, c12, c22), strict=True):
        np.multiply(cij, k, out=cov[:, i, j])
        if i != j:
            cov[:, j, i] = cov[:, i, j]
    return cov

