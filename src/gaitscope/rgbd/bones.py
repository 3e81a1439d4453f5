"""Repairing occluded lifted joints with constant bone lengths (beyond seed 001).

Seed 001 (§II.A) back-projects each 2D keypoint with the depth read at its pixel.  A
joint hidden behind the other leg or the body takes the depth of the occluder, 10–30
cm too near; a window that slides off a thin shank takes the floor behind, too far.
Either way the error lies *along the joint's camera ray* ``u = X / |X|``: the 2D
keypoint is right, the range is wrong.  The legs' bones are rigid, so the range can be
recovered from a neighbour: the points of the ray at the bone length ``L`` from a
neighbour ``P`` are ``r u`` with ``r = u·P ± sqrt((u·P)² − |P|² + L²)`` (the point
closest to the sphere, ``r = u·P``, where the ray misses it).

:func:`repair_with_bones` works outward from the pelvis.  A joint is repaired where
its bone to its proximal joint breaks its length by more than a tolerance, or where
bones to its children do — two or more, or one whose child cannot be fixed alone (an
occluded knee between a visible hip and ankle).  Its candidates are those points of
its ray at the bone lengths from its proximal joint and from each child that agrees
with its own children; the one that breaks the fewest bones wins, then the least
summed misfit; where one bone cannot tell the two points apart (a leaf: heel, toe),
the farther — an occluded joint lies *behind* its occluder.  A pelvis centre that
breaks both hip bones while the hips agree with their knees (a hand in front of it)
is placed at the hips' midpoint on its ray.

Assumptions: the lifted points are joint centres (the lifter's surface offset applied),
the bones are rigid segments between them, and each bone's lifted length is right in
most frames, so a robust statistic over the recording (or the frames so far) gives it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["LEG_BONES", "WALKING_PROCESS_NOISE", "bone_lengths", "repair_with_bones",
           "process_noise_for", "BoneRepairer"]

_OWNER = "rgbd.bones"

#: The legs' bones ``(proximal, distal)`` in the order of the repair (outward from the
#: pelvis centre); each distal joint appears once, after its proximal one.
LEG_BONES: tuple[tuple[str, str], ...] = (
    ("mid_hip", "hip_l"), ("mid_hip", "hip_r"),
    ("hip_l", "knee_l"), ("hip_r", "knee_r"),
    ("knee_l", "ankle_l"), ("knee_r", "ankle_r"),
    ("ankle_l", "heel_l"), ("ankle_r", "heel_r"),
    ("ankle_l", "toe_l"), ("ankle_r", "toe_r"),
)

#: Walking ``q`` (m²/s³) of :class:`~gaitscope.rgbd.JointTracker` per joint: the pelvis
#: moves at almost constant velocity, the feet swing and stop at every step (twin, exact
#: 2D: smoothed median −25 %; tails and predictions through gaps no better).
WALKING_PROCESS_NOISE: dict[str, float] = {
    "mid_hip": 2.0, **{f"hip_{s}": 2.0 for s in "lr"}, **{f"knee_{s}": 8.0 for s in "lr"},
    **{f"ankle_{s}": 30.0 for s in "lr"}, **{f"heel_{s}": 30.0 for s in "lr"},
    **{f"toe_{s}": 30.0 for s in "lr"}, **{f"small_toe_{s}": 30.0 for s in "lr"},
}


def process_noise_for(names: Sequence[str], *, table: Mapping[str, float] | None = None,
                      default: float = 5.0) -> np.ndarray:
    """Per-joint process noise ``(points,)`` m²/s³ for ``JointTracker(process_noise=...)``.

    Parameters
    ----------
    names
        Joint names, in order.
    table
        Name → ``q``; default :data:`WALKING_PROCESS_NOISE`.
    default
        ``q`` of the joints not in ``table`` (the tracker's own default).
    """
    t = WALKING_PROCESS_NOISE if table is None else table
    return np.array([float(t.get(n, default)) for n in names])


def _bone_index(names: Sequence[str], bones: Sequence[tuple[str, str]]
                ) -> list[tuple[int, int, int]]:
    """``(bone number, proximal index, distal index)`` of the bones whose ends exist."""
    ix = {n: i for i, n in enumerate(names)}
    return [(b, ix[p], ix[d]) for b, (p, d) in enumerate(bones) if p in ix and d in ix]


def _pool_key(bone: tuple[str, str]) -> tuple[str, ...]:
    """The side-free name of a bone (``hip_l``–``knee_l`` → ``hip``–``knee``)."""
    return tuple(n[:-2] if n.endswith(("_l", "_r")) else n for n in bone)


def _check_points(points_c: np.ndarray, names: Sequence[str], where: str) -> np.ndarray:
    p = np.asarray(points_c, dtype=float)
    if p.ndim != 3 or p.shape[2] != 3 or p.shape[1] != len(names):
        raise InvalidInput(f"expected (frames, {len(names)}, 3) points, got shape {p.shape}",
                           source=where, field="points_c")
    return p


def bone_lengths(points_c: np.ndarray, names: Sequence[str], /, *,
                 bones: Sequence[tuple[str, str]] = LEG_BONES, pooled: bool = True,
                 band: float = 0.15) -> np.ndarray:
    """Robust length of each bone from lifted joints, metres.

    The length is the median of the bone's lifted lengths over the frames where both
    ends are finite, refined once: the median of the lengths within ``± band`` (relative)
    of that first median (frames where an end was occluded are left out).  With
    ``pooled``, the left and right bones share one length (their samples pooled).

    Parameters
    ----------
    points_c
        Lifted joints ``(frames, points, 3)``, metres, camera (or any rigid) frame,
        NaN where not lifted.
    names
        ``(points,)`` joint names.
    bones
        ``(proximal, distal)`` name pairs (default :data:`LEG_BONES`).
    pooled
        Share one length between a left and a right bone.
    band
        Relative half-width of the refinement window.

    Returns
    -------
    numpy.ndarray
        ``(len(bones),)`` lengths, metres; NaN for a bone never seen (or a missing name).
    """
    p = _check_points(points_c, names, f"{_OWNER}.bone_lengths")
    samples: dict[object, list[np.ndarray]] = {}
    keys = {}
    for b, i, j in _bone_index(names, bones):
        key = keys[b] = _pool_key(bones[b]) if pooled else b
        d = np.linalg.norm(p[:, j] - p[:, i], axis=-1)
        samples.setdefault(key, []).append(d[np.isfinite(d)])
    out = np.full(len(bones), np.nan)
    for b, key in keys.items():
        s = np.concatenate(samples[key])
        if s.size:
            m = np.quantile(s, 0.5, method="lower")               # a sample: in its band
            out[b] = np.median(s[np.abs(s - m) <= band * m])
    return out


def _ray_ranges(u: np.ndarray, centre: np.ndarray, length: np.ndarray | float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Farther and nearer ranges ``(n,)`` along unit rays ``u (n, 3)`` at ``length``
    from ``centre (n, 3)``; both the range of the ray's point closest to the sphere
    where the ray misses it."""
    b = np.einsum("ij,ij->i", u, centre)
    disc = b**2 - np.einsum("ij,ij->i", centre, centre) + np.asarray(length) ** 2
    root = np.sqrt(np.fmax(disc, 0.0))
    return b + root, b - root


def repair_with_bones(points_c: np.ndarray, names: Sequence[str], /, *,
                      lengths: np.ndarray | Mapping[tuple[str, str], float] | None = None,
                      bones: Sequence[tuple[str, str]] = LEG_BONES,
                      tolerance_m: float = 0.04, max_shift_m: float = 0.4,
                      root: str | None = "mid_hip") -> tuple[np.ndarray, np.ndarray]:
    """Move lifted joints that break their bone length along their camera rays.

    See the module docstring; one pass over ``bones`` in order, vectorised over frames.

    Parameters
    ----------
    points_c
        Lifted joints ``(frames, points, 3)``, metres, **camera frame** (the camera at
        the origin: each point lies on its keypoint's ray), NaN where not lifted.
    names
        ``(points,)`` joint names.
    lengths
        ``(len(bones),)`` bone lengths, metres, or a mapping ``(proximal, distal)`` →
        metres; default :func:`bone_lengths` of ``points_c`` (pooled left/right).
    bones
        ``(proximal, distal)`` pairs, each distal after its proximal joint.
    tolerance_m
        Largest accepted deviation from a bone's length, metres.
    max_shift_m
        Farthest a joint is moved along its ray, metres (occlusion errors are 0.1–0.3 m).
    root
        Joint checked against its children (``None``: trusted as lifted).

    Returns
    -------
    repaired : numpy.ndarray
        ``(frames, points, 3)`` joints, metres, camera frame (a copy).
    moved : numpy.ndarray
        ``(frames, points)`` bool, the joints that were moved.

    Examples
    --------
    >>> bone = ("hip_l", "knee_l")
    >>> knee = np.array([0.0, 0.36, 3.27])                 # 0.45 m from the hip
    >>> pts = np.array([[[0.0, 0.0, 3.0], knee * (1 - 0.2 / np.linalg.norm(knee))]])
    >>> fixed, moved = repair_with_bones(pts, bone, lengths=[0.45], bones=[bone], root=None)
    >>> np.round(fixed[0, 1], 6).tolist(), moved[0].tolist()
    ([0.0, 0.36, 3.27], [False, True])
    """
    where = f"{_OWNER}.repair_with_bones"
    p = _check_points(points_c, names, where).copy()
    if not (isinstance(tolerance_m, int | float) and tolerance_m >= 0):
        raise InvalidInput(f"expected a number ≥ 0, got {tolerance_m!r}", source=where,
                           field="tolerance_m")
    if lengths is None:
        L = bone_lengths(p, names, bones=bones)
    elif isinstance(lengths, Mapping):
        L = np.array([float(lengths.get(tuple(b), np.nan)) for b in bones])
    else:
        L = np.asarray(lengths, dtype=float)
        if L.shape != (len(bones),):
            raise InvalidInput(f"expected ({len(bones)},) lengths, got shape {L.shape}",
                               source=where, field="lengths")
    idx = _bone_index(names, bones)
    moved = np.zeros(p.shape[:2], dtype=bool)
    if root is not None and root in names:
        _repair_root(p, moved, list(names).index(root), idx, L, tolerance_m)
    for b, i, j in idx:
        if np.isfinite(L[b]):
            _repair_joint(p, moved, b, i, j, idx, L, tolerance_m, max_shift_m)
    return p, moved


def _misfit(a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    """``| |a − b| − L |`` ``(n,)``; 0 where an end is missing (no evidence)."""
    e = np.abs(np.linalg.norm(a - b, axis=-1) - length)
    return np.where(np.isfinite(e), e, 0.0)


def _keeps_children(p: np.ndarray, k: int, x: np.ndarray, idx: list[tuple[int, int, int]],
                    L: np.ndarray, tol: float) -> np.ndarray:
    """``(frames,)`` where joint ``k`` at ``x (frames, 3)`` keeps every bone to its
    lifted children (within ``tol``; a missing child or a leaf breaks nothing)."""
    ok = np.ones(len(p), dtype=bool)
    with np.errstate(invalid="ignore"):
        for b, i, c in idx:
            if i == k and np.isfinite(L[b]):
                ok &= ~(np.abs(np.linalg.norm(p[:, c] - x, axis=-1) - L[b]) > tol)
    return ok


def _fixable(p: np.ndarray, k: int, anchor: np.ndarray, length: float,
             idx: list[tuple[int, int, int]], L: np.ndarray, tol: float) -> np.ndarray:
    """``(frames,)`` where joint ``k`` has a point on its ray at ``length`` from
    ``anchor (frames, 3)`` that keeps every bone to its own children."""
    with np.errstate(invalid="ignore", divide="ignore"):
        u = p[:, k] / np.linalg.norm(p[:, k], axis=-1, keepdims=True)
        ok = np.zeros(len(p), dtype=bool)
        for r in _ray_ranges(u, anchor, length):
            x = u * r[:, None]
            fit = np.abs(np.linalg.norm(x - anchor, axis=-1) - length) <= tol
            ok |= fit & _keeps_children(p, k, x, idx, L, tol)
    return ok


def _repair_joint(p: np.ndarray, moved: np.ndarray, b: int, i: int, j: int,
                  idx: list[tuple[int, int, int]], L: np.ndarray, tol: float,
                  max_shift: float) -> None:
    """Repair (in place) the distal joint ``j`` of bone ``b`` from its proximal ``i``
    (module docstring); the lifted point is kept unless a candidate breaks fewer
    bones, or as many with a summed misfit smaller by more than ``tol``."""
    P, D = p[:, i], p[:, j]
    # a child vouches for j only where it agrees with all of its own children
    kids = []
    for b2, i2, j2 in idx:
        if i2 == j and np.isfinite(L[b2]):
            C = np.where(_keeps_children(p, j2, p[:, j2], idx, L, tol)[:, None],
                         p[:, j2], np.nan)
            kids.append((b2, j2, C))
    with np.errstate(invalid="ignore"):
        bad = np.abs(np.linalg.norm(D - P, axis=-1) - L[b]) > tol
        # broken child bones are j's fault if there are two or more (one move of j
        # beats one per child), or one that its child cannot fix alone
        n_kids = np.zeros(len(p), dtype=int)
        for b2, j2, C in kids:
            broken = np.abs(np.linalg.norm(C - D, axis=-1) - L[b2]) > tol
            n_kids += broken
            bad |= broken & ~_fixable(p, j2, D, L[b2], idx, L, tol)
        bad |= n_kids >= 2
    bad &= np.isfinite(D).all(axis=1) & np.isfinite(P).all(axis=1)
    if not bad.any():
        return
    rows = np.flatnonzero(bad)
    P, D = P[rows], D[rows]
    kids = [(b2, C[rows]) for b2, _, C in kids]
    u = D / np.linalg.norm(D, axis=-1, keepdims=True)
    far, near = [], []
    for centre, length in [(P, L[b])] + [(C, L[b2]) for b2, C in kids]:
        r_far, r_near = _ray_ranges(u, centre, length)
        far.append(u * r_far[:, None])
        near.append(u * r_near[:, None])
    cands = np.stack([D, *far, *near])                                  # (c, n, 3)
    with np.errstate(invalid="ignore"):
        fits = [_misfit(cands, P, L[b])] + [_misfit(cands, C, L[b2]) for b2, C in kids]
    n_broken = sum((e > tol).astype(float) for e in fits)               # (c, n)
    # fewest broken bones first, then the least summed misfit (metres / 100 < 1)
    cost = n_broken + np.fmin(sum(fits), 99.0) / 100.0
    # a nearer point must fit better: by tol / 2 where one bone cannot tell the two
    # points apart (a leaf), by rounding errors where the children can
    cost[1 + len(far):] += (1e-9 if kids else 0.5 * tol) / 100.0
    # the lifted point wins ties unless its summed misfit is worse by more than tol
    cost[0] = n_broken[0] + np.fmax(np.fmin(sum(fits)[0], 99.0) - tol, 0.0) / 100.0
    cost[~np.isfinite(cands).all(axis=-1)] = np.inf
    cost[np.linalg.norm(cands - D, axis=-1) > max_shift] = np.inf
    best = np.argmin(cost, axis=0)
    change = best > 0
    p[rows[change], j] = cands[best, np.arange(len(best))][change]
    moved[rows[change], j] = True


def _repair_root(p: np.ndarray, moved: np.ndarray, root: int,
                 idx: list[tuple[int, int, int]], L: np.ndarray, tol: float) -> None:
    """Re-place (in place) a root that breaks all its bones while its children agree
    with theirs: on its ray, at the projection of the children's mean."""
    kids = [(b, j) for b, i, j in idx if i == root and np.isfinite(L[b])]
    if len(kids) < 2:
        return
    R = p[:, root]
    with np.errstate(invalid="ignore"):
        suspect = np.ones(len(p), dtype=bool)
        for b, j in kids:
            suspect &= np.abs(np.linalg.norm(p[:, j] - R, axis=-1) - L[b]) > tol
            suspect &= _keeps_children(p, j, p[:, j], idx, L, tol)
    if not suspect.any():
        return
    mean = np.mean([p[suspect, j] for _, j in kids], axis=0)
    u = R[suspect] / np.linalg.norm(R[suspect], axis=-1, keepdims=True)
    p[suspect, root] = u * np.einsum("ij,ij->i", u, mean)[:, None]
    moved[suspect, root] = True


class BoneRepairer:
    """Streaming bone-length repair: lengths learnt online from the frames seen so far.

    Parameters
    ----------
    lengths
        Fixed ``(len(bones),)`` lengths, metres (``None``: learnt, see below).
    bones, tolerance_m, root
        See :func:`repair_with_bones`.
    history
        Frames kept to learn the lengths (:func:`bone_lengths` of the last ``history``
        unrepaired frames).
    min_frames
        Frames needed before repairing (earlier frames pass unchanged).

    Attributes
    ----------
    lengths_ : numpy.ndarray
        ``(len(bones),)`` lengths in use, metres.
    moved_ : numpy.ndarray
        ``(points,)`` bool, the joints the last :meth:`update` moved.
    """

    def __init__(self, *, lengths: np.ndarray | None = None,
                 bones: Sequence[tuple[str, str]] = LEG_BONES, tolerance_m: float = 0.04,
                 root: str | None = "mid_hip", history: int = 300, min_frames: int = 10
                 ) -> None:
        self.lengths = lengths
        self.bones = bones
        self.tolerance_m = tolerance_m
        self.root = root
        self.history = history
        self.min_frames = min_frames

    def reset(self, names: Sequence[str]) -> BoneRepairer:
        """Start a recording of joints ``names``; returns self."""
        if not (isinstance(self.history, int) and self.history >= 1):
            raise InvalidInput(f"expected an integer ≥ 1, got {self.history!r}",
                               source=f"{_OWNER}.BoneRepairer", field="history")
        self.names_ = tuple(names)
        self._buf = np.full((self.history, len(self.names_), 3), np.nan)
        self._n = 0
        self.lengths_ = (np.full(len(self.bones), np.nan) if self.lengths is None
                         else np.asarray(self.lengths, dtype=float))
        self.moved_ = np.zeros(len(self.names_), dtype=bool)
        return self

    def update(self, points_c: np.ndarray) -> np.ndarray:
        """Repair one frame of lifted joints ``(points, 3)`` (camera frame, metres);
        returns the repaired ``(points, 3)``."""
        if not hasattr(self, "names_"):
            raise InvalidInput("call reset(names) before update()",
                               source=f"{_OWNER}.BoneRepairer", field="update")
        p = np.asarray(points_c, dtype=float)
        if p.shape != (len(self.names_), 3):
            raise InvalidInput(f"expected ({len(self.names_)}, 3), got {p.shape}",
                               source=f"{_OWNER}.BoneRepairer", field="points_c")
        self._buf[self._n % self.history] = p
        self._n += 1
        if self._n < self.min_frames:
            self.moved_ = np.zeros(len(self.names_), dtype=bool)
            return p.copy()
        if self.lengths is None:
            self.lengths_ = bone_lengths(self._buf[:min(self._n, self.history)], self.names_,
                                         bones=self.bones)
        out, moved = repair_with_bones(p[None], self.names_, lengths=self.lengths_,
                                       bones=self.bones, tolerance_m=self.tolerance_m,
                                       root=self.root)
        self.moved_ = moved[0]
        return out[0]
