"""Individual 3D gait skeleton from one image and the walkway's M points (seed 000 §2.2).

All points are in seed 000's O1-xyz (see :mod:`gaitscope.tactile.spatial`): metres,
Z < 0 in front of the camera, image-plane coordinates ``(x', y')`` with y' growing
*down* the image (seed 000 Table 1: ankles have the largest y').

The algorithm (seed 000, eqs. 3 and 7–13), per frame
    1. Plane 5 (the body's symmetry plane) lies at ``z5 = (z_MR + z_ML)/2`` (eq. 7).
    2. Shanks are equally long, so Planes 3 (right leg) and 4 (left leg) lie at
       ``z3 = 2 z5 l'_L / (l'_R + l'_L)``, ``z4 = 2 z5 l'_R / (l'_R + l'_L)`` with
       ``l'`` the image lengths A'K' (eqs. 8–9); A and K follow from eq. (3).
    3. The hidden hips H'_R, H'_L lie on the thigh lines through K'_R, K'_L with
       slopes k1, k2; equal thighs give ``l'_{H_L K_L} : l'_{H_R K_R} = z3 : z4``
       (eq. 10) and a level pelvis ``y'_{H_L} : y'_{H_R} = z3 : z4`` (eq. 11).
       Eqs. (12–13) write these two conditions for the line H'_R H'_L (slope k,
       intercept e); we solve (10)–(11) directly — with λ = z3/z4 and unit thigh
       directions u1, u2 pointing up the image, the right thigh's image length is
       ``a = (λ y'_{K_R} − y'_{K_L}) / (λ (u2_y − u1_y))`` and the left one's λa.  It is
       the same solution (the two conditions fix H'_R, H'_L uniquely), free of the
       OCR damage in eq. (13) (e.g. P6's ``y_{K_R} − y_{K_L} λ``) and of infinite
       slopes for vertical thighs.  H follows from eq. (3) on Planes 3 and 4.
    4. The upper limb "by the same algorithm" (§2.2): forearms E–W give Planes 1
       (right) and 2 (left) by eqs. (8–9), W and E by eq. (3), and the shoulders from
       the upper-arm slopes with a level shoulder line (Plane 7 ⊥ Y) as in step 3.
       Assumption: the arm planes' mean depth is Plane 5 (the seed's symmetry).
    5. S_C and H_C are the midpoints of the shoulders and the hips.

Thigh and upper-arm slopes
    Seed 000 Fig. 12 takes the thigh slope from the silhouettes' overlap quadrilateral,
    which needs the image itself.  We take the slopes from the hip / shoulder
    keypoints when given (only the *direction* K'→H' is used, not H' itself), or from
    explicit slopes ``dy'/dx'`` (e.g. measured on a silhouette as in Fig. 12).

Validity
    Steps 3–4 divide by ``u2_y − u1_y``: a frame whose two thighs are parallel in the
    image (mid-swing) is singular; the seed uses the frame of widest step (§2.1.1).
    Frames giving a non-positive image length are returned NaN.  Even at that frame
    eq. (11) is ill-conditioned: both thighs point up the image, so ``u2_y − u1_y`` is
    small, and the hips sit near the camera's height (y' ≈ 0).  On the walkway twin
    (bench/walkway_twin.py, exact keypoints, equal-load frames) shank and forearm come
    within ±14 mm (mean 3–6 mm), thigh and hip width from eqs. (10–13) are off by
    10–50 cm; ``proximal="keypoints"`` brings the thigh to ±17 mm.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["JOINTS_2D", "JOINTS_3D", "BONES", "WalkwaySkeleton", "plane5_depth",
           "pair_plane_depths", "back_project", "hidden_joints", "equal_proportion_model"]

_SRC = "tactile.skeleton"

JOINTS_2D = ("shoulder_r", "shoulder_l", "elbow_r", "elbow_l", "wrist_r", "wrist_l",
             "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r", "ankle_l")
"""Order of the image points given to :meth:`WalkwaySkeleton.solve`."""
JOINTS_3D = (*JOINTS_2D, "mid_shoulder", "mid_hip")
"""Order of :attr:`WalkwaySkeleton.joints_` (S, E, W, H, K, A, then S_C, H_C)."""
BONES = {"shoulder_width": ("shoulder_r", "shoulder_l"), "upper_arm": ("shoulder_r", "elbow_r"),
         "forearm": ("elbow_r", "wrist_r"), "hip_width": ("hip_r", "hip_l"),
         "thigh": ("hip_r", "knee_r"), "shank": ("knee_r", "ankle_r"),
         "trunk": ("mid_hip", "mid_shoulder")}
"""Seed 000 Tables 6–8's bones (plus the trunk S_C–H_C) → (joint, joint) in JOINTS_3D.
Left and right bones come out equal by construction, so the right one names each."""
_IX = {n: k for k, n in enumerate(JOINTS_3D)}


def plane5_depth(m_right: np.ndarray, m_left: np.ndarray) -> np.ndarray:
    """Z of Plane 5, seed 000 eq. (7): ``(z_MR + z_ML) / 2``.

    Parameters
    ----------
    m_right, m_left
        M points in O1, ``(..., 3)`` metres.

    Returns
    -------
    np.ndarray
        ``(...)``, metres (negative).
    """
    return (np.asarray(m_right, float)[..., 2] + np.asarray(m_left, float)[..., 2]) / 2


def pair_plane_depths(z5: np.ndarray, len_right: np.ndarray,
                      len_left: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Depths of a left/right pair of parallel planes, seed 000 eqs. (8–9).

    Parameters
    ----------
    z5
        Plane 5's Z, ``(...)``.
    len_right, len_left
        Image lengths of the same bone on the right and left (e.g. A'K'), ``(...)``.

    Returns
    -------
    z_right, z_left
        ``2 z5 l_L / (l_R + l_L)`` and ``2 z5 l_R / (l_R + l_L)``, ``(...)``.
    """
    s = np.asarray(len_right, float) + np.asarray(len_left, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 2 * z5 * len_left / s, 2 * z5 * len_right / s


def back_project(xy: np.ndarray, z: np.ndarray, focal_m: float) -> np.ndarray:
    """Image point on a plane of known depth → O1 point, seed 000 eq. (3).

    ``(X, Y, Z) = −γ (x', y', p)`` with ``γ = −z / p``.

    Parameters
    ----------
    xy
        Image-plane points ``(..., 2)``, metres.
    z
        Depth of their plane, ``(...)`` (broadcast against ``xy[..., 0]``).
    focal_m
        p, metres.

    Returns
    -------
    np.ndarray
        ``(..., 3)``.
    """
    xy = np.asarray(xy, float)
    s = np.asarray(z, float)[..., None] / focal_m
    return np.concatenate([xy * s, np.broadcast_to(s * focal_m, xy[..., :1].shape)], -1)


def _up(direction: np.ndarray) -> np.ndarray:
    """Unit image directions ``(..., 2)`` flipped to point up the image (y' < 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        u = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    return np.where(u[..., 1:2] > 0, -u, u)


def hidden_joints(mid_right: np.ndarray, mid_left: np.ndarray, dir_right: np.ndarray,
                  dir_left: np.ndarray, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image points of the hidden proximal joints (H' or S'), seed 000 eqs. (10–12).

    Parameters
    ----------
    mid_right, mid_left
        K'_R, K'_L (or E'_R, E'_L), ``(..., 2)``.
    dir_right, dir_left
        Directions of the bones K'→H' in the image, ``(..., 2)``, any length and sign
        (slope k → ``(1, k)``); flipped to point up the image.
    lam
        λ = z_right / z_left (eq. 13), ``(...)``.

    Returns
    -------
    right, left
        H'_R, H'_L, ``(..., 2)``; NaN where the solution is singular or puts a hip
        below its knee.
    """
    u1, u2 = _up(np.asarray(dir_right, float)), _up(np.asarray(dir_left, float))
    lam = np.asarray(lam, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (lam * mid_right[..., 1] - mid_left[..., 1]) / (lam * (u2[..., 1] - u1[..., 1]))
    a = np.where(np.isfinite(a) & (a > 0), a, np.nan)[..., None]
    return mid_right + a * u1, mid_left + lam[..., None] * a * u2


class WalkwaySkeleton:
    """Seed 000's skeleton from one image plus the walkway's M points, batched.

    Parameters
    ----------
    focal_m
        The focal length p of the image-plane coordinates, metres (seed 000: 0.027);
        must match the one used for the keypoints and the M points.
    proximal
        ``"paper"``: hips and shoulders from eqs. (10–13) (only the directions of the
        hip / shoulder keypoints, or the given slopes, are used).  ``"keypoints"``
        (beyond the paper): back-project the detected hip / shoulder keypoints onto
        their limb's plane (eq. 3) — well conditioned where eq. (11) is not (module
        notes), but it needs those keypoints, which the seed deems hidden.

    Attributes
    ----------
    joints_
        ``(frames, 14, 3)`` O1 metres, in :data:`JOINTS_3D` order.
    bone_lengths_m_
        Bone name (:data:`BONES`) → ``(frames,)`` metres.
    plane_depths_m_
        ``(frames, 5)``: Z of Planes 1–5 (right arm, left arm, right leg, left leg,
        symmetry plane).
    """

    def __init__(self, focal_m: float = 0.027, *, proximal: str = "paper") -> None:
        self.focal_m = focal_m
        self.proximal = proximal

    def solve(self, keypoints: np.ndarray, m_points: np.ndarray, *,
              thigh_slopes: np.ndarray | None = None,
              upper_arm_slopes: np.ndarray | None = None) -> WalkwaySkeleton:
        """Reconstruct the skeleton of every frame (seed 000, eqs. 3, 7–13).

        Parameters
        ----------
        keypoints
            Image-plane points in O1 metres, ``(frames, 12, 2)`` in :data:`JOINTS_2D`
            order (:func:`gaitscope.tactile.spatial.image_coordinates`).  Hips and
            shoulders are used only for the thigh / upper-arm directions and may be
            NaN when the slopes are given.
        m_points
            M_R and M_L in O1 (eq. 6), ``(frames, 2, 3)`` or ``(2, 3)`` for all frames.
        thigh_slopes, upper_arm_slopes
            Optional ``(frames, 2)`` image slopes ``dy'/dx'`` (right, left) of H'–K'
            and S'–E' (seed 000 Fig. 12); override the hip / shoulder keypoints.

        Returns
        -------
        WalkwaySkeleton
            ``self``, with ``joints_``, ``bone_lengths_m_`` and ``plane_depths_m_``.
        """
        p, kp, m, slopes_in = self._inputs(keypoints, m_points, thigh_slopes, upper_arm_slopes)
        n = kp.shape[0]
        # point-major 1-D arrays over frames: ~4x faster than strided (frames, 12) ops
        x, y = np.ascontiguousarray(kp[..., 0].T), np.ascontiguousarray(kp[..., 1].T)
        z5 = (m[:, 0, 2] + m[:, 1, 2]) / 2                       # eq. (7)
        out = np.empty((len(JOINTS_3D), 3, n))
        depths = np.empty((5, n))
        depths[4] = z5
        with np.errstate(divide="ignore", invalid="ignore"):
            # lower limb (eqs. 8-13), then the upper limb by the same algorithm (§2.2)
            for dist, mid, prox, dname, col in ((10, 8, 6, "thigh_slopes", 2),
                                                (4, 2, 0, "upper_arm_slopes", 0)):
                depths[col], depths[col + 1] = self._limb(x, y, z5, p, (dist, mid, prox),
                                                          slopes_in.get(dname), out)
        out[12] = (out[0] + out[1]) / 2
        out[13] = (out[6] + out[7]) / 2
        self.joints_ = out.transpose(2, 0, 1)
        self.plane_depths_m_ = depths.T
        self.bone_lengths_m_ = {}
        for bone, (j, k) in BONES.items():
            dv = out[_IX[j]] - out[_IX[k]]
            self.bone_lengths_m_[bone] = np.sqrt(dv[0] ** 2 + dv[1] ** 2 + dv[2] ** 2)
        return self

    def _inputs(self, keypoints: np.ndarray, m_points: np.ndarray,
                thigh_slopes: np.ndarray | None, upper_arm_slopes: np.ndarray | None
                ) -> tuple[float, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """The checked focal length, keypoints ``(frames, 12, 2)``, M points
        ``(frames, 2, 3)`` and given slopes (name → ``(2, frames)``)."""
        p = float(self.focal_m) if np.isscalar(self.focal_m) else np.nan
        if not (np.isfinite(p) and p > 0):
            raise InvalidInput(f"must be finite and > 0, got {self.focal_m!r}", source=_SRC,
                               field="focal_m")
        if self.proximal not in ("paper", "keypoints"):
            raise InvalidInput(f"expected 'paper' or 'keypoints', got {self.proximal!r}",
                               source=_SRC, field="proximal")
        kp = np.asarray(keypoints, float)
        if kp.ndim != 3 or kp.shape[1:] != (12, 2):
            raise InvalidInput(f"expected (frames, 12, 2), got {kp.shape}", source=_SRC,
                               field="keypoints")
        n = kp.shape[0]
        m = np.asarray(m_points, float)
        if m.shape == (2, 3):
            m = np.broadcast_to(m, (n, 2, 3))
        if m.shape != (n, 2, 3):
            raise InvalidInput(f"expected ({n}, 2, 3) or (2, 3), got {m.shape}", source=_SRC,
                               field="m_points")
        if (m[..., 2] >= 0).any():
            raise InvalidInput("M points must lie in front of the camera (Z < 0 in O1)",
                               source=_SRC, field="m_points")
        slopes_in = {}
        for name, slopes in (("thigh_slopes", thigh_slopes),
                             ("upper_arm_slopes", upper_arm_slopes)):
            if slopes is not None:
                k = np.asarray(slopes, float)
                if k.shape != (n, 2):
                    raise InvalidInput(f"expected ({n}, 2), got {k.shape}", source=_SRC,
                                       field=name)
                slopes_in[name] = np.ascontiguousarray(k.T)
        return p, kp, m, slopes_in

    def _limb(self, x: np.ndarray, y: np.ndarray, z5: np.ndarray, p: float,
              joints: tuple[int, int, int], slopes: np.ndarray | None, out: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """One limb pair (legs or arms) of every frame: its planes' depths (eqs. 8–9) and,
        written into ``out (14, 3, frames)``, its joints (eq. 3).

        ``x, y`` are ``(12, frames)`` image points; ``joints`` the :data:`JOINTS_2D` rows
        of the right distal, middle and proximal joints (the left ones follow each);
        ``slopes (2, frames)`` the given proximal segments' slopes, or ``None``.
        Returns the right and left planes' depths ``(frames,)``.
        """
        dist, mid, prox = joints
        l_r = np.sqrt((x[dist] - x[mid]) ** 2 + (y[dist] - y[mid]) ** 2)
        l_l = np.sqrt((x[dist + 1] - x[mid + 1]) ** 2 + (y[dist + 1] - y[mid + 1]) ** 2)
        c = 2 * z5 / (l_r + l_l)
        z = (c * l_l, c * l_r)                                   # eqs. (8-9)
        if self.proximal == "keypoints":
            hx, hy = (x[prox], x[prox + 1]), (y[prox], y[prox + 1])
        else:
            hx, hy = _proximal_paper(x, y, mid, prox, z, slopes)
        for s in (0, 1):                                         # eq. (3)
            g = z[s] / p
            for j, (jx, jy) in ((dist, (x[dist + s], y[dist + s])),
                                (mid, (x[mid + s], y[mid + s])),
                                (prox, (hx[s], hy[s]))):
                out[j + s, 0] = jx * g
                out[j + s, 1] = jy * g
                out[j + s, 2] = z[s]
        return z


def _proximal_paper(x: np.ndarray, y: np.ndarray, mid: int, prox: int,
                    z: tuple[np.ndarray, np.ndarray], slopes: np.ndarray | None
                    ) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Image points ``(x', y')`` of the right and left proximal joints, eqs. (10–12).

    The frame-major form of :func:`hidden_joints` used by :meth:`WalkwaySkeleton.solve`:
    from the middle joints, along the segments' upward unit directions (the given
    ``slopes (2, frames)``, else the proximal keypoints' directions), at distances ``a``
    and ``λa`` (``λ = z_R / z_L``, eq. 13) that put both joints at one height; NaN where
    ``a`` is not positive.  ``x, y`` are ``(12, frames)``, ``z`` the two planes' depths.
    """
    ux, uy = [], []
    for s in (0, 1):
        if slopes is not None:
            dx, dy = np.ones(x.shape[1]), slopes[s]
        else:
            dx, dy = x[prox + s] - x[mid + s], y[prox + s] - y[mid + s]
        w = np.where(dy > 0, -1.0, 1.0) / np.sqrt(dx * dx + dy * dy)
        ux.append(dx * w)
        uy.append(dy * w)
    lam = z[0] / z[1]
    a = (lam * y[mid] - y[mid + 1]) / (lam * (uy[1] - uy[0]))
    a[~(a > 0)] = np.nan
    b = lam * a
    return ((x[mid] + a * ux[0], x[mid + 1] + b * ux[1]),
            (y[mid] + a * uy[0], y[mid + 1] + b * uy[1]))


def equal_proportion_model(template: np.ndarray, bone_lengths_m: Mapping[str, float]
                           ) -> np.ndarray:
    """Scale a template skeleton to individual bone lengths (equal-proportion model).

    The template's bone *directions* are kept and each bone gets its measured length,
    from the root H_C outwards: hips at ``H_C ± ½ hip_width`` along H_L→H_R, then
    thigh and shank; S_C along the template's trunk (length ``trunk`` if given, else
    the template's); shoulders at ``S_C ± ½ shoulder_width``, then upper arm and
    forearm.  Left and right get the same lengths (seed 000's assumption 2).

    Parameters
    ----------
    template
        ``(..., 14, 3)`` in :data:`JOINTS_3D` order, any pose and size.
    bone_lengths_m
        Bone name (:data:`BONES`) → length, metres; all but ``trunk`` required.

    Returns
    -------
    np.ndarray
        ``(..., 14, 3)``, H_C where the template's is.
    """
    t = np.asarray(template, float)
    if t.ndim < 2 or t.shape[-2:] != (len(JOINTS_3D), 3):
        raise InvalidInput(f"expected (..., {len(JOINTS_3D)}, 3), got {t.shape}", source=_SRC,
                           field="template")
    need = [b for b in BONES if b != "trunk" and b not in bone_lengths_m]
    if need:
        raise InvalidInput(f"missing bone lengths: {', '.join(need)}", source=_SRC,
                           field="bone_lengths_m")
    L = {b: float(v) for b, v in bone_lengths_m.items()}
    if any(not (np.isfinite(v) and v > 0) for v in L.values()):
        raise InvalidInput(f"bone lengths must be finite and > 0, got {L}", source=_SRC,
                           field="bone_lengths_m")

    def unit(a: str, b: str) -> np.ndarray:
        d = t[..., _IX[b], :] - t[..., _IX[a], :]
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    out = np.empty_like(t)
    out[..., _IX["mid_hip"], :] = t[..., _IX["mid_hip"], :]
    trunk = L.get("trunk")
    if trunk is None:
        trunk = np.linalg.norm(t[..., _IX["mid_shoulder"], :] - t[..., _IX["mid_hip"], :],
                               axis=-1, keepdims=True)
    out[..., _IX["mid_shoulder"], :] = (out[..., _IX["mid_hip"], :]
                                        + trunk * unit("mid_hip", "mid_shoulder"))
    for centre, pair, width, chain in (("mid_hip", "hip", "hip_width", (("knee", "thigh"),
                                                                        ("ankle", "shank"))),
                                       ("mid_shoulder", "shoulder", "shoulder_width",
                                        (("elbow", "upper_arm"), ("wrist", "forearm")))):
        across = unit(f"{pair}_l", f"{pair}_r")
        for s, sign in (("r", 1.0), ("l", -1.0)):
            out[..., _IX[f"{pair}_{s}"], :] = (out[..., _IX[centre], :]
                                               + sign * L[width] / 2 * across)
            prev = f"{pair}_{s}"
            for joint, bone in chain:
                name = f"{joint}_{s}"
                out[..., _IX[name], :] = out[..., _IX[prev], :] + L[bone] * unit(prev, name)
                prev = name
    return out
