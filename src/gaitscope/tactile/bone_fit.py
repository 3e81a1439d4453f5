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
    * the trunk upright across the walk: mid-shoulder and mid-hip share y
      (``sigma_level_m``).  Without it the upper body has no metric anchor (the trunk
      length is free, so S, E, W of both sides can scale about the optical centre at
      almost no cost) and the fit wanders along that valley;
    * where the walkway gives M (the pressure peak of a planted forefoot, eq. 6 in
      spirit), ``|A − M|`` minus the foot length (``sigma_bone_m``): the only metric
      anchor, fixing the scale; and the ankle in M's across-walk plane
      (``sigma_plane_m``; seed 000's Planes 3–4 hold M), which pins the planted
      ankle's depth — without it, with joints hidden, the fit can slide every joint
      towards the camera, where all rays meet and every bone shrinks to zero.
Solver.  Each frame's residuals touch only its own 12 depths and the 8 shared lengths:
the normal matrix is block-arrow shaped, as in bundle adjustment.  Levenberg–Marquardt
steps eliminate the depths frame by frame (batched 12 × 12 solves) and solve the 8 × 8
Schur complement for the lengths, so a step costs O(frames); a 60-frame pass fits in
0.1–0.5 s on one core.  (``scipy.optimize.least_squares`` cannot exploit the block
structure: with a sparse Jacobian its LSMR steps converged in seconds to minutes, dense
exact steps cost O(frames³).)  It stops when no length moves by more than 1e-7 m and
no depth by more than 1e-6 m in a step, or the cost falls by less than 1e-10 of itself.
Uncertainty: the covariance ``s² S⁻¹`` of the lengths, ``S`` the Schur complement at
the solution (``S⁻¹`` is the lengths' block of ``(JᵀJ)⁻¹``) and ``s²`` the residual
variance per degree of freedom.

Joints a detector does not see in a frame (NaN rays) drop out with every residual
that touches them, so a pass with occlusions and joints leaving the image still fits.
The arms and shoulders reach the metric legs only through the trunk rows, which need
both shoulders and both hips in one frame: if no frame shows all four, the upper body
is left out (its lengths NaN) rather than fitted at an arbitrary scale.

Assumptions: hip and shoulder keypoints are visible in most frames (a 2D detector
gives them; seed 000 deems them hidden); the planes and level priors are soft because
real (and twin) gait violates them by centimetres.
"""

from __future__ import annotations

import numpy as np

from gaitscope.data import Camera
from gaitscope.errors import InvalidInput
from gaitscope.tactile.footprints import FootprintAnalysis

__all__ = ["LENGTH_NAMES", "PassBoneFit", "walkway_rays", "forefoot_anchors"]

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
    max_iterations
        Levenberg–Marquardt steps per continuation stage.
    start_base_m
        Where only one foot has M points, the start puts the other side's joints this
        far across the walk from it (a typical walking base), nearer the camera for
        the near side.

    Attributes
    ----------
    lengths_m_
        ``(8,)`` in :data:`LENGTH_NAMES` order; NaN for a length no frame observes.
    lengths_sd_m_
        ``(8,)`` standard deviations from the covariance.
    joints_
        ``(frames, 12, 3)`` fitted joints, walkway coordinates (NaN where unseen, or
        seen with every partner joint of its residuals hidden).
    cost_, n_iterations_, converged_
        Final cost ``½ Σ e²``, the steps the last stage took, and whether it met the
        stopping rule (module notes) before ``max_iterations``.
    """

    def __init__(self, sigma_bone_m: float = 0.002, sigma_plane_m: float = 0.03,
                 sigma_level_m: float = 0.01, max_iterations: int = 200,
                 start_base_m: float = 0.12) -> None:
        for name, v in (("sigma_bone_m", sigma_bone_m), ("sigma_plane_m", sigma_plane_m),
                        ("sigma_level_m", sigma_level_m), ("start_base_m", start_base_m)):
            if not (np.isfinite(v) and v > 0):
                raise InvalidInput(f"expected a finite {name} > 0, got {v!r}", source=_SRC,
                                   field=name)
        if int(max_iterations) < 1:
            raise InvalidInput(f"expected max_iterations ≥ 1, got {max_iterations!r}",
                               source=_SRC, field="max_iterations")
        self.start_base_m = start_base_m
        self.sigma_bone_m = sigma_bone_m
        self.sigma_plane_m = sigma_plane_m
        self.sigma_level_m = sigma_level_m
        self.max_iterations = int(max_iterations)

    def fit(self, rays: np.ndarray, centre_m: np.ndarray, m_points: np.ndarray, *,
            near_side: int = 0) -> PassBoneFit:
        """Fit the pass.

        Parameters
        ----------
        rays
            Camera rays of the 12 joints in walkway coordinates, ``(frames, 12, 3)``,
            scaled so that ``d`` is the camera-z depth (``R_wcᵀ K⁻¹ (u, v, 1)``);
            NaN where a joint is not seen (hidden or outside the image): its residuals
            are left out, and so is the joint.
        centre_m
            Optical centre in walkway coordinates, ``(3,)``.
        m_points
            M_R, M_L in walkway coordinates, ``(frames, 2, 3)`` (z = 0 on the floor);
            NaN where that foot's M is not known in that frame.
        near_side
            Which side (0: the ``_r`` joints, 1: ``_l``) is nearer the camera; only used
            to start the other side where one foot has no M.

        Returns
        -------
        PassBoneFit
            ``self``.
        """
        r = np.asarray(rays, float)
        c = np.asarray(centre_m, float)
        m = np.asarray(m_points, float)
        if r.ndim != 3 or r.shape[1:] != (12, 3):
            raise InvalidInput(f"expected rays (frames, 12, 3), got {r.shape}",
                               source=_SRC, field="rays")
        n = r.shape[0]
        if c.shape != (3,) or m.shape != (n, 2, 3):
            raise InvalidInput(f"expected centre (3,) and M ({n}, 2, 3), got {c.shape} and "
                               f"{m.shape}", source=_SRC, field="m_points")
        if near_side not in (0, 1):
            raise InvalidInput(f"expected near_side 0 or 1, got {near_side!r}", source=_SRC,
                               field="near_side")
        seen = np.isfinite(r).all(-1)                                 # (n, 12)
        if not seen[:, [0, 1, 6, 7]].all(1).any():                    # no trunk in any frame:
            seen[:, :6] = False                                       # no metric upper body
        r = np.where(seen[..., None], r, [0.0, 0.0, 1.0])             # any finite ray
        has_m = np.isfinite(m).all(-1) & seen[:, 10:12]
        if has_m.sum() < 2:
            raise InvalidInput("need M points (with their ankle seen) in ≥ 2 frame-sides "
                               "to fix the scale", source=_SRC, field="m_points")
        w = np.array([1 / float(v) for v in (self.sigma_bone_m, self.sigma_plane_m,
                                             self.sigma_level_m)])
        # seed 000's planes as the start: each side's joints on the across-walk plane y
        # of that side's mean M
        y_side = np.array([np.mean(m[has_m[:, s], s, 1]) if has_m[:, s].any() else np.nan
                           for s in (0, 1)])
        if not np.isfinite(y_side).all():        # one foot without M: a typical walking
            k = int(np.isfinite(y_side[1]))       # base away, the near side nearer
            away = np.sign(y_side[k] - c[1])      # from the camera towards the feet
            y_side[1 - k] = y_side[k] + (away if k == near_side else -away) * self.start_base_m
        with np.errstate(divide="ignore", invalid="ignore"):
            d0 = (y_side[np.arange(12) % 2] - c[1]) / r[..., 1]
        if not (np.isfinite(d0[seen]).all() and (d0[seen] > 0).all()):
            raise InvalidInput("the camera must look across the walk (rays meet the feet's "
                               "across-walk planes in front of it)", source=_SRC, field="rays")
        d = np.where(seen, d0, 1.0)
        problem = _Problem(r, c, m, seen, has_m)
        L = problem.start_lengths(d)
        # continuation: first the swing planes as stiff as the bones (keeps every limb on
        # its side, away from the mirrored near/far minima), then at sigma_plane_m
        for w_plane in (max(w[1], w[0]), w[1]):
            d, L, cost, n_iter, converged = _levenberg_marquardt(
                problem, d, L, w[0], w_plane, w[2], self.max_iterations)
        e, Jd, JL = problem.linearise(d, L, w[0], w[1], w[2])
        S = _schur(Jd, JL, e, 0.0, problem.used_depth, problem.used_length)[0]
        dof = max(int(problem.row_ok.sum()) - int(problem.used_depth.sum())
                  - int(problem.used_length.sum()), 1)
        s2 = 2 * cost / dof
        cov = np.linalg.inv(S)
        known = problem.used_length
        self.lengths_m_ = np.where(known, L, np.nan)
        self.lengths_sd_m_ = np.where(known, np.sqrt(np.clip(np.diag(cov) * s2, 0, None)),
                                      np.nan)
        self.joints_ = np.where(problem.used_depth[..., None], c + d[..., None] * r, np.nan)
        self.cost_ = float(cost)
        self.n_iterations_ = int(n_iter)
        self.converged_ = bool(converged)
        return self


# per-frame residual rows: bones, swing planes, level, trunk, trunk upright, foot R/L,
# ankle plane R/L
_R = len(_BONES) + len(_PLANES) + len(_LEVEL) + 2 + 4


class _Problem:
    """The pass's residuals and their Jacobian blocks, all frames at once.

    Every residual belongs to one frame: its depths ``(frames, 12)`` and the eight
    shared lengths.  ``linearise`` gives the weighted residuals ``(frames, R)`` and the
    Jacobian blocks ``∂e/∂d (frames, R, 12)`` and ``∂e/∂L (frames, R, 8)``, rows that
    touch an unseen joint (or a missing M) zeroed.
    """

    def __init__(self, r, c, m, seen, has_m) -> None:
        self.r, self.c, self.m, self.has_m = r, c, m, has_m
        pairs = [*((a, b) for a, b, _ in _BONES), *_PLANES, *_LEVEL]
        self.row_ok = np.concatenate(
            [np.stack([seen[:, a] & seen[:, b] for a, b in pairs], 1),
             np.repeat(seen[:, [0, 1, 6, 7]].all(1)[:, None], 2, axis=1), has_m, has_m],
            axis=1)                                                          # (n, R)
        touch = np.zeros((_R, 12), bool)                                     # rows → joints
        for k, (a, b) in enumerate(pairs):
            touch[k, [a, b]] = True
        touch[np.ix_([len(pairs), len(pairs) + 1], [0, 1, 6, 7])] = True
        touch[len(pairs) + 2 + np.arange(4), [10, 11, 10, 11]] = True
        touch_l = np.zeros((_R, _NL), bool)
        for k, (_, _, li) in enumerate(_BONES):
            touch_l[k, li] = True
        touch_l[len(pairs), 7] = True
        touch_l[len(pairs) + 2: len(pairs) + 4, 6] = True
        # a depth (length) is an unknown only where some kept residual touches it
        self.used_depth = (self.row_ok[:, :, None] & touch[None]).any(1) & seen
        self.used_length = (self.row_ok[:, :, None] & touch_l[None]).any((0, 1))

    def joints(self, d: np.ndarray) -> np.ndarray:
        return self.c + d[..., None] * self.r

    def start_lengths(self, d: np.ndarray) -> np.ndarray:
        p, L = self.joints(d), np.zeros(_NL)
        for k, (a, b, li) in enumerate(_BONES):
            ok = self.row_ok[:, k]
            if ok.any():
                L[li] = max(L[li], np.median(np.linalg.norm(p[ok, a] - p[ok, b], axis=-1)))
        fm, sm = np.nonzero(self.has_m)
        L[6] = np.median(np.linalg.norm(p[fm, 10 + sm] - self.m[fm, sm], axis=-1))
        ok = self.row_ok[:, _R - 6]
        if ok.any():
            L[7] = np.median(np.linalg.norm(p[ok, 0] + p[ok, 1] - p[ok, 6] - p[ok, 7],
                                            axis=-1)) / 2
        return L

    def linearise(self, d, L, w_b, w_p, w_l, jacobian: bool = True):
        r, p, m = self.r, self.joints(d), self.m
        n = len(d)
        e = np.zeros((n, _R))
        Jd = np.zeros((n, _R, 12)) if jacobian else None
        JL = np.zeros((n, _R, _NL)) if jacobian else None
        k = 0
        for a, b, li in _BONES:
            u = p[:, a] - p[:, b]
            norm = np.linalg.norm(u, axis=-1)
            e[:, k] = w_b * (norm - L[li])
            if jacobian:
                u = u / np.fmax(norm, 1e-12)[:, None]
                Jd[:, k, a] = w_b * np.sum(u * r[:, a], -1)
                Jd[:, k, b] = -w_b * np.sum(u * r[:, b], -1)
                JL[:, k, li] = -w_b
            k += 1
        for (a, b), axis, wk in [*((ab, 1, w_p) for ab in _PLANES),
                                 *((ab, 2, w_l) for ab in _LEVEL)]:
            e[:, k] = wk * (p[:, a, axis] - p[:, b, axis])
            if jacobian:
                Jd[:, k, a], Jd[:, k, b] = wk * r[:, a, axis], -wk * r[:, b, axis]
            k += 1
        q = p[:, 0] + p[:, 1] - p[:, 6] - p[:, 7]
        q_y = q[:, 1].copy()
        norm = np.linalg.norm(q, axis=-1)
        e[:, k] = w_b * (norm / 2 - L[7])
        if jacobian:
            q = q / np.fmax(norm, 1e-12)[:, None]
            for j, sign in ((0, 1), (1, 1), (6, -1), (7, -1)):
                Jd[:, k, j] = sign * w_b / 2 * np.sum(q * r[:, j], -1)
            JL[:, k, 7] = -w_b
        k += 1
        e[:, k] = w_l * q_y / 2                      # mid-shoulder above mid-hip
        if jacobian:
            for j, sign in ((0, 1), (1, 1), (6, -1), (7, -1)):
                Jd[:, k, j] = sign * w_l / 2 * r[:, j, 1]
        k += 1
        mm = np.where(self.has_m[..., None], m, 0.0)
        for s in (0, 1):                                  # |A − M| − foot, then A_y − M_y
            u = p[:, 10 + s] - mm[:, s]
            norm = np.linalg.norm(u, axis=-1)
            e[:, k + s] = w_b * (norm - L[6])
            e[:, k + 2 + s] = w_p * (p[:, 10 + s, 1] - mm[:, s, 1])
            if jacobian:
                u = u / np.fmax(norm, 1e-12)[:, None]
                Jd[:, k + s, 10 + s] = w_b * np.sum(u * r[:, 10 + s], -1)
                JL[:, k + s, 6] = -w_b
                Jd[:, k + 2 + s, 10 + s] = w_p * r[:, 10 + s, 1]
        e = np.where(self.row_ok, e, 0.0)
        if jacobian:
            Jd *= self.row_ok[..., None]
            JL *= self.row_ok[..., None]
        return e, Jd, JL


def _schur(Jd, JL, e, lam, used_d, used_l):
    """Reduced normal matrix of the lengths and the pieces of the step (damping
    ``lam`` on the diagonal, Marquardt's scaling; unused unknowns pinned)."""
    A = np.einsum("frj,frk->fjk", Jd, Jd)
    B = np.einsum("frj,frl->fjl", Jd, JL)
    C = np.einsum("frk,frl->kl", JL, JL)
    gd = np.einsum("frj,fr->fj", Jd, e)
    gl = np.einsum("frl,fr->l", JL, e)
    idx = np.arange(12)
    diag = A[:, idx, idx]
    A[:, idx, idx] = np.where(used_d, diag * (1 + lam) + 1e-12, 1.0)
    B[~used_d] = 0.0
    gd = np.where(used_d, gd, 0.0)
    cd = np.diag(C).copy()
    C[np.arange(_NL), np.arange(_NL)] = np.where(used_l, cd * (1 + lam) + 1e-12, 1.0)
    C[~used_l], C[:, ~used_l] = 0.0, 0.0
    C[~used_l, ~used_l] = 1.0
    B[:, :, ~used_l] = 0.0
    gl = np.where(used_l, gl, 0.0)
    AiB = np.linalg.solve(A, B)
    Aig = np.linalg.solve(A, gd[..., None])[..., 0]
    S = C - np.einsum("fjk,fjl->kl", B, AiB)
    rhs = gl - np.einsum("fjl,fj->l", B, Aig)
    return S, rhs, AiB, Aig


def _levenberg_marquardt(problem: _Problem, d, L, w_b, w_p, w_l, max_iterations: int):
    """Minimise the pass's cost over depths and lengths (Schur-complement LM steps)."""
    lam = 1e-3
    e = problem.linearise(d, L, w_b, w_p, w_l, jacobian=False)[0]
    cost = 0.5 * float(np.sum(e ** 2))
    for it in range(1, max_iterations + 1):
        e, Jd, JL = problem.linearise(d, L, w_b, w_p, w_l)
        while True:
            S, rhs, AiB, Aig = _schur(Jd, JL, e, lam, problem.used_depth,
                                      problem.used_length)
            dL = -np.linalg.solve(S, rhs)
            dd = -(Aig + np.einsum("fjl,l->fj", AiB, dL))
            dd = np.where(problem.used_depth, dd, 0.0)
            d_new, L_new = d + dd, L + np.where(problem.used_length, dL, 0.0)
            e_new = problem.linearise(d_new, L_new, w_b, w_p, w_l, jacobian=False)[0]
            new = 0.5 * float(np.sum(e_new ** 2))
            if np.isfinite(new) and new <= cost:
                break
            lam *= 4.0
            if lam > 1e12:
                return d, L, cost, it, True       # no step lowers the cost: a minimum
        converged = cost - new <= 1e-10 * cost or (
            np.max(np.abs(dd), initial=0.0) < 1e-6 and np.max(np.abs(dL)) < 1e-7)
        d, L, cost = d_new, L_new, new
        lam = max(lam / 3.0, 1e-12)
        if converged:
            return d, L, cost, it, True
    return d, L, cost, max_iterations, False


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


def forefoot_anchors(footprints: FootprintAnalysis, t_s: np.ndarray, near_side: str,
                     frame_size_m: np.ndarray, *, fraction: float = 0.2,
                     margin: int = 3) -> np.ndarray:
    """The walkway's anchors of :class:`PassBoneFit`: M of each step at the walkway times
    ``t_s`` in which its forefoot carries at least ``fraction`` of its largest load — the
    toe is planted, so the ankle–M distance is the foot's.

    Parameters
    ----------
    footprints
        The fitted :class:`~gaitscope.tactile.FootprintAnalysis` of the pass.
    t_s
        Walkway times of the camera frames ``(frames,)``.
    near_side
        ``"R"`` (camera on the walker's right) or ``"L"``: M is turned into the frame
        seen from that side (``frame_size_m − M`` for ``"L"``).
    frame_size_m
        ``(L, W)`` of the walkway frame.
    fraction, margin
        Planted-forefoot load fraction; a step touching the mat's border still anchors
        if it is as long as the whole steps (≥ 90 % of their median: only its side was
        clipped) and its peak lies ``margin`` sensels or more inside the sensing area; a
        step cut short along the walk does not (its peak may be a heel's).

    Returns
    -------
    numpy.ndarray
        ``(frames, 2, 3)`` (R, L) sub-sensel peaks (``m_refined_m``, z = 0), NaN where
        not anchored.
    """
    m = np.full((len(t_s), 2, 3), np.nan)
    size = np.asarray(frame_size_m, dtype=float)
    rows, cols = footprints.labels_.shape[-2:]
    whole = [s.length_m for s in footprints.steps_ if not s.on_edge]
    for s in footprints.steps_:
        fore = s.region_force_n[:, 2]
        if s.on_edge:            # cut by the mat's border: usable if only the side was
            r, c = s.m_sensel    # touched — as long as a whole step, peak well inside
            if (not whole or s.length_m < 0.9 * float(np.median(whole))
                    or min(r, c, rows - 1 - r, cols - 1 - c) < margin):
                continue
        if not fore.max() > 0:
            continue
        load = np.interp(t_s, footprints.times_s_, fore, left=0.0, right=0.0)
        xy = s.m_refined_m if near_side == "R" else size - s.m_refined_m
        m[load >= fraction * fore.max(), "RL".index(s.side)] = [*xy, 0.0]
    return m
