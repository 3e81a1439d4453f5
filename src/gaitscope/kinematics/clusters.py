"""Markers a walk lacks, rebuilt from the static trial through rigid marker clusters.

Labs often take the medial knee and ankle markers (and with them the lateral ones)
off after the static trial: OpenSim's gait2392 example walks with thigh and shank
clusters only.  Each such marker is expressed, in the static trial, in the frame of a
cluster of at least three markers on the same segment (the thigh's for the knee
markers, the shank's for the ankle markers); in the walk, the cluster's pose is fitted
frame by frame by least squares (Söderkvist & Wedin 1993, J Biomech 26:1473: the SVD
of the weighted cross-covariance, as Kabsch) and the marker is put back where it was
on the cluster.  The segment is taken as rigid: skin motion under the cluster moves the
rebuilt marker with it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput

__all__ = ["rigid_fit", "rebuild_markers"]


def rigid_fit(reference: np.ndarray, current: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation taking a cluster's reference shape onto each frame.

    Parameters
    ----------
    reference
        The cluster in its reference pose, ``(markers, 3)``.
    current
        The cluster frame by frame, ``(frames, markers, 3)``; NaN where unseen.

    Returns
    -------
    R, t
        ``(frames, 3, 3)`` and ``(frames, 3)`` with ``current ≈ R @ reference + t``,
        least squares over the markers seen; NaN in frames with fewer than three.
    """
    ref = np.asarray(reference, dtype=float)
    cur = np.asarray(current, dtype=float)
    w = np.isfinite(cur).all(axis=-1).astype(float)                      # (frames, k)
    n = w.sum(axis=1)
    ok = n >= 3
    cur0 = np.where(w[..., None] > 0, cur, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c_cur = np.einsum("fk,fki->fi", w, cur0) / n[:, None]
        c_ref = np.einsum("fk,ki->fi", w, ref) / n[:, None]
    a = ref[None] - c_ref[:, None]                                        # (frames, k, 3)
    b = (cur0 - c_cur[:, None]) * w[..., None]
    H = np.einsum("fki,fkj->fij", np.where(ok[:, None, None], a, 0.0),
                  np.where(ok[:, None, None], b, 0.0))
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("fji,fkj->fik", Vt, U)))         # det(V Uᵀ)
    D = np.zeros_like(H)
    D[:, 0, 0] = D[:, 1, 1] = 1.0
    D[:, 2, 2] = np.where(d == 0, 1.0, d)
    R = np.einsum("fji,fjk,flk->fil", Vt, D, U)                           # V D Uᵀ
    t = c_cur - np.einsum("fij,fj->fi", R, c_ref)
    R[~ok], t[~ok] = np.nan, np.nan
    return R, t


def _mean_pose(motion: Motion, names: Sequence[str]) -> np.ndarray:
    """Mean position ``(len(names), 3)`` over the frames that show all of ``names``."""
    pos = np.stack([motion[n] for n in names], axis=1)
    seen = np.isfinite(pos).all(axis=(1, 2))
    return pos[seen].mean(axis=0) if seen.any() else np.full((len(names), 3), np.nan)


def rebuild_markers(static: Motion, walk: Motion, clusters: Mapping[str, Sequence[str]],
                    carried: Mapping[str, str], *, source: str = "walk"
                    ) -> tuple[Motion, dict[str, str]]:
    """The walk with the markers it lacks rebuilt from the static trial (module notes).

    Parameters
    ----------
    static, walk
        The two trials, in one lab frame (metres).
    clusters
        Cluster name → its markers' labels (three or more, on one segment).
    carried
        Label of a marker → the cluster that carries it.  A marker is rebuilt when the
        walk does not have it (or never sees it) and the static sees it with three or
        more of its cluster's markers, which the walk has too.
    source
        Named in errors.

    Returns
    -------
    walk, rebuilt
        The walk with the rebuilt points (replacing a label the walk has but never
        sees), and label → the cluster it was rebuilt from.

    Raises
    ------
    InvalidInput
        A cluster names fewer than three markers.
    """
    rebuilt: dict[str, str] = {}
    out = walk
    for label, cluster in carried.items():
        members = [n for n in clusters.get(cluster, ()) if n in static and n in walk]
        if len(clusters.get(cluster, ())) < 3:
            raise InvalidInput(f"a cluster needs three markers or more, got "
                               f"{list(clusters.get(cluster, ()))}", source=source,
                               field=f"clusters.{cluster}")
        if label in out and np.isfinite(out[label]).all(axis=1).any():
            continue
        if label not in static or len(members) < 3:
            continue
        ref = _mean_pose(static, [*members, label])
        if not np.isfinite(ref).all():
            continue
        R, t = rigid_fit(ref[:-1], np.stack([walk[n] for n in members], axis=1))
        point = np.einsum("fij,j->fi", R, ref[-1]) + t
        if label in out:
            out = out.select([n for n in out.names if n != label])
        out = out.with_points(point[:, None], [label])
        rebuilt[label] = cluster
    return out, rebuilt
