"""Floor plane, the human body frame {H} and the canonical transform.

- :func:`fit_floor` — robust plane fit (RANSAC, then least squares on the inliers);
  :func:`floor_from_feet` applies it to the still sole points of a walk.
- :func:`body_frame` — the human body coordinate system {H} of seed 001, eq. (2);
  :func:`to_body_frame` expresses a :class:`~gaitscope.data.Motion` in it.
- :func:`canonical_transform` — seed 001, eq. (1): ``{E}S = {E}T{C} {C}S``.

Reading of seed 001, eq. (2) (the OCR'd text is damaged in two places):

- ``V1 = (P_RASI − P_LASI) / ‖P_RASI − P_LASI‖`` (the parentheses are lost in the
  scan): the unit vector from the left to the right pelvis point;
- ``V2 = (o(t) − o(t−1)) / ‖o(t) − o(t−1)‖`` with ``o = (P_RASI + P_LASI) / 2``: the
  direction of travel of the pelvis centre (backward difference; frame 0 uses the
  difference of frames 1 and 0);
- the scan reads ``ŷ_h = V1 × V2`` and ``ẑ_h = x̂_h × ŷ_h``; that makes
  ``ẑ_h = −V2⊥`` (backward) whatever the sign of V1, contradicting the text and
  Fig. 4(c), which call ẑ_h the *forward* body direction.  We read
  ``ŷ_h = (V2 × V1) / ‖V2 × V1‖``, which keeps {H} right-handed and makes
  ``ẑ_h = x̂_h × ŷ_h = V2⊥`` forward.  So {H} is camera-like: **x̂_h to the right,
  ŷ_h down, ẑ_h forward**.

Without pelvis markers the hip joint centres stand in for RASI/LASI (both lie on the
pelvis' lateral axis in a rigid pelvis); pass ``pelvis_points=("asis_l", "asis_r")``
for the seed's literal markers.  Our variant with a known floor normal replaces V2 by
the floor (``ŷ_h`` is minus the floor normal made orthogonal to x̂_h), which removes
the tilt of {H} from the pelvis' vertical bobbing and is defined when standing still.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput

__all__ = [
    "FOOT_POINTS",
    "fit_floor",
    "floor_from_feet",
    "body_frame",
    "to_body_frame",
    "canonical_transform",
    "rotation_onto_z",
    "z_up",
]

FOOT_POINTS: tuple[str, ...] = ("heel_l", "toe_l", "heel_r", "toe_r")
"""Sole points used by :func:`floor_from_feet`."""


def _unit(v: np.ndarray) -> np.ndarray:
    """Unit vectors along the last axis; NaN where the length is 0 or NaN."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / np.where(n > 0, n, 1.0), np.nan)


