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
# OpenBLAS hands a product of more than m·k·n = 2¹⁸ multiply-adds to its thread pool.
# For the thin products here (m, k ≤ 36) that costs more than it saves on an idle
# machine and several times the product on a busy one, so wide products run in column
# chunks below the limit (bench/triangulation_speed.py).
_SERIAL_MNK = 1 << 18


@dataclass(frozen=True, eq=False)
class RigArrays:
    """Camera constants as ``(C, 1)`` columns, and the normalised ``[R | t]``.

    ``P (C, 3, 4)`` maps the centred, scaled world ``X' = (X − c0) / s`` to camera
    coordinates in metres (see :func:`normalised_cameras`); ``P3 (3 C, 3)`` and
    ``Pt (C, 3, 1)`` are its rotation rows and translations.  ``focal2 (C, 1)`` is
    ``fx · fy``; ``Q4`` and ``Q6`` are the maps of :func:`_dlt_map`; ``KtK (3, C, 1)``
    the entries ``(xx, xy, yy)`` of ``K₂ᵀ K₂`` (``K₂ = K[:2, :2]``).  The flags say
    whether any camera has skew, ``k3``, tangential or radial terms.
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
    P: np.ndarray
    P3: np.ndarray
    Pt: np.ndarray
    c0: np.ndarray
    s: float
    focal2: np.ndarray
    Q4: np.ndarray
    Q6: np.ndarray
    KtK: np.ndarray
    has_skew: bool
    has_k3: bool
    has_tangential: bool
    has_radial: bool

    @property
    def has_lens(self) -> bool:
        """Whether any camera has lens distortion."""
        return self.has_radial or self.has_tangential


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
    sk = K[:, 0, 1]
    KtK = np.stack([K[:, 0, 0] ** 2, K[:, 0, 0] * sk, sk ** 2 + K[:, 1, 1] ** 2])[:, :, None]
    return RigArrays(fx=col(K[:, 0, 0]), fy=col(K[:, 1, 1]), cx=col(K[:, 0, 2]),
                     cy=col(K[:, 1, 2]), skew=col(K[:, 0, 1]), k1=col(dist[:, 0]),
                     k2=col(dist[:, 1]), p1=col(dist[:, 2]), p2=col(dist[:, 3]),
                     k3=col(dist[:, 4]), P=P,
                     P3=np.ascontiguousarray(P[:, :, :3].reshape(-1, 3)),
                     Pt=np.ascontiguousarray(P[:, :, 3:]), c0=c0, s=s,
                     focal2=col(K[:, 0, 0] * K[:, 1, 1]), Q4=_dlt_map(P, 4), Q6=_dlt_map(P, 6),
                     KtK=KtK, has_skew=bool((K[:, 0, 1] != 0).any()),
                     has_k3=bool((dist[:, 4] != 0).any()),
                     has_tangential=bool((dist[:, 2:4] != 0).any()),
                     has_radial=bool((dist[:, [0, 1, 4]] != 0).any()))


def take(ra: RigArrays, cams: np.ndarray) -> RigArrays:
    """The lens constants of the cameras ``cams`` (indices), as ``(len(cams), 1)``
    columns (for :func:`_newton` on scattered views; the pose arrays are the rig's)."""
    fields = {k: getattr(ra, k)[cams] for k in ("fx", "fy", "cx", "cy", "skew", "k1", "k2",
                                                "k3", "p1", "p2", "focal2")}
    return RigArrays(**fields, P=ra.P, P3=ra.P3, Pt=ra.Pt, c0=ra.c0, s=ra.s, Q4=ra.Q4, Q6=ra.Q6,
                     KtK=ra.KtK[:, cams], has_skew=ra.has_skew, has_k3=ra.has_k3,
                     has_tangential=ra.has_tangential, has_radial=ra.has_radial)


def matmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` for a small ``A (m, k)`` and a wide ``B (k, n)``, on the calling thread.

    Column chunks of at most ``_SERIAL_MNK`` multiply-adds each (see its comment).
    """
    m, k = A.shape
    n = B.shape[1]
    step = max(64, _SERIAL_MNK // (m * k))
    if n <= step:
        return A @ B
    out = np.empty((m, n))
    for i in range(0, n, step):
        np.matmul(A, B[:, i:i + step], out=out[:, i:i + step])
    return out


# upper triangle of a symmetric 3 × 3 matrix, then the last column of the 4 × 4 one
_SYM = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_DLT = _SYM + ((0, 3), (1, 3), (2, 3))


def _dlt_map(P: np.ndarray, terms: int) -> np.ndarray:
    """``(9, terms · C)`` map from per-view coefficients to the normal-matrix entries.

    With ``a_c1 = x_c p₃ − p₁`` and ``a_c2 = y_c p₃ − p₂`` (``p_i`` the rows of ``P_c``)
    and a symmetric ``2 × 2`` metric ``B_c`` per view, ``M = Σ_c v_c [a_c1 a_c2] B_c
    [a_c1 a_c2]ᵀ`` is linear in six coefficients per camera: ``v (B₁₁x² + 2B₁₂xy +
    B₂₂y²)``, ``v (B₁₁x + B₁₂y)``, ``v (B₁₂x + B₂₂y)``, ``v B₁₁``, ``v B₁₂``, ``v B₂₂``
    (``terms=6``).  With ``B = I`` they are the four ``(w (x² + y²), w x, w y, w)``
    (``terms=4``).  Row ``k`` of the map gives the ``k``-th entry of ``_DLT``.
    """
    p1, p2, p3 = P[:, 0], P[:, 1], P[:, 2]
    Q = np.empty((len(_DLT), terms, len(P)))
    for k, (i, j) in enumerate(_DLT):
        Q[k, 0] = p3[:, i] * p3[:, j]
        Q[k, 1] = -(p1[:, i] * p3[:, j] + p3[:, i] * p1[:, j])
        Q[k, 2] = -(p2[:, i] * p3[:, j] + p3[:, i] * p2[:, j])
        if terms == 4:
            Q[k, 3] = p1[:, i] * p1[:, j] + p2[:, i] * p2[:, j]
        else:
            Q[k, 3] = p1[:, i] * p1[:, j]
            Q[k, 4] = p1[:, i] * p2[:, j] + p2[:, i] * p1[:, j]
            Q[k, 5] = p2[:, i] * p2[:, j]
    return Q.reshape(len(_DLT), -1)


# -- lens --------------------------------------------------------------------------------
def _lens(ra: RigArrays, x: np.ndarray, y: np.ndarray):
    """Distorted ``(xd, yd)`` of normalised ``(x, y)`` ``(C, N)`` and the ``2 × 2``
    derivative ``(d11, d12, d22)`` (symmetric: ``d21 = d12``).

    With ``ρ`` the radial factor, ``s = 2 (p₁ y + p₂ x)`` and ``r² = x² + y²``, the
    tangential terms fold into ``xd = x (ρ + s) + p₂ r²``, ``yd = y (ρ + s) + p₁ r²``,
    ``d11 = ρ + s + x² ρ' + 4 p₂ x``, ``d22 = ρ + s + y² ρ' + 4 p₁ y`` and
    ``d12 = x y ρ' + 2 (p₁ x + p₂ y)`` (``ρ' = 2 dρ/dr²``): fewer passes over the planes.
    """
    x2, y2 = x * x, y * y
    r2 = x2 + y2
    if ra.has_k3:
        radial = ra.k3 * r2
        radial += ra.k2
        radial *= r2
        dr = (6.0 * ra.k3) * r2                                   # 2 d radial / d r²
        dr += 4.0 * ra.k2
        dr *= r2
    else:
        radial = ra.k2 * r2
        dr = (4.0 * ra.k2) * r2
    radial += ra.k1
    radial *= r2
    radial += 1.0
    dr += 2.0 * ra.k1
    d12 = x * y
    d12 *= dr
    d11 = np.multiply(x2, dr, out=x2)
    d22 = np.multiply(y2, dr, out=y2)
    if ra.has_tangential:
        t = np.multiply(2.0 * ra.p1, y, out=dr)
        t += (2.0 * ra.p2) * x
        radial += t
        d12 += (2.0 * ra.p1) * x
        d12 += (2.0 * ra.p2) * y
        d11 += (4.0 * ra.p2) * x
        d22 += (4.0 * ra.p1) * y
    d11 += radial
    d22 += radial
    xd, yd = x * radial, np.multiply(y, radial, out=radial)
    if ra.has_tangential:
        xd += ra.p2 * r2
        r2 *= ra.p1
        yd += r2
    return xd, yd, d11, d12, d22


def _newton(ra: RigArrays, x, y, xd, yd, step: bool = True):
    """One Newton step on ``distort(x, y) = (xd, yd)``, in place: the step size (if
    ``step``, else ``None``) and the lens derivative ``(d11, d12, d22)`` where the step
    started."""
    fx, fy, d11, d12, d22 = _lens(ra, x, y)
    fx -= xd
    fy -= yd
    det = d11 * d22
    det -= d12 * d12
    dx = d22 * fx
    dx -= d12 * fy
    dx /= det
    fy *= d11
    fx *= d12
    fy -= fx
    fy /= det
    x -= dx
    y -= fy
    if not step:
        return None, (d11, d12, d22)
    np.abs(dx, out=dx)
    np.abs(fy, out=fy)
    dx += fy
    return dx, (d11, d12, d22)


def undistort(ra: RigArrays, u: np.ndarray, v: np.ndarray):
    """Normalised undistorted coordinates ``(x, y)`` ``(C, N)`` of pixels ``(u, v)``, and
    the lens derivative there: ``(d11, d12, d22)`` planes, or ``None`` without a lens.

    Inverts the lens of :class:`~gaitscope.data.camera.Camera` by Newton's method from
    the two-term inverse series of the radial part (Drap & Lefèvre 2016), to an error
    below ~1e-14 (the tolerance of :meth:`Camera.undistort_points`, which iterates
    OpenCV's fixed point instead).  NaN in, NaN out; points where Newton's method does
    not converge (outside the region where the lens is invertible) are NaN.  The
    derivative is the one of the last step's start, within ~1e-7 of the solution.
    """
    yd = (v - ra.cy) / ra.fy
    xd = u - ra.cx
    if ra.has_skew:
        xd -= ra.skew * yd
    xd /= ra.fx
    if not ra.has_lens:
        return xd, yd, None
    q = xd * xd + yd * yd
    g = 1.0 + q * (-ra.k1 + q * (3.0 * ra.k1 * ra.k1 - ra.k2))
    x, y = xd * g, yd * g
    _newton(ra, x, y, xd, yd, step=False)
    step, lens = _newton(ra, x, y, xd, yd)
    bad = step > _STEP_TOL
    if bad.any():                               # strong distortion: iterate where needed
        ci, ni = np.nonzero(bad)
        sub = take(ra, ci)
        xs, ys, xds, yds = (a[ci, ni][:, None] for a in (x, y, xd, yd))
        for _ in range(_MAX_NEWTON):
            step, ds = _newton(sub, xs, ys, xds, yds)
            if not (step > _STEP_TOL).any():
                break
        ok = ~(step[:, 0] > _STEP_TOL)
        x[ci, ni] = np.where(ok, xs[:, 0], np.nan)
        y[ci, ni] = np.where(ok, ys[:, 0], np.nan)
        for d, dsub in zip(lens, ds, strict=True):
            d[ci, ni] = dsub[:, 0]
    return x, y, lens


# -- DLT -----------------------------------------------------------------------------------
def pixel_metric(ra: RigArrays, lens):
    """``B_c = (K₂ D_c)ᵀ (K₂ D_c)``, the metric that turns a normalised image offset at a
    detection into squared pixels: ``(b11, b12, b22)`` ``(C, N)`` planes from the lens
    derivatives ``lens`` (:func:`undistort`), or ``(C, 1)`` columns without a lens."""
    if lens is None:
        return tuple(ra.KtK)
    d11, d12, d22 = lens
    u1, u2 = ra.fx * d11, ra.fx * d12                                # rows of K₂ D
    if ra.has_skew:
        u1 += ra.skew * d12
        u2 += ra.skew * d22
    w1, w2 = ra.fy * d12, ra.fy * d22
    b12 = u1 * u2
    b12 += w1 * w2
    u1 *= u1
    w1 *= w1
    u1 += w1
    u2 *= u2
    w2 *= w2
    u2 += w2
    return u1, b12, u2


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
        np.copyto(inv, np.nan, where=~(np.abs(det) > 1e-12 * tr * tr * tr))
    X = np.empty((3, M.shape[1]))
    X[0] = (c00 * g + c01 * h + c02 * i) * inv
    X[1] = (c01 * g + c11 * h + c12 * i) * inv
    X[2] = (c02 * g + c12 * h + c22 * i) * inv
    return X


def depths(ra: RigArrays, X: np.ndarray) -> np.ndarray:
    """Depths ``z_c`` ``(C, N)`` (metres) of normalised-world points ``X (3, N)``."""
    z = matmul(ra.P[:, 2, :3], X)
    z += ra.P[:, 2, 3:4]
    return z


def solve(ra: RigArrays, x, y, weights, metric):
    """Weighted two-pass DLT: normalised-world points ``(3, N)`` and their information.

    ``x, y (C, N)`` undistorted normalised coordinates (finite: 0 where not seen);
    ``weights (C, N)`` the confidences (inverse variances, 0 for a view not used);
    ``metric`` the :func:`pixel_metric` of the views.  The first pass weights the rows
    by ``f_c²`` (``fx · fy``); the second weights each view's two rows by ``B_c /
    z_c²`` at the first solution's depths (Hartley & Sturm 1997, "Iterative-LS"), so
    that its algebraic cost is the confidence-weighted squared pixel reprojection
    error, lens included, to first order.  The ``M₃₃`` block of that normal matrix is
    then the Fisher information ``Σ_c w_c J_cᵀ J_c`` of the pixel projections with
    respect to the normalised world (``J_c = K₂ D_c A_c / z_c``, ``A_c`` the first three
    columns of the two rows: the derivative of the projection to first order in the
    residual); returned as its ``_SYM`` entries ``(6, N)``.  Views behind their camera
    at the first solution do not count in the second pass.  NaN where degenerate.
    """
    C, n = weights.shape
    W = np.empty((6, C, n))
    np.multiply(weights, ra.focal2, out=W[3])
    np.multiply(W[3], x, out=W[1])
    np.multiply(W[3], y, out=W[2])
    np.multiply(W[1], x, out=W[0])
    W[0] += W[2] * y
    X = _cramer(matmul(ra.Q4, W[:4].reshape(-1, n)))
    z = depths(ra, X)
    with np.errstate(divide="ignore", invalid="ignore"):
        z *= z
        v = weights / z
    np.copyto(v, 0.0, where=~np.isfinite(v))
    b11, b12, b22 = metric
    c31, c32, B11, B12, B22 = W[1], W[2], W[3], W[4], W[5]
    np.multiply(v, b11, out=B11)
    np.multiply(v, b12, out=B12)
    np.multiply(v, b22, out=B22)
    np.multiply(B11, x, out=c31)
    c31 += B12 * y
    np.multiply(B12, x, out=c32)
    c32 += B22 * y
    np.multiply(c31, x, out=W[0])
    W[0] += c32 * y
    M = matmul(ra.Q6, W.reshape(-1, n))
    X2 = _cramer(M)
    bad = np.isnan(X2[0])
    if bad.any():
        X2[:, bad] = X[:, bad]
    return X2, M[:6]


def residuals(ra: RigArrays, X: np.ndarray, x, y, metric) -> np.ndarray:
    """Squared pixel residuals ``(C, N)`` of normalised-world points ``X (3, N)``.

    ``x, y (C, N)`` are the undistorted detections and ``metric`` their
    :func:`pixel_metric`.  The residual of camera ``c`` is ``|K₂ D_c (m_c − x_c)|``,
    ``m_c`` the projection of ``X`` before the lens and ``D_c`` the lens derivative at
    the detection: the distance between the detection and the distorted projection to
    first order in the residual (the neglected term is the lens curvature times the
    squared residual, below 1e-3 of a 3 px residual for the lenses of practice; tested
    against :meth:`Camera.project`).  Views behind their camera have NaN residuals.
    """
    C = ra.P.shape[0]
    pc = matmul(ra.P3, X).reshape(C, 3, -1)
    pc += ra.Pt
    z = pc[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        iz = 1.0 / z
    behind = ~(z > 0)
    if behind.any():
        iz[behind] = np.nan
    ex, ey = pc[:, 0], pc[:, 1]
    ex *= iz
    ex -= x
    ey *= iz
    ey -= y
    b11, b12, b22 = metric
    e2 = ex * ey
    e2 *= b12
    e2 += e2
    ex *= ex
    ex *= b11
    e2 += ex
    ey *= ey
    ey *= b22
    e2 += ey
    return e2


def covariance(info: np.ndarray, X: np.ndarray, noise2: float) -> np.ndarray:
    """``(N, 3, 3)`` covariance ``σ² I⁻¹`` from the ``_SYM`` entries ``(6, N)`` of ``I``
    (closed-form adjugate); NaN where ``X (3, N)`` is NaN or ``I`` is not definite."""
    a, b, c, d, e, f = info
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    with np.errstate(divide="ignore", invalid="ignore"):
        k = noise2 / det
    np.copyto(k, np.nan, where=~(det > 0) | np.isnan(X[0]))
    cov = np.empty((info.shape[1], 3, 3))
    for (i, j), cij in zip(_SYM, (c00, c01, c02, c11, c12, c22), strict=True):
        np.multiply(cij, k, out=cov[:, i, j])
        if i != j:
            cov[:, j, i] = cov[:, i, j]
    return cov
