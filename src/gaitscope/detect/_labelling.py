"""Naming marker tracks by matching them against a template (a projected static pose).

1. **Reference frame.** The frame most like the template (lowest truncated matching
   cost) is found.  There the template (marker pixels of the static pose projected
   through the same camera, or of a labelled frame) is shifted onto the detections by
   the translation most detections agree with (every template-point/detection pair
   votes; the score is the truncated squared distance), refined by the median offset
   of the matches; tracks and names are paired by the Hungarian method, gated at
   ``max_distance_px``.
2. **The other tracks** (markers back from an occlusion, or far from the template
   pose in the reference frame) are named among the names free over the whole
   track's life, repeatedly, most confident frame first: each free name is predicted
   in that frame from its own track if it was seen within ``_RECENT_FRAMES`` frames
   (constant-velocity extrapolation, gated at half ``max_distance_px``), else from
   the template shifted by the offsets of the markers already named there, weighted
   by their template distance to it (a local deformation of the template); Hungarian
   pairing again, gated at ``rejoin_distance_px``.
3. A pairing that is not clearly better than the track's next-best name and the
   name's next-best track (``ambiguity_ratio``, and by at least 4 px) is not made:
   such tracks stay unnamed (NaN), e.g. two markers a few pixels apart in this view
   (sacrum and PSIS seen from the side).

The template should show the subject inside the camera's view (record the static
trial in the capture volume); markers it shows outside the image are never named at
the reference frame.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.detect._blobs import _number
from gaitscope.errors import InvalidInput

__all__ = ["label_from_static", "label_tracks"]

_SOURCE = "detect.label_from_static"
_LOCAL_SCALE_PX = 60.0
"""Template distance over which a named marker's offset carries to a missing one."""
_MAX_REFERENCE_TRIES = 100
"""At most this many frames (evenly spread) are tried as the reference frame."""
_MIN_MARGIN_PX = 4.0
"""Besides the ratio, the next-best cost must exceed the best by this many pixels."""
_RECENT_FRAMES = 10
"""A name seen this close in time is predicted from its own track, not the template."""