def _plane_lstsq(p: np.ndarray) -> tuple[np.ndarray, float]:
    """Total-least-squares plane through points ``(n, 3)``: ``normal · x = offset``."""
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    normal = vt[-1]
    return normal, float(normal @ c)


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def fit_floor(
    points: np.ndarray,
    *,
    threshold_m: float = 0.01,
    n_iter: int = 200,
    up: Sequence[float] | None = (0.0, 0.0, 1.0),
    seed: int | np.random.Generator | None = 0,
) -> tuple[np.ndarray, float]:
    """Fit a plane ``normal · x = offset_m`` robustly to 3D points.

    RANSAC over ``n_iter`` random triples picks the plane with most points within
    ``threshold_m``; the plane is then refitted by total least squares (SVD) to those
    inliers, whose choice is then refined around the refitted plane (at most 3 times),
    so noiseless points on a plane are recovered to rounding error and the result does
    not depend on which triples RANSAC happened to draw.

    Parameters
    ----------
    points
        Shape ``(n, 3)``, metres; rows with NaN are ignored.  At least 3 finite,
        non-collinear points.
    threshold_m
        Inlier distance of RANSAC, metres.
    n_iter
        Number of random triples tried.
    up
        The normal is oriented so that ``normal · up ≥ 0``; ``None`` keeps the SVD's
        sign.
    seed
        Seed or generator of the random triples (the default is deterministic).

    Returns
    -------
    normal : numpy.ndarray
        Unit normal, shape ``(3,)``.
    offset_m : float
        Signed distance of the plane from the origin along ``normal``, metres.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInput(f"expected shape (n, 3), got {p.shape}",
                           source="fit_floor", field="points")
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < 3:
        raise InvalidInput(f"need at least 3 finite points, got {len(p)}",
                           source="fit_floor", field="points")
    if not threshold_m > 0:
        raise InvalidInput(f"must be > 0, got {threshold_m}", source="fit_floor",
                           field="threshold_m")
    spread = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
    if spread[1] <= 1e-9 * max(spread[0], 1e-300):
        raise InvalidInput("points are collinear: no unique plane", source="fit_floor",
                           field="points")
    rng = _rng(seed)
    best = np.ones(len(p), dtype=bool)
    best_count = -1
    if len(p) > 3:
        triples = np.stack([rng.choice(len(p), 3, replace=False) for _ in range(n_iter)])
        a, b, c = p[triples[:, 0]], p[triples[:, 1]], p[triples[:, 2]]
        normals = np.cross(b - a, c - a)
        lengths = np.linalg.norm(normals, axis=1)
        ok = lengths > 1e-12
        normals = normals[ok] / lengths[ok, None]
        offsets = np.einsum("kj,kj->k", normals, a[ok])
        dist = np.abs(p @ normals.T - offsets)  # (n, k)
        counts = (dist <= threshold_m).sum(axis=0)
        if counts.size:
            k = int(np.argmax(counts))
            best, best_count = dist[:, k] <= threshold_m, int(counts[k])
    if best_count < 3:
        best = np.ones(len(p), dtype=bool)
    normal, offset = _plane_lstsq(p[best])
    for _ in range(3):  # re-select inliers around the refitted plane: order-independent
        again = np.abs(p @ normal - offset) <= threshold_m
        if again.sum() < 3 or np.array_equal(again, best):
            break
        best = again
        normal, offset = _plane_lstsq(p[best])
    if up is not None and normal @ np.asarray(up, dtype=float) < 0:
        normal, offset = -normal, -offset
    return normal, offset


def floor_from_feet(
    motion: Motion,
    *,
    names: Sequence[str] = FOOT_POINTS,
    still_fraction: float = 0.1,
    threshold_m: float = 0.005,
    seed: int | np.random.Generator | None = 0,
) -> tuple[np.ndarray, float]:
    """Floor plane from the sole points of a walk while they are still (stance).

    For each point in ``names`` the ``still_fraction`` of frames with the lowest speed
    is kept (a sole point is still only while it is on the floor); :func:`fit_floor`
    fits the plane.  The frame-free speed criterion works in any frame (lab, camera).
    The normal is oriented towards the body (``mid_hip``, else the mean of all points).

    Parameters
    ----------
    motion
        Positions ``(frames, points, 3)`` holding ``names``, at least 3 frames.
    names
        Sole points (default heels and toes).
    still_fraction
        Fraction of each point's frames taken as still, in ``(0, 1]``.  On the twin
        0.1 recovers the floor to 1e-4°; 0.3 lets rolling heels in (0.1–0.2° tilt).
    threshold_m
        RANSAC inlier distance, metres.

    Returns
    -------
    normal : numpy.ndarray
        Unit normal ``(3,)`` pointing up (towards the body).
    offset_m : float
        Plane offset: ``normal · x = offset_m`` on the floor.
    """
    if not 0 < still_fraction <= 1:
        raise InvalidInput(f"must be in (0, 1], got {still_fraction}",
                           source="floor_from_feet", field="still_fraction")
    if motion.n_frames < 3:
        raise InvalidInput(f"need at least 3 frames, got {motion.n_frames}",
                           source="floor_from_feet", field="positions")
    chosen = []
    for name in names:
        xyz = motion[name]
        speed = np.linalg.norm(np.gradient(xyz, axis=0), axis=1)
        ok = np.isfinite(speed)
        if ok.sum() == 0:
            continue
        k = max(1, int(round(still_fraction * ok.sum())))
        # the k slowest frames, ties (to 1e-12 m per frame) all in or all out, so that a
        # rigidly moved copy of the walk selects the same frames
        limit = np.sort(speed[ok])[k - 1] + 1e-12
        chosen.append(xyz[ok & (speed <= limit)])
    if not chosen:
        raise InvalidInput(f"no finite trajectory among {', '.join(names)}",
                           source="floor_from_feet", field="positions")
    normal, offset = fit_floor(np.concatenate(chosen), threshold_m=threshold_m, up=None,
                               seed=seed)
    body = motion["mid_hip"] if "mid_hip" in motion else motion.positions.reshape(-1, 3)
    if np.nanmean(body @ normal) - offset < 0:
        normal, offset = -normal, -offset
    return normal, offset


def floor_normal_of(motion: Motion, floor_normal: Sequence[float] | None, owner: str
                    ) -> np.ndarray:
    """Unit floor normal ``(3,)``: ``floor_normal`` checked and normalised, or fitted to the
    feet (:func:`floor_from_feet`) when ``None``."""
    if floor_normal is None:
        return floor_from_feet(motion)[0]
    n = np.asarray(floor_normal, dtype=float)
    if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) == 0:
        raise InvalidInput(f"expected a finite non-zero (3,) vector, got {n}",
                           source=owner, field="floor_normal")
    return n / np.linalg.norm(n)


def _pair(motion: Motion, names: Sequence[str], owner: str) -> tuple[np.ndarray, np.ndarray]:
    if len(names) != 2:
        raise InvalidInput(f"expected (left, right) names, got {tuple(names)}",
                           source=owner, field="pelvis_points")
    return motion[names[0]], motion[names[1]]


def body_frame(
    motion: Motion,
    *,
    pelvis_points: Sequence[str] = ("hip_l", "hip_r"),
    floor_normal: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The human body frame {H} per frame, seed 001, eq. (2).

    ``o = (P_R + P_L) / 2``, ``x̂_h = V1 = unit(P_R − P_L)``, ``V2 = unit(o(t) − o(t−1))``,
    ``ŷ_h = unit(V2 × V1)`` (down), ``ẑ_h = x̂_h × ŷ_h`` (forward); see the module
    docstring for why ``V2 × V1`` and not the scan's ``V1 × V2``.

    Parameters
    ----------
    motion
        Positions ``(frames, points, 3)``, metres, with the two ``pelvis_points``.
    pelvis_points
        ``(left, right)`` points standing for LASI/RASI: hip joint centres by default.
    floor_normal
        Unit up normal of the floor ``(3,)``, in ``motion``'s frame.  When given, V2 is
        not used: ``ŷ_h = −unit(n − (n·x̂_h) x̂_h)`` (our variant, free of the pelvis'
        vertical bobbing; ẑ_h is then horizontal).

    Returns
    -------
    R : numpy.ndarray
        Shape ``(frames, 3, 3)``; columns are ``x̂_h, ŷ_h, ẑ_h`` in ``motion``'s frame,
        so ``p_motion = R @ p_H + origin``.  NaN where a point is missing (or, with the
        velocity definition, where the pelvis does not move).
    origin : numpy.ndarray
        Shape ``(frames, 3)``, metres: ``o(t)``.
    """
    owner = "body_frame"
    left, right = _pair(motion, pelvis_points, owner)
    origin = 0.5 * (left + right)
    x = _unit(right - left)
    if floor_normal is not None:
        n = np.asarray(floor_normal, dtype=float)
        if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) == 0:
            raise InvalidInput(f"expected a finite non-zero (3,) vector, got {n}",
                               source=owner, field="floor_normal")
        n = n / np.linalg.norm(n)
        y = -_unit(n - (x @ n)[:, None] * x)
    else:
        if motion.n_frames < 2:
            raise InvalidInput("the velocity definition needs at least 2 frames",
                               source=owner, field="positions")
        d = np.diff(origin, axis=0)
        v2 = _unit(np.concatenate([d[:1], d], axis=0))
        y = _unit(np.cross(v2, x))
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1), origin


