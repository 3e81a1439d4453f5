"""Bone lengths of a whole pass by least squares (beyond seed 000).

Seed 000 solves each image alone and needs the camera adjusted until eq. (2) holds.
Here every frame of a pass is fitted at once, in walkway coordinates (floor z = 0,
x along the walk, y across, z up, metres), with a camera of any pose (its pose from
the frame corners, e.g. ``cv2.solvePnP`` — no position adjustment):

Unknowns
    the depth ``d`` of each of the 12 joints of :data:`~gaitscope.tactile.skeleton.JOINTS_2D`
    along its camera ray in each frame (``P = C + d r``, ``r`` with unit camera-z), and
    eight lengths: shoulder width, upper arm, forearm, hip width, thigh, shank (seed
    000's bones, equal left and right — its assumption 2), the ankle–M foot length and
    the trunk H_C–S_C (which ties the arms' scale to the legs').
Residuals, per frame (weights ``1/σ``)
    * the 10 bones and the trunk minus their length (``sigma_bone_m``);
    * seed 000's swing planes, read in the known walkway frame: hip, knee and ankle
      (shoulder, elbow, wrist) of a side share their across-walk coordinate y
      (``sigma_plane_m``, 8 residuals);
    * Planes 6 and 7 level: equal heights of the two hips and of the two shoulders
      (``sigma_level_m``);
    * where the walkway gives M (the pressure peak of a planted forefoot, eq. 6 in
      spirit), ``|A − M|`` minus the foot length (``sigma_bone_m``): the only metric
      anchor, fixing the scale.
The Jacobian is sparse (each frame's residuals touch its 12 depths and the lengths)
and analytic: ``scipy.optimize.least_squares(jac=<sparse>, tr_solver="lsmr")`` for long
passes (dense exact steps for short ones).  Uncertainty: the covariance
``s² (JᵀJ)⁻¹`` of the lengths (``s²`` the residual variance per degree of freedom),
solved on the sparse normal matrix.

Assumptions: hip and shoulder keypoints are visible (a 2D detector gives them; seed
000 deems them hidden); the planes and level priors are soft because real (and
twin) gait violates them by centimetres.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.optimize import least_squares
from scipy.sparse.linalg import spsolve

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput

__all__ = ["LENGTH_NAMES", "PassBoneFit", "walkway_rays"]

_SRC = "tactile.bone_fit"
LENGTH_NAMES = ("shoulder_width", "upper_arm", "forearm", "hip_width", "thigh", "shank",
                "foot", "trunk")
"""Order of :attr:`PassBoneFit.lengths_m_`; ``foot`` is ankle → M, ``trunk`` H_C → S_C."""
_NL = len(LENGTH_NAMES)
# (joint, joint, length index) in JOINTS_2D order: S 0-1, E 2-3, W 4-5, H 6-7, K 8-9, A 10-11
_BONES = ((0, 1, 0), (0, 2, 1), (1, 3, 1), (2, 4, 2), (3, 5, 2), (6, 7, 3), (6, 8, 4),
          (7, 9, 4), (8, 10, 5), (9, 11, 5))
_PLANES = ((6, 8), (8, 10), (7, 9), (9, 11), (0, 2), (2, 4), (1, 3), (3, 5))
_LEVEL = ((6, 7), (0, 1))


class PassBoneFit:
    """Least-squares bone lengths over all frames of a pass (module notes).

    Parameters
    ----------
    sigma_bone_m, sigma_plane_m, sigma_level_m
        Residual scales of the bone, swing-plane and level terms, metres.
    max_dense_params
        Up to this many unknowns (12 per frame + 8) the trust-region steps are solved
        densely and exactly; above it, sparsely by LSMR (slower to converge).

    Attributes
    ----------
    lengths_m_
        ``(8,)`` in :data:`LENGTH_NAMES` order.
    lengths_sd_m_
        ``(8,)`` standard deviations from the covariance.
    joints_
        ``(frames, 12, 3)`` fitted joints, walkway coordinates.
    result_
        The ``scipy.optimize.OptimizeResult``.
    """

    def __init__(self, sigma_bone_m: float = 0.002, sigma_plane_m: float = 0.03,
                 sigma_level_m: float = 0.01, max_dense_params: int = 400) -> None:
        self.sigma_bone_m = sigma_bone_m
        self.sigma_plane_m = sigma_plane_m
        self.sigma_level_m = sigma_level_m
        self.max_dense_params = max_dense_params

    def fit(self, rays: np.ndarray, centre_m: np.ndarray, m_points: np.ndarray
            ) -> PassBoneFit:
        """Fit the pass.

        Parameters
        ----------
        rays
            Camera rays of the 12 joints in walkway coordinates, ``(frames, 12, 3)``,
            scaled so that ``d`` is the camera-z depth (``R_wcᵀ K⁻¹ (u, v, 1)``).
        centre_m
            Optical centre in walkway coordinates, ``(3,)``.
        m_points
            M_R, M_L in walkway coordinates, ``(frames, 2, 3)`` (z = 0 on the floor);
            NaN where that foot's M is not known in that frame.

        Returns
        -------
        PassBoneFit
            ``self``.
        """
        r = np.asarray(rays, float)
        c = np.asarray(centre_m, float)
        m = np.asarray(m_points, float)
        if r.ndim != 3 or r.shape[1:] != (12, 3) or not np.isfinite(r).all():
            raise InvalidInput(f"expected finite rays (frames, 12, 3), got {r.shape}",
                               source=_SRC, field="rays")
        n = r.shape[0]
        if c.shape != (3,) or m.shape != (n, 2, 3):
            raise InvalidInput(f"expected centre (3,) and M ({n}, 2, 3), got {c.shape} and "
                               f"{m.shape}", source=_SRC, field="m_points")
        has_m = np.isfinite(m).all(-1)
        if has_m.sum() < 2:
            raise InvalidInput("need M points in ≥ 2 frame-sides to fix the scale",
                               source=_SRC, field="m_points")
        w_b, w_plane, w_l = (1 / float(s) for s in (self.sigma_bone_m, self.sigma_plane_m,
                                                self.sigma_level_m))
        fm, sm = np.nonzero(has_m)
        w_p = [w_plane]
        ankle = 10 + sm

        def joints(x: np.ndarray) -> np.ndarray:
            return c + x[:12 * n].reshape(n, 12, 1) * r

        def residuals(x: np.ndarray) -> np.ndarray:
            p, L = joints(x), x[12 * n:]
            out = [w_b * (np.linalg.norm(p[:, a] - p[:, b], axis=-1) - L[k])
                   for a, b, k in _BONES]
            out += [w_p[0] * (p[:, a, 1] - p[:, b, 1]) for a, b in _PLANES]
            out += [w_l * (p[:, a, 2] - p[:, b, 2]) for a, b in _LEVEL]
            out.append(w_b * (np.linalg.norm(p[:, 0] + p[:, 1] - p[:, 6] - p[:, 7], axis=-1) / 2
                              - L[7]))
            res = np.stack(out, 1).ravel()
            foot = w_b * (np.linalg.norm(p[fm, ankle] - m[fm, sm], axis=-1) - L[6])
            return np.concatenate([res, foot])

        per = len(_BONES) + len(_PLANES) + len(_LEVEL) + 1
        nf = len(fm)
        fr = np.arange(n)
        rows, cols = [], []
        for k, (a, b, _li) in enumerate(_BONES):
            rows += [fr * per + k] * 3
            cols += [fr * 12 + a, fr * 12 + b, np.full(n, 12 * n + _li)]
        for k, (a, b) in enumerate((*_PLANES, *_LEVEL), start=len(_BONES)):
            rows += [fr * per + k] * 2
            cols += [fr * 12 + a, fr * 12 + b]
        rows += [fr * per + per - 1] * 5
        cols += [fr * 12 + j for j in (0, 1, 6, 7)] + [np.full(n, 12 * n + 7)]
        rows += [n * per + np.arange(nf)] * 2
        cols += [fm * 12 + ankle, np.full(nf, 12 * n + 6)]
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        n_par = 12 * n + _NL
        shape = (n * per + nf, n_par)

        def jacobian(x: np.ndarray) -> sparse.csr_matrix:
            p = joints(x)
            data = []
            for a, b, _li in _BONES:
                u = p[:, a] - p[:, b]
                u /= np.linalg.norm(u, axis=-1, keepdims=True)
                data += [w_b * np.sum(u * r[:, a], -1), -w_b * np.sum(u * r[:, b], -1),
                         np.full(n, -w_b)]
            for (a, b), ax, w in ((ab, 1, w_p[0]) for ab in _PLANES):
                data += [w * r[:, a, ax], -w * r[:, b, ax]]
            for a, b in _LEVEL:
                data += [w_l * r[:, a, 2], -w_l * r[:, b, 2]]
            q = p[:, 0] + p[:, 1] - p[:, 6] - p[:, 7]
            q /= np.linalg.norm(q, axis=-1, keepdims=True)
            data += [sg * w_b / 2 * np.sum(q * r[:, j], -1)
                     for j, sg in ((0, 1), (1, 1), (6, -1), (7, -1))] + [np.full(n, -w_b)]
            u = p[fm, ankle] - m[fm, sm]
            u /= np.linalg.norm(u, axis=-1, keepdims=True)
            data += [w_b * np.sum(u * r[fm, ankle], -1), np.full(nf, -w_b)]
            return sparse.csr_matrix((np.concatenate(data), (rows, cols)), shape=shape)

        # start (seed 000's planes): each side's joints on the across-walk plane y of
        # that side's mean M
        y_side = np.array([np.nanmean(m[:, 0, 1]), np.nanmean(m[:, 1, 1])])
        d0 = (y_side[np.arange(12) % 2] - c[1]) / r[..., 1]
        if not (np.isfinite(d0).all() and (d0 > 0).all()):
            raise InvalidInput("the camera must look across the walk (rays meet the feet's "
                               "across-walk planes in front of it)", source=_SRC, field="rays")
        x0 = np.concatenate([d0.ravel(), np.zeros(_NL)])
        p0 = joints(x0)
        for a, b, k in _BONES:
            x0[12 * n + k] = np.median(np.linalg.norm(p0[:, a] - p0[:, b], axis=-1))
        x0[12 * n + 6] = np.median(np.linalg.norm(p0[fm, ankle] - m[fm, sm], axis=-1))
        x0[12 * n + 7] = np.median(np.linalg.norm(p0[:, 0] + p0[:, 1] - p0[:, 6] - p0[:, 7],
                                                  axis=-1)) / 2
        # continuation: first the swing planes as stiff as the bones (keeps every limb on
        # its side, away from the mirrored near/far minima), then at sigma_plane_m
        # small passes: dense exact trust-region steps (converge in tens of evaluations);
        # long ones: the sparse Jacobian with LSMR
        dense = n_par <= self.max_dense_params
        jac = (lambda x: jacobian(x).toarray()) if dense else jacobian
        for w_p[0] in (max(w_plane, w_b), w_plane):
            res = least_squares(residuals, x0, jac=jac, method="trf",
                                tr_solver="exact" if dense else "lsmr", x_scale="jac",
                                xtol=1e-12, ftol=1e-12, gtol=1e-12)
            x0 = res.x
        J = jacobian(res.x)
        dof = max(J.shape[0] - n_par, 1)
        s2 = 2 * res.cost / dof
        JtJ = (J.T @ J).tocsc()
        e = np.zeros((n_par, _NL))
        e[12 * n:, :] = np.eye(_NL)
        cov = spsolve(JtJ, e)[12 * n:]
        self.result_ = res
        self.lengths_m_ = res.x[12 * n:].copy()
        self.lengths_sd_m_ = np.sqrt(np.clip(np.diag(np.atleast_2d(cov)) * s2, 0, None))
        self.joints_ = joints(res.x)
        return self


def walkway_rays(camera: Camera, corners_px: np.ndarray, uv_px: np.ndarray, *,
                 length_m: float = 2.035, width_m: float = 0.455
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Camera rays in O2 walkway coordinates from the frame corners' image alone.

    The camera's pose against the walkway comes from the four corners a', b', c', d'
    (``cv2.solvePnP``, IPPE for a planar rectangle), so it may stand anywhere: no
    seed 000 position adjustment.  O2 as in :mod:`gaitscope.tactile.spatial` plus z up:
    a = (0, W, 0), b = (0, 0, 0), c = (L, 0, 0), d = (L, W, 0).

    Parameters
    ----------
    camera
        Intrinsics and lens model (its pose is not used).
    corners_px
        a', b', c', d' pixels, ``(4, 2)``.
    uv_px
        Joint pixels, ``(..., 2)``.
    length_m, width_m
        Frame L and W.

    Returns
    -------
    rays, centre
        ``(..., 3)`` (unit camera-z scaling) and the optical centre ``(3,)``, O2 metres.
    """
    import cv2

    if not isinstance(camera, Camera):
        raise InvalidInput(f"expected a Camera, got {type(camera).__name__}", source=_SRC,
                           field="camera")
    px = np.asarray(corners_px, float)
    if px.shape != (4, 2) or not np.isfinite(px).all():
        raise InvalidInput(f"expected 4 finite corners (4, 2), got {px.shape}", source=_SRC,
                           field="corners_px")
    L, W = float(length_m), float(width_m)
    obj = np.array([[0, W, 0], [0, 0, 0], [L, 0, 0], [L, W, 0]], float)
    ok, rvec, tvec = cv2.solvePnP(obj, px, camera.K, camera.dist, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise InvalidInput("the frame corners give no camera pose", source=_SRC,
                           field="corners_px")
    R = cv2.Rodrigues(rvec)[0]
    xy = camera.undistort_points(np.asarray(uv_px, float), normalised=True)
    rays = np.concatenate([xy, np.ones(xy.shape[:-1] + (1,))], -1) @ R
    return rays, -R.T @ tvec.ravel()
