"""One pelvis trajectory from whichever pelvis markers each frame shows.

Event detection and the gait check measure the feet against the pelvis.  A sacral
marker that is occluded for part of the walk (Vicon exports with ``SACR`` gaps, a
one-sided stereo pair that sees the sacrum only from behind) used to be held constant
over its gaps, so the feet were measured against a point that stood still.  Here the
pelvis is the most-seen candidate (sacrum, PSIS mid-point, hip mid-point, ASIS
mid-point, then single pelvis markers: PSIS, ASIS, hip of either side), and each frame
it misses is taken from another candidate seen there, shifted by that candidate's
median offset from the reference over the frames both are seen (the pelvis moves
almost rigidly within a walk: the offset varies by the pelvis' few degrees of
rotation, a centimetre or two, against the heel's ±0.4 m excursion).
"""

from __future__ import annotations

import numpy as np

from gaitscope.data.motion import Motion

__all__ = ["PELVIS_CANDIDATES", "pelvis_point"]

PELVIS_CANDIDATES: tuple[tuple[str, ...], ...] = (
    ("sacrum",), ("psis_l", "psis_r"), ("mid_hip",), ("hip_l", "hip_r"), ("asis_l", "asis_r"),
    ("psis_l",), ("psis_r",), ("asis_l",), ("asis_r",), ("hip_l",), ("hip_r",))
"""Pelvis points in order of preference (canonical names)."""


def pelvis_point(motion: Motion) -> np.ndarray | None:
    """The pelvis trajectory ``(frames, 3)`` metres, NaN where no candidate is seen.

    Parameters
    ----------
    motion
        Canonical point names (:func:`gaitscope.skeleton.canonical_names`).

    Returns
    -------
    numpy.ndarray or None
        ``None`` when the motion holds none of :data:`PELVIS_CANDIDATES`.
    """
    tracks = [np.mean([motion[n] for n in names], axis=0)
              for names in PELVIS_CANDIDATES if all(n in motion for n in names)]
    if not tracks:
        return None
    seen = [np.isfinite(t).all(axis=1) for t in tracks]
    # the first of the best-seen candidates is the reference (preference breaks ties)
    best = max(s.sum() for s in seen)
    ref = next(i for i, s in enumerate(seen) if s.sum() >= 0.9 * best)
    out = np.array(tracks[ref])
    have = seen[ref].copy()
    for i in sorted(range(len(tracks)), key=lambda k: (k != ref, -seen[k].sum())):
        if i == ref or have.all():
            continue
        both = have & seen[i]
        take = seen[i] & ~have
        if both.sum() < 3 or not take.any():
            continue
        offset = np.median(out[both] - tracks[i][both], axis=0)
        out[take] = tracks[i][take] + offset
        have |= take
    return out