def to_body_frame(motion: Motion, **kwargs: object) -> Motion:
    """Express every point of ``motion`` in the body frame {H} (seed 001, eq. (2)).

    ``p_H = Rᵀ (p − o)`` with ``R, o`` from :func:`body_frame` (keyword arguments are
    passed on).  Returns a copy with ``frame="body"``; positions ``(frames, points, 3)``
    in metres along (right, down, forward).
    """
    R, origin = body_frame(motion, **kwargs)
    Rt = np.swapaxes(R, 1, 2)
    return motion.transform(Rt, -np.einsum("fij,fj->fi", Rt, origin), frame="body")


def canonical_transform(motion: Motion, T: np.ndarray, *, frame: str = "world") -> Motion:
    """Map a skeleton into the canonical frame {E}, seed 001, eq. (1).

    ``{E}S = {E}T{C} · {C}S``: ``T`` is the homogeneous camera-to-canonical transform
    (from SLAM or calibration), one ``(4, 4)`` or one per frame ``(frames, 4, 4)``.

    Parameters
    ----------
    motion
        Skeleton in the camera frame {C}, ``(frames, points, 3)``, metres.
    T
        ``(4, 4)`` or ``(frames, 4, 4)``; the top-left block must be a rotation.
    frame
        Label of the result.
    """
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4) or T.ndim not in (2, 3):
        raise InvalidInput(f"expected (4, 4) or (frames, 4, 4), got {T.shape}",
                           source="canonical_transform", field="T")
    R = T[..., :3, :3]
    eye = np.eye(3)
    if not np.allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=1e-6):
        raise InvalidInput("top-left 3×3 block is not a rotation",
                           source="canonical_transform", field="T")
    return motion.transform(R, T[..., :3, 3], frame=frame)