def _inputs(tracks: object, template_xy: object, template_visible: object
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    trk = np.asarray(tracks, dtype=float)
    if trk.ndim == 2:
        trk = trk[None]
    if trk.ndim != 3 or trk.shape[-1] != 2:
        raise InvalidInput(f"expected (frames, tracks, 2) or (detections, 2), got shape "
                           f"{trk.shape}", source=_SOURCE, field="tracks")
    tpl = np.asarray(template_xy, dtype=float)
    if tpl.ndim != 2 or tpl.shape[1] != 2:
        raise InvalidInput(f"expected (markers, 2), got shape {tpl.shape}", source=_SOURCE,
                           field="template_xy")
    if np.isinf(tpl).any() or np.isinf(trk).any():
        raise InvalidInput("contains infinite values (use NaN for missing)", source=_SOURCE,
                           field="template_xy" if np.isinf(tpl).any() else "tracks")
    vis = None
    if template_visible is not None:
        vis = np.asarray(template_visible)
        if vis.shape != (len(tpl),) or vis.dtype != bool:
            raise InvalidInput(f"expected ({len(tpl)},) bools, got {vis.dtype} of shape "
                               f"{vis.shape}", source=_SOURCE, field="template_visible")
    return trk, tpl, vis


def _register(points: np.ndarray, tpl: np.ndarray, gate: float, max_shift: float = np.inf
              ) -> tuple[np.ndarray, float]:
    """Translation ``(2,)`` taking the template onto most of ``points``, and its score.

    The score is the sum over template points of the squared distance to the nearest
    point, truncated at ``gate²`` (so unmatched template points cost ``gate²``).  Only
    shifts up to ``max_shift`` pixels are tried.
    """
    shifts = (points[None, :, :] - tpl[:, None, :]).reshape(-1, 2)         # candidates
    shifts = np.vstack([np.zeros((1, 2)), shifts[np.hypot(*shifts.T) <= max_shift]])
    moved = tpl[None, :, :] + shifts[:, None, :]                           # (S, M, 2)
    d2 = ((moved[:, :, None, :] - points[None, None, :, :]) ** 2).sum(-1)  # (S, M, N)
    score = np.minimum(d2.min(axis=2), gate ** 2).sum(axis=1)
    best = shifts[int(np.argmin(score))]
    for _ in range(2):       # refine on the pairs within the gate
        d = np.linalg.norm(tpl[:, None, :] + best - points[None], axis=-1)
        near = d.min(axis=1) < gate
        if not near.any():
            break
        best = np.median(points[d.argmin(axis=1)[near]] - tpl[near], axis=0)
    d = np.linalg.norm(tpl[:, None, :] + best - points[None], axis=-1)
    return best, float(np.minimum(d.min(axis=1) ** 2, gate ** 2).sum())


def _pair(cost: np.ndarray, gate: float, ratio: float) -> list[tuple[int, int]]:
    """Hungarian pairs (row, col) with cost ≤ gate that are not ambiguous."""
    from scipy.optimize import linear_sum_assignment

    if cost.size == 0:
        return []
    rows, cols = linear_sum_assignment(np.where(cost <= gate, cost ** 2, (gate * 1e3) ** 2))
    out = []
    for r, c in zip(rows, cols, strict=True):
        if cost[r, c] > gate:
            continue
        # unambiguous both ways: no other name fits this track, no other track this name
        others = np.concatenate([np.delete(cost[r], c), np.delete(cost[:, c], r)])
        if others.size and ratio < 1.0 and (cost[r, c] > ratio * others.min()
                                            or others.min() - cost[r, c] < _MIN_MARGIN_PX):
            continue
        out.append((int(r), int(c)))
    return out


def label_tracks(tracks: np.ndarray, template_xy: np.ndarray, *,
                 template_visible: np.ndarray | None = None, max_distance_px: float = 30.0,
                 rejoin_distance_px: float = 60.0, ambiguity_ratio: float = 0.8
                 ) -> np.ndarray:
    """The template row (name) of every track, −1 where unnamed.

    Parameters
    ----------
    tracks
        ``(frames, tracks, 2)`` pixels, NaN where absent, or one frame ``(n, 2)``.
    template_xy
        ``(markers, 2)`` template pixels, NaN for markers the template lacks.
    template_visible
        ``(markers,)`` bools: markers seen in the template's view; the others (hidden
        by the body in the reference pose) are not used for the reference frame, only
        for tracks that start or end elsewhere.  Default: every finite row.
    max_distance_px
        Gate between a track and its (shifted) template position in the reference frame.
    rejoin_distance_px
        Gate for the tracks named later (the template deforms with the pose: a swinging
        foot is far from where it stood).
    ambiguity_ratio
        A track is named only if its cost is below this fraction of its cost to the
        next-best name and of the next-best track's cost to the name (1 disables the
        test).

    Returns
    -------
    numpy.ndarray
        ``(tracks,)`` ints.
    """
    gate = _number(max_distance_px, "max_distance_px", open_low=True, source=_SOURCE)
    ratio = _number(ambiguity_ratio, "ambiguity_ratio", open_low=True, high=1.0,
                    source=_SOURCE)
    gate2 = _number(rejoin_distance_px, "rejoin_distance_px", open_low=True, source=_SOURCE)
    trk, tpl, template_visible = _inputs(tracks, template_xy, template_visible)
    n_f, n_t = trk.shape[:2]
    label = np.full(n_t, -1)
    have = np.isfinite(tpl).all(axis=1)
    seen = have if template_visible is None else have & template_visible
    present = np.isfinite(trk).all(axis=-1)                                  # (F, T)
    if not seen.any() or not present.any():
        return label
    rows_ok = np.flatnonzero(seen)
    first = np.where(present.any(axis=0), present.argmax(axis=0), n_f)
    last = np.where(present.any(axis=0), n_f - 1 - present[::-1].argmax(axis=0), -1)
    # 1. the reference frame (the one most like the template): global shift + Hungarian
    candidates = np.flatnonzero(present.any(axis=1))
    candidates = candidates[np.unique(np.linspace(0, candidates.size - 1,
                                                  min(candidates.size, _MAX_REFERENCE_TRIES)
                                                  ).round().astype(int))]
    fits = [_register(trk[f, present[f]], tpl[rows_ok], gate) for f in candidates]
    i0 = int(np.argmin([score for _, score in fits]))
    f0, shift = int(candidates[i0]), fits[i0][0]
    cols0 = np.flatnonzero(present[f0])
    pts0 = trk[f0, cols0]
    cost = np.linalg.norm(pts0[:, None, :] - (tpl[rows_ok] + shift)[None], axis=-1)
    for r, c in _pair(cost, gate, ratio):
        label[cols0[r]] = rows_ok[c]
    # 2. the other tracks: repeatedly name the most confident ones, at the frame where
    #    they look most like the template around the markers already named there
    while (label < 0).any():
        best: tuple[int, float, np.ndarray, list[tuple[int, int]]] = (0, 0.0, label, [])
        for f in np.flatnonzero((present & (label < 0)).any(axis=1)):
            todo = np.flatnonzero(present[f] & (label < 0))
            cost = _rejoin_cost(trk, present, int(f), todo, tpl, have, label, first, last,
                                shift, gate / 2)
            pairs = _pair(cost, gate2, ratio)
            if pairs:
                total = float(sum(cost[r, c] for r, c in pairs))
                if (len(pairs), -total) > (best[0], -best[1]) or not best[3]:
                    best = (len(pairs), total, todo, pairs)
        if not best[3]:
            break
        for r, c in best[3]:
            label[best[2][r]] = c
    return label


def _rejoin_cost(trk: np.ndarray, present: np.ndarray, f: int, todo: np.ndarray,
                 tpl: np.ndarray, have: np.ndarray, label: np.ndarray, first: np.ndarray,
                 last: np.ndarray, shift: np.ndarray, recent_gate: float) -> np.ndarray:
    """Distances ``(todo, markers)`` of unnamed tracks to where each name should be at ``f``.

    A name seen on a named track within ``_RECENT_FRAMES`` of ``f`` is expected where
    that track's end, extrapolated at constant velocity, puts it, within
    ``recent_gate`` pixels (a new blob farther away is another marker).  Otherwise each
    template marker moves by the offsets of the markers named in frame ``f``, weighted
    by their template distance to it.  Names taken by a named track that overlaps the
    unnamed one in time cost ``inf``.
    """
    pts = trk[f]
    named = np.flatnonzero((label >= 0) & present[f])
    if named.size == 0:
        off = np.broadcast_to(shift, tpl.shape)
    else:
        offs = pts[named] - tpl[label[named]]                                   # (K, 2)
        d = np.linalg.norm(tpl[:, None, :] - tpl[label[named]][None], axis=-1)
        wgt = np.exp(-0.5 * (np.nan_to_num(d, nan=1e6) / _LOCAL_SCALE_PX) ** 2) + 1e-12
        off = wgt @ offs / wgt.sum(axis=1, keepdims=True)                       # (M, 2)
    pred = tpl + off
    recent = np.zeros(len(tpl), dtype=bool)
    n_f = trk.shape[0]
    others = np.flatnonzero((label >= 0) & ~present[f])
    if others.size:
        dist = np.where(present[:, others], np.abs(np.arange(n_f) - f)[:, None], n_f + 1)
        g = dist.argmin(axis=0)
        near = dist[g, np.arange(others.size)] <= _RECENT_FRAMES
        for t, gt in sorted(zip(others[near], g[near], strict=True),
                            key=lambda tg: -abs(int(tg[1]) - f)):     # nearest end wins
            nb = gt - 1 if gt < f else gt + 1
            v = np.zeros(2)
            if 0 <= nb < n_f and present[nb, t]:
                v = (trk[gt, t] - trk[nb, t]) / (gt - nb)
            pred[label[t]] = trk[gt, t] + v * (f - gt)
            recent[label[t]] = True
    cost = np.linalg.norm(pts[todo][:, None, :] - pred[None], axis=-1)
    cost[:, recent] = np.where(cost[:, recent] <= recent_gate, cost[:, recent], np.inf)
    cost[:, ~have] = np.inf
    for i, t in enumerate(todo):
        busy = (label >= 0) & (first <= last[t]) & (last >= first[t])
        cost[i, label[busy]] = np.inf
    return np.where(np.isfinite(cost), cost, 1e9)


def label_from_static(tracks: np.ndarray, template_xy: np.ndarray, names: Sequence[str], *,
                      template_visible: np.ndarray | None = None, rate_hz: float = 50.0,
                      camera_name: str = "cam0", t0_s: float = 0.0,
                      max_distance_px: float = 30.0, rejoin_distance_px: float = 60.0,
                      ambiguity_ratio: float = 0.8) -> Keypoints2D:
    """Name marker tracks (or one frame's detections) by matching a template.

    See the module description for the method.

    Parameters
    ----------
    tracks
        ``(frames, tracks, 2)`` pixels, NaN where absent (:attr:`MarkerTracker.tracks_`),
        or one frame's detections ``(n, 2)``.
    template_xy
        ``(markers, 2)`` pixels of the named markers in a reference pose: the static
        trial projected through this camera, or a labelled frame; NaN rows for markers
        not seen in it (they are never assigned).
    names
        ``(markers,)`` marker names, one per template row.
    template_visible
        ``(markers,)`` bools: which template markers the camera saw in the reference
        pose (not hidden by the body); the others are candidates only for tracks away
        from the reference frame.  Default: every finite row.
    rate_hz, camera_name, t0_s
        Clock and camera of the returned keypoints.
    max_distance_px
        Gate between a track and its template position after shifting, in the
        reference frame.
    rejoin_distance_px
        Gate for tracks named away from the reference frame (after an occlusion).
    ambiguity_ratio
        A track is named only if its cost is below this fraction of its cost to the
        next-best name and of the next-best track's cost to the name.

    Returns
    -------
    Keypoints2D
        ``xy`` ``(1, frames, markers, 2)`` pixels, NaN where the marker has no named
        track; confidence 1 where named.
    """
    trk, tpl, vis = _inputs(tracks, template_xy, template_visible)
    nm = tuple(str(n) for n in names)
    if len(nm) != len(tpl) or len(set(nm)) != len(nm):
        raise InvalidInput(f"expected {len(tpl)} unique names (one per template row), got "
                           f"{len(nm)} ({len(set(nm))} unique)", source=_SOURCE, field="names")
    label = label_tracks(trk, tpl, template_visible=vis, max_distance_px=max_distance_px,
                         rejoin_distance_px=rejoin_distance_px, ambiguity_ratio=ambiguity_ratio)
    xy = np.full((trk.shape[0], len(nm), 2), np.nan)
    for t in np.flatnonzero(label >= 0):
        col = trk[:, t]
        ok = np.isfinite(col).all(axis=1)
        xy[ok, label[t]] = col[ok]
    conf = np.where(np.isfinite(xy).all(axis=-1), 1.0, np.nan)
    return Keypoints2D(xy[None], conf[None], nm, rate_hz, (camera_name,), t0_s)
