"""Tracks of people over frames for :mod:`.associate`: prediction, 2D following, 3D matching."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gaitscope.camera._associate_frame import (
    Cluster,
    FrameViews,
    build_cluster,
    masked_median,
    reprojection_costs,
)
from gaitscope.data.camera import CameraRig

_BIG = 1e12
_SMOOTH = 0.5                                      # weight of the newest velocity
_AMBIGUITY = 2.0           # a single view is followed only if no other is this close


@dataclass(eq=False)
class Track:
    """One identity: the last 3D skeleton ``X (points, 3)`` (joints not seen lately are
    predicted), a velocity ``v (3,)`` in metres per frame, the frames with a triangulated
    group (``frames``, ``clusters``) and the views followed alone (``singles``: frame,
    camera, detection)."""

    X: np.ndarray
    last: int                                      # last frame with a triangulated group
    seen: int                                      # last frame with any view
    v: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v0: np.ndarray = field(default_factory=lambda: np.zeros(3))    # velocity at the start
    frames: list[int] = field(default_factory=list)
    clusters: list[Cluster] = field(default_factory=list)
    singles: list[tuple[int, int, int]] = field(default_factory=list)

    @classmethod
    def start(cls, frame: int, cluster: Cluster) -> Track:
        return cls(cluster.X.copy(), frame, frame, frames=[frame], clusters=[cluster])

    def predict(self, frame: int) -> np.ndarray:
        """Constant-velocity skeleton ``(points, 3)`` at ``frame``."""
        return self.X + self.v * (frame - self.last)

    def update(self, frame: int, cluster: Cluster) -> None:
        """Take ``cluster`` as this track's group at ``frame``; the velocity moves halfway
        to the median joint displacement per frame since the last group."""
        step = cluster.X - self.X
        ok = np.isfinite(step).all(axis=1)
        if ok.sum() >= 3 and frame > self.last:
            v = np.median(step[ok], axis=0) / (frame - self.last)
            self.v = v if len(self.frames) == 1 else _SMOOTH * v + (1 - _SMOOTH) * self.v
            if len(self.frames) == 1:
                self.v0 = v
        pred = self.predict(frame)
        self.X = np.where(np.isfinite(cluster.X), cluster.X, np.where(np.isfinite(pred), pred,
                                                                        self.X))
        self.last = self.seen = frame
        self.frames.append(frame)
        self.clusters.append(cluster)


def _assign(cost: np.ndarray, gate: float) -> list[tuple[int, int]]:
    """Hungarian assignment of ``cost (rows, cols)``, keeping pairs within ``gate``."""
    from scipy.optimize import linear_sum_assignment  # slow to import: on use

    if cost.size == 0:
        return []
    rows, cols = linear_sum_assignment(np.where(np.isfinite(cost), cost, _BIG))
    return [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if cost[r, c] <= gate]


def _distances(pred: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Median joint distance (m) of skeletons ``pred (T, P, 3)`` and ``X (G, P, 3)``:
    ``(T, G)``, inf with fewer than 3 joints in common."""
    d = np.linalg.norm(pred[:, None] - X[None], axis=-1)               # (T, G, P)
    return masked_median(d, np.isfinite(d), 3)


def follow(tracks: list[Track], frame: int, rig: CameraRig, F: dict, views: FrameViews,
           free: list[np.ndarray], *, max_track_px: float, max_reprojection_px: float,
           max_jump_m: float, max_missing_frames: int, min_points: int) -> set[int]:
    """Give each live track the detections nearest its predicted skeleton's projection.

    In every camera the tracks' predictions are assigned to the free detections by the
    Hungarian method on the median pixel distance (gate ``max_track_px``).  A track with
    two or more views is triangulated (:func:`build_cluster`) and updated if the result
    lies within ``max_jump_m`` of the prediction.  A track with a single view keeps that
    detection (``singles``) if its last group is at most ``max_missing_frames`` old and
    every other detection of that camera is at least ``_AMBIGUITY`` times farther from
    the prediction.  ``free`` is updated in place.  Returns the indices of the tracks
    that received anything.
    """
    if not tracks:
        return set()
    C = len(rig)
    pred = np.stack([t.predict(frame) for t in tracks])                # (T, P, 3)
    err = reprojection_costs(rig, views, pred, min_points)             # C × (T, n_c)
    members = np.full((len(tracks), C), -1)
    for c in range(C):
        cost = np.where(free[c][None], err[c], np.inf)
        for t, d in _assign(cost, max_track_px):
            members[t, c] = d
    got = set()
    for t, m in enumerate(members):
        cams = np.flatnonzero(m >= 0)
        if len(cams) >= 2:
            cl = build_cluster(rig, F, views, m, max_reprojection_px=max_reprojection_px,
                               min_points=min_points)
            if cl is not None and _distances(pred[t][None], cl.X[None])[0, 0] <= max_jump_m:
                tracks[t].update(frame, cl)
                for c in np.flatnonzero(cl.members >= 0):
                    free[c][cl.members[c]] = False
                got.add(t)
                continue
        if len(cams) and abs(frame - tracks[t].last) <= max_missing_frames:
            c = int(cams[np.argmin([err[k][t, m[k]] for k in cams])])
            others = np.delete(err[c][t], m[c])
            if not (others < _AMBIGUITY * err[c][t, m[c]]).any():
                tracks[t].singles.append((frame, c, int(m[c])))
                tracks[t].seen = frame
                free[c][m[c]] = False
                got.add(t)
    return got


def match_new(tracks: list[Track], taken: set[int], clusters: list[Cluster], frame: int, *,
              max_jump_m: float) -> list[Cluster]:
    """Give new groups to the tracks that got nothing this frame, by the Hungarian method
    on the median joint distance to their predictions (gate ``max_jump_m``); returns the
    groups left over."""
    idle = [t for t in range(len(tracks)) if t not in taken]
    if not idle or not clusters:
        return list(clusters)
    pred = np.stack([tracks[t].predict(frame) for t in idle])          # (T, P, 3)
    cost = _distances(pred, np.stack([c.X for c in clusters]))
    used = set()
    for r, g in _assign(cost, max_jump_m):
        tracks[idle[r]].update(frame, clusters[g])
        used.add(g)
    return [c for g, c in enumerate(clusters) if g not in used]


def extend_back(tracks: list[Track], rig: CameraRig, F: dict, views: list[FrameViews],
                frees: list[list[np.ndarray]], **follow_args) -> None:
    """Follow ``tracks`` backwards from their first frames through the detections still
    free (:func:`follow` on all tracks that have started by then, with their starting
    velocities), prepending what they find; a track stops once unseen for more than
    ``max_missing_frames`` frames."""
    if not tracks:
        return
    gap = follow_args["max_missing_frames"]
    backs = []
    for t in tracks:
        first = t.frames[0]
        back = Track(t.clusters[0].X.copy(), first, first, v=t.v0.copy(), frames=[first],
                     clusters=[t.clusters[0]])
        back.v0 = t.v0
        backs.append(back)
    for f in range(max(t.frames[0] for t in tracks) - 1, -1, -1):
        active = [b for t, b in zip(tracks, backs, strict=True)
                  if t.frames[0] > f and b.seen - f <= gap]
        if active:
            follow(active, f, rig, F, views[f], frees[f], **follow_args)
    for t, b in zip(tracks, backs, strict=True):
        t.frames[:0] = b.frames[:0:-1]
        t.clusters[:0] = b.clusters[:0:-1]
        t.singles[:0] = b.singles[::-1]