def rotation_onto_z(up: Sequence[float]) -> tuple[np.ndarray, float]:
    """The smallest rotation ``R (3, 3)`` taking the direction ``up (3,)`` onto +z, and
    its angle in radians (levelling a frame on a floor normal or on gravity)."""
    from scipy.spatial.transform import Rotation

    u = np.asarray(up, dtype=float)
    if u.shape != (3,) or not np.isfinite(u).all() or not np.linalg.norm(u) > 0:
        raise InvalidInput(f"expected a finite non-zero (3,) vector, got {u}",
                           source="rotation_onto_z", field="up")
    u = u / np.linalg.norm(u)
    axis = np.cross(u, [0.0, 0.0, 1.0])
    s, c = np.linalg.norm(axis), float(u[2])
    angle = float(np.arctan2(s, c))
    if s < 1e-12:                      # already up, or exactly down (turn about x)
        return (np.eye(3), 0.0) if c > 0 else (np.diag([1.0, -1.0, -1.0]), np.pi)
    return Rotation.from_rotvec(axis / s * angle).as_matrix(), angle


def z_up(motion: Motion) -> Motion:
    """``motion`` turned so that up is +z (gaitscope's lab frame), if it is not already.

    OpenSim and OpenCap files put up along +y.  Up is taken as the axis along which the
    hips (or pelvis markers) lie furthest from the feet, on average; its sign from the
    same vector.  A motion without such points, or without a frame that shows both, is
    returned as it is.
    """
    m = motion
    high = [n for n in ("mid_hip", "hip_l", "hip_r", "neck") if n in m]
    low = [n for n in ("heel_l", "heel_r", "ankle_l", "ankle_r", "toe_l", "toe_r") if n in m]
    if not high or not low:
        return m
    hi = m.positions[:, [m.index(n) for n in high]].reshape(-1, 3)
    lo = m.positions[:, [m.index(n) for n in low]].reshape(-1, 3)
    hi, lo = hi[np.isfinite(hi).all(axis=1)], lo[np.isfinite(lo).all(axis=1)]
    if not len(hi) or not len(lo):
        return m
    d = hi.mean(axis=0) - lo.mean(axis=0)
    axis = int(np.argmax(np.abs(d)))
    if axis == 2 and d[2] > 0:
        return m
    up = np.zeros(3)
    up[axis] = np.sign(d[axis])
    # rotation taking ``up`` to +z, keeping the first remaining axis as x
    x = np.zeros(3)
    x[0 if axis != 0 else 1] = 1.0
    y = np.cross(up, x)
    R = np.stack([x, y, up])                     # rows: new x, y, z in old coordinates
    return m.transform(R, np.zeros(3))
