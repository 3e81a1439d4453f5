"""Which side of the walker the camera stands on, from the footprints themselves.

Seed 000's geometry needs to know the camera's side: the near foot of the image is the
walker's right when the camera stands on the right.  Given the wrong side, every bone
comes out wrong (on the twin a hip 0.73 m wide, a foot 1.28 m long) with nothing to
show it.  The walkway says where each foot stood; the camera shows where it stood in
the image.  Mapping each footprint's pressure peak M into the image through the
homography of the frame's corners (O2: a = (0, W), b = (0, 0), c = (L, 0), d = (L, W)),
as seen from either side (``frame_size − M`` from the left, as
:func:`~gaitscope.tactile.bone_fit.forefoot_anchors` turns it), only the true side
puts M under the foot that made the print: from the other, the prints land half a
walkway away.
"""

from __future__ import annotations

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.tactile.footprints import FootprintAnalysis

__all__ = ["footprint_offsets_px"]


def _foot_px(keypoints: Keypoints2D, side: str) -> np.ndarray:
    """The foot's image point ``(frames, 2)``: mean of its toe, heel and ankle seen."""
    names = [f"{p}_{side.lower()}" for p in ("toe", "heel", "ankle")]
    idx = [keypoints.names.index(n) for n in names if n in keypoints.names]
    if not idx:
        return np.full((keypoints.n_frames, 2), np.nan)
    xy = keypoints.xy[0][:, idx]
    seen = np.isfinite(xy).all(axis=-1)
    with np.errstate(invalid="ignore"):
        return np.where(seen.any(axis=1)[:, None],
                        np.nansum(np.where(seen[..., None], xy, 0), axis=1)
                        / np.maximum(seen.sum(axis=1), 1)[:, None], np.nan)


def footprint_offsets_px(footprints: FootprintAnalysis, camera_start_s: float,
                         keypoints: Keypoints2D, corners_px: np.ndarray,
                         frame_size_m: tuple[float, float], *, load_fraction: float = 0.5
                         ) -> dict[str, float]:
    """How far, in the image, each footprint lands from the foot that made it, for a
    camera on either side.

    Parameters
    ----------
    footprints
        The fitted walkway analysis (its steps, with M and their loads over time).
    camera_start_s
        Walkway time of the camera's frame 0 (temporal fusion's T1 offset).
    keypoints
        The camera's 2D joints (canonical names with toes, heels or ankles).
    corners_px
        a', b', c', d' in the image, ``(4, 2)`` pixels.
    frame_size_m
        ``(L, W)`` of the walkway frame.
    load_fraction
        A step's frames with at least this fraction of its peak load count (the foot is
        planted).

    Returns
    -------
    dict
        ``"R"`` and ``"L"`` → median pixel distance over the whole steps between M's
        image and the keypoints of its foot (NaN when no step is seen planted).
    """
    import cv2

    L, W = (float(v) for v in frame_size_m)
    frame = np.float32([[0, W], [0, 0], [L, 0], [L, W]])
    H = cv2.getPerspectiveTransform(frame, np.float32(corners_px))
    feet = {s: _foot_px(keypoints, s) for s in "RL"}
    size = np.array([L, W])
    out: dict[str, list[float]] = {"R": [], "L": []}
    for step in footprints.steps_:
        if step.on_edge:
            continue
        load = np.asarray(step.force_n, float)
        if not load.max() > 0:
            continue
        t = footprints.times_s_[load >= load_fraction * load.max()]
        k = np.rint((t - camera_start_s) * keypoints.rate_hz).astype(int)
        k = k[(k >= 0) & (k < keypoints.n_frames)]
        foot = feet[step.side][k]
        foot = foot[np.isfinite(foot).all(axis=1)]
        if not len(foot):
            continue
        seen_at = np.median(foot, axis=0)
        for side, xy in (("R", step.m_refined_m), ("L", size - step.m_refined_m)):
            m_px = cv2.perspectiveTransform(np.float32([[xy]]), H)[0, 0]
            out[side].append(float(np.linalg.norm(m_px - seen_at)))
    return {s: float(np.median(v)) if v else float("nan") for s, v in out.items()}
