"""The twin's body surface: capsules around the skeleton, and rays against them.

Every virtual sensor that needs to know what the body hides or where its surface is
(marker occlusion in cameras, the depth image of an RGB-D camera) uses these
capsules: a segment between two joint centres, swept by a sphere of the segment's
radius.  Radii are for a 1.75 m adult and scale with height; they approximate
segment girths (thigh ~0.15 m across, shank ~0.10 m, trunk ~0.26 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data import Motion
from gaitscope.errors import InvalidInput

__all__ = ["Capsule", "BODY_CAPSULES", "capsules_at", "ray_capsule_hits", "hidden_by_body",
           "occluded"]


@dataclass(frozen=True)
class Capsule:
    """A body segment's surface: the points within ``radius_m`` of segment ``a``–``b``."""

    name: str
    a: str
    b: str
    radius_m: float


BODY_CAPSULES: tuple[Capsule, ...] = (
    *(Capsule(f"foot_{s}", f"heel_{s}", f"toe_{s}", 0.035) for s in "lr"),
    *(Capsule(f"shank_{s}", f"knee_{s}", f"ankle_{s}", 0.05) for s in "lr"),
    *(Capsule(f"thigh_{s}", f"hip_{s}", f"knee_{s}", 0.075) for s in "lr"),
    Capsule("pelvis", "hip_l", "hip_r", 0.10),
    Capsule("trunk", "mid_hip", "mid_shoulder", 0.13),
    *(Capsule(f"upper_arm_{s}", f"shoulder_{s}", f"elbow_{s}", 0.045) for s in "lr"),
    *(Capsule(f"forearm_{s}", f"elbow_{s}", f"wrist_{s}", 0.035) for s in "lr"),
    Capsule("head", "neck", "head", 0.10),
)
"""The capsules of a full body, radii for a 1.75 m adult."""


def capsules_at(motion: Motion, frames: int | slice | np.ndarray,
                capsules: tuple[Capsule, ...] = BODY_CAPSULES, *, height_m: float = 1.75
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """End points and radii of the capsules whose joints ``motion`` has.

    Parameters
    ----------
    motion
        Joint trajectories with canonical names.
    frames
        A frame index (gives ``(M, 3)`` end points) or a slice / index array (gives
        ``(F, M, 3)``).
    capsules
        Which capsules; those naming a joint ``motion`` lacks are skipped.
    height_m
        Subject height; radii scale with ``height_m / 1.75``.

    Returns
    -------
    a, b, radius
        End points ``(..., M, 3)`` in metres and radii ``(M,)``.
    """
    keep = [c for c in capsules if c.a in motion and c.b in motion]
    if not keep:
        raise InvalidInput("motion has none of the joints the body capsules need",
                           source="sim.body", field="names")
    ia = [motion.index(c.a) for c in keep]
    ib = [motion.index(c.b) for c in keep]
    pos = motion.positions[frames]
    r = np.array([c.radius_m for c in keep]) * (height_m / 1.75)
    return pos[..., ia, :], pos[..., ib, :], r


def ray_capsule_hits(origins: np.ndarray, dirs: np.ndarray, a: np.ndarray, b: np.ndarray,
                     radius: np.ndarray) -> np.ndarray:
    """Distance along each ray to its first entry into each capsule.

    Solves ``|p(t) − q(s)| = r`` for the ray ``p(t) = o + t d`` against the cylinder of
    each segment, then against the two end spheres, and keeps the smallest ``t > 0``.

    Parameters
    ----------
    origins
        Ray origins ``(N, 3)`` or one ``(3,)`` shared by all rays.
    dirs
        Unit ray directions ``(N, 3)``.
    a, b
        Capsule end points ``(M, 3)``.
    radius
        Capsule radii ``(M,)``.

    Returns
    -------
    numpy.ndarray
        ``(N, M)`` distances, ``inf`` where the ray misses (or the capsule has NaN ends).
    """
    o = np.broadcast_to(np.asarray(origins, float), np.shape(dirs))[:, None, :]   # (N,1,3)
    d = np.asarray(dirs, float)[:, None, :]                                      # (N,1,3)
    a = np.asarray(a, float)[None]
    b = np.asarray(b, float)[None]                                               # (1,M,3)
    r = np.asarray(radius, float)[None]                                          # (1,M)
    ba = b - a
    length2 = np.einsum("...k,...k", ba, ba)
    oa = o - a
    bd = np.einsum("...k,...k", ba, d)
    boa = np.einsum("...k,...k", ba, oa)
    dd = np.einsum("...k,...k", d, d)
    doa = np.einsum("...k,...k", d, oa)
    oaoa = np.einsum("...k,...k", oa, oa)
    best = np.full(np.broadcast_shapes(bd.shape, r.shape), np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        # infinite cylinder around the axis, then keep hits between the end caps
        qa = length2 * dd - bd * bd
        qb = length2 * doa - boa * bd
        qc = length2 * oaoa - boa * boa - r * r * length2
        disc = qb * qb - qa * qc
        t = (-qb - np.sqrt(disc)) / qa
        s = boa + t * bd
        ok = (disc >= 0) & (t > 0) & (s > 0) & (s < length2)
        best = np.where(ok, t, best)
        # end spheres
        for centre in (a, b):
            oc = o - centre
            hb = np.einsum("...k,...k", d, oc)
            hc = np.einsum("...k,...k", oc, oc) - r * r
            h = hb * hb - dd * hc
            ts = (-hb - np.sqrt(h)) / dd
            best = np.where((h >= 0) & (ts > 0) & (ts < best), ts, best)
    return np.where(np.isnan(best), np.inf, best)


def hidden_by_body(points: np.ndarray, viewpoint: np.ndarray,
                   capsules: tuple[np.ndarray, np.ndarray, np.ndarray], *,
                   skin_m: float = 0.02, on_axis_m: float = 1e-6) -> np.ndarray:
    """Whether the body hides each point from ``viewpoint``, frame by frame.

    The ray from the viewpoint enters a capsule more than ``skin_m`` before the
    point, refined for points *inside* a capsule, which the
    twin's landmarks often are (``knee_lat_r`` lies 5 cm from the knee centre, inside
    the thigh's 7.5 cm end sphere; ears inside the head): such a point is taken to lie
    on that capsule's surface, so the capsule hides it only when the point faces away
    from the viewpoint (outward normal · direction to the viewpoint < 0), and never
    when the point is on the capsule's axis (a joint centre: hidden by other segments
    only).

    Parameters
    ----------
    points
        ``(F, P, 3)`` points, metres; NaN points are not reported hidden.
    viewpoint
        ``(3,)`` optical centre.
    capsules
        From :func:`capsules_at` for the same ``F`` frames.
    skin_m
        Depth tolerance: entries closer than this before the point do not hide it.
    on_axis_m
        A point this close to a capsule's axis is one of its joint centres.

    Returns
    -------
    numpy.ndarray
        ``(F, P)`` booleans.
    """
    a, b, r = capsules
    eye = np.asarray(viewpoint, dtype=float)
    pts = np.asarray(points, dtype=float)
    hidden = np.zeros(pts.shape[:2], dtype=bool)
    for lo in range(0, pts.shape[0], _BLOCK_FRAMES):     # bounds the (F, P, M, 3) arrays
        blk = slice(lo, lo + _BLOCK_FRAMES)
        hidden[blk] = _hidden_block(pts[blk], eye, a[blk], b[blk], r, skin_m, on_axis_m)
    return hidden


_BLOCK_FRAMES = 256


def _hidden_block(pts: np.ndarray, eye: np.ndarray, a: np.ndarray, b: np.ndarray,
                  r: np.ndarray, skin_m: float, on_axis_m: float) -> np.ndarray:
    ab = (b - a)[:, None]                                                   # (F, 1, M, 3)
    ap = pts[:, :, None, :] - a[:, None]                                    # (F, P, M, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip(np.einsum("fpmk,fqmk->fpm", ap, ab) / np.einsum("fqmk,fqmk->fqm", ab, ab),
                    0.0, 1.0)
        normal = ap - np.where(np.isnan(s), 0.0, s)[..., None] * ab         # axis → point
        depth = np.linalg.norm(normal, axis=-1)                             # (F, P, M)
        vec = pts - eye
        dist = np.linalg.norm(vec, axis=-1)
        dirs = vec / dist[..., None]
        facing = np.einsum("fpmk,fpk->fpm", normal, -vec) > 0
    exempt = (depth < r) & ((depth <= on_axis_m) | facing)
    ok = np.isfinite(dirs).all(axis=-1)
    hidden = np.zeros(pts.shape[:2], dtype=bool)
    for f in np.flatnonzero(ok.any(axis=1)):
        k = ok[f]
        t = ray_capsule_hits(eye, dirs[f, k], a[f], b[f], r)                # (N, M)
        hidden[f, k] = ((t < dist[f, k, None] - skin_m) & ~exempt[f, k]).any(axis=1)
    return hidden


def occluded(points: np.ndarray, viewpoint: np.ndarray, a: np.ndarray, b: np.ndarray,
             radius: np.ndarray, *, skin_m: float = 0.02) -> np.ndarray:
    """:func:`hidden_by_body` for one frame: points ``(P, 3)``, capsules ``(M, 3)`` → ``(P,)``."""
    pts = np.asarray(points, dtype=float)[None]
    return hidden_by_body(pts, viewpoint, (np.asarray(a)[None], np.asarray(b)[None],
                                           np.asarray(radius)), skin_m=skin_m)[0]
