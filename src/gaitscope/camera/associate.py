"""Multi-person association across cameras and over time (markerless capture).

A 2D pose detector (OpenPose, RTMPose …) that sees several people lists them in each
camera and frame in an arbitrary order.  :class:`PersonAssociator` finds which
detections are the same person — across cameras in every frame, and across frames —
and returns one :class:`~gaitscope.data.Keypoints2D` per person, NaN where that person
was not detected in a camera, ready for :func:`gaitscope.camera.triangulate`.

Input layout (``Detections``): ``detections[camera][frame]`` is an array ``(people,
points, 3)`` of ``(x, y, confidence)``, pixels as OpenCV (origin at the centre of the
top-left pixel), confidence in ``[0, 1]``; a point with confidence 0 or NaN is missing
(OpenPose writes missing points as ``0, 0, 0``).  A frame with nobody is ``(0, points,
3)`` (or any empty array).  :func:`merge_detections` builds this layout from
single-person :class:`~gaitscope.data.Keypoints2D`.

The method, frame by frame:

1. **Following.**  Each live track predicts its skeleton with a constant velocity
   (median joint displacement per frame) and projects it into every camera; in each
   camera the tracks take the free detections nearest their projections (Hungarian
   method, :func:`scipy.optimize.linear_sum_assignment`, on the median pixel
   distance, gate ``max_track_px``).  A track with two or more views is re-triangulated
   (views beyond ``max_reprojection_px`` dropped) and kept if it lies within
   ``max_jump_m`` of the prediction; a single view is kept only while the track's last
   triangulation is at most ``max_missing_frames`` old and no other detection of that
   camera is nearly as close.
2. **Cross-camera grouping** of the detections left.  Each pair of detections of two
   cameras is scored by the symmetric epipolar distance (pixels, on undistorted
   points, through the rig's fundamental matrices ``F = K_j⁻ᵀ [t]ₓ R K_i⁻¹``) averaged
   over their confidently detected shared keypoints.  Every pair within
   ``max_epipolar_px`` proposes a skeleton, triangulated from the two views; it is
   supported by every camera holding a free detection within ``max_reprojection_px``
   (median over keypoints) of its reprojection.  Proposals are taken greedily, most
   cameras first, then smallest error; each accepted group is re-triangulated from all
   its views, dropping views beyond the gate.  Detections matched in no other camera
   stay unassigned.
3. **New groups** go to the tracks that got nothing this frame (Hungarian method on
   the median joint distance to their predictions, gate ``max_jump_m``); a group left
   over that ``min_birth_cameras`` cameras see starts a track (ghosts — detections of
   two people that happen to be epipolar-consistent in two views — rarely find a
   third camera).  A track unseen for more than ``max_missing_frames`` frames ends: a
   person who comes back later gets a new identity.

At the end every track is followed backwards from its start (step 1 in reverse) over
the frames where fewer cameras saw it, and tracks with fewer than
``min_track_frames`` triangulated frames are dropped.

TODO (io/): a reader of *all* people of an OpenPose JSON folder per camera,
``gaitscope.io.openpose.read_openpose_people(folders, *, model=None) -> (Detections,
names)``, built on ``io.openpose._frame_files`` and ``_read_frame`` (which already
parse every person); until then ``read_openpose`` keeps one person per frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gaitscope.camera._associate_frame import FrameViews, associate_frame, fundamental_matrices
from gaitscope.camera._associate_track import Track, extend_back, follow, match_new
from gaitscope.data.camera import CameraRig
from gaitscope.data.keypoints import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.skeleton import keypoint_model_for_count, keypoint_names

__all__ = ["Detections", "PersonAssociator", "merge_detections"]

_SOURCE = "camera.associate"

Detections = Sequence[Sequence[np.ndarray]]
"""``detections[camera][frame]``: ``(people, points, 3)`` arrays of x, y (px), confidence."""


def _number(value, name: str, *, low: float = 0.0, integer: bool = False) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if ok:
        ok = math.isfinite(value) and value > low and (not integer or float(value).is_integer())
    if not ok:
        kind = "a whole number" if integer else "a number"
        raise InvalidInput(f"expected {kind} > {low:g}, got {value!r}", source=_SOURCE,
                           field=name)
    return int(value) if integer else float(value)


def _arrays(detections, rig: CameraRig) -> tuple[list[list[np.ndarray]], int]:
    """Checked float copies ``[camera][frame] (people, points, 3)`` and the point count."""
    if isinstance(detections, (str, bytes)) or not isinstance(detections, (Sequence, np.ndarray)):
        raise InvalidInput(f"expected a sequence (cameras) of sequences (frames) of arrays, "
                           f"got {type(detections).__name__}", source=_SOURCE,
                           field="detections")
    if len(detections) != len(rig):
        raise InvalidInput(f"expected one entry per camera of the rig ({len(rig)}), got "
                           f"{len(detections)}", source=_SOURCE, field="detections")
    frames = [len(d) for d in detections]
    if len(set(frames)) != 1:
        raise InvalidInput(f"cameras must have the same number of frames, got "
                           f"{dict(zip(rig.names, frames, strict=True))}", source=_SOURCE,
                           field="detections")
    out: list[list[np.ndarray]] = []
    n_points = None
    for c, per_camera in enumerate(detections):
        row = []
        for f, d in enumerate(per_camera):
            where = f"detections[{c}][{f}]"
            try:
                a = np.array(d, dtype=float)
            except (TypeError, ValueError):
                raise InvalidInput("expected an array (people, points, 3) of numbers",
                                   source=_SOURCE, field=where) from None
            if a.size == 0:
                row.append(None)
                continue
            if a.ndim != 3 or a.shape[2] != 3 or (n_points is not None and a.shape[1] != n_points):
                want = f"(people, {n_points or 'points'}, 3)"
                raise InvalidInput(f"expected shape {want}, got {a.shape}", source=_SOURCE,
                                   field=where)
            n_points = a.shape[1]
            conf = a[..., 2]
            if ((conf < 0) | (conf > 1)).any():
                raise InvalidInput("confidences must lie in [0, 1]", source=_SOURCE, field=where)
            missing = ~(conf > 0) | ~np.isfinite(a[..., :2]).all(axis=-1)
            a[missing] = np.nan
            row.append(a)
        out.append(row)
    if n_points is None:
        raise InvalidInput("no detection in any camera or frame", source=_SOURCE,
                           field="detections")
    empty = np.zeros((0, n_points, 3))
    return [[empty if a is None else a for a in row] for row in out], n_points


def _views(arrays: list[list[np.ndarray]], rig: CameraRig, min_confidence: float
           ) -> list[FrameViews]:
    """Undistort every camera's detections at once; split them back into frames."""
    n_frames = len(arrays[0])
    per_cam = []
    for c, cam in enumerate(rig):
        sizes = [len(a) for a in arrays[c]]
        allp = np.concatenate(arrays[c])                               # (sum people, P, 3)
        xn = cam.undistort_points(allp[..., :2])
        ideal = np.concatenate([xn, np.ones(xn.shape[:-1] + (1,))], axis=-1) @ cam.K.T
        conf = np.nan_to_num(allp[..., 2])
        weight = np.where((conf >= min_confidence) & np.isfinite(xn).all(axis=-1), conf, 0.0)
        cuts = np.cumsum(sizes)[:-1]
        per_cam.append([np.split(v, cuts) for v in (allp[..., :2], ideal, weight)])
    return [FrameViews(*([per_cam[c][k][f] for c in range(len(rig))] for k in range(3)))
            for f in range(n_frames)]


class PersonAssociator:
    """Group multi-person 2D detections of a calibrated rig into people, over time.

    Parameters
    ----------
    max_epipolar_px
        Gate on the mean symmetric epipolar distance of two detections (ideal pixels).
    max_reprojection_px
        Gate on the median reprojection error of a detection against a candidate
        skeleton (pixels).
    max_track_px
        Gate on the median pixel distance between a track's predicted skeleton,
        projected, and a detection.
    max_jump_m
        Gate on the median joint distance between a track's constant-velocity
        prediction and a group (metres).
    min_birth_cameras
        Cameras a group needs to start a track (at most the rig's camera count).
    max_missing_frames
        A track unseen for more frames than this ends; single views are followed for
        at most this many frames after the track's last triangulation.
    min_track_frames
        Tracks triangulated in fewer frames are discarded (their detections
        unassigned).
    min_confidence
        Keypoints below this confidence are not used to associate (they are still
        copied into the output).
    min_points
        Fewest keypoints (≥ 2) two detections, or a detection and a skeleton, must
        share to be compared.

    Notes
    -----
    The pixel gates suit the twin's default detector (per-axis noise 1.5 % of body
    height, ≈ 6 px for the torso at 3 m with f = 700 px): about three times the noise.
    Scale them with a noisier detector or larger images: at 2–3 × that noise, twice
    the defaults still give every person and ≥ 98 % identity accuracy, while at the
    default noise wider gates let a few wrong views in.

    Attributes
    ----------
    persons_ : list of Keypoints2D
        One per identity, sorted by first appearance: ``xy (cameras, frames, points,
        2)`` and ``confidence``, NaN where the person was not detected in a camera.
    n_persons_ : int
        Number of identities.
    labels_ : list of list of ndarray
        ``labels_[camera][frame]`` ``(people,)``: the identity of each input detection,
        -1 where unassigned.
    positions_ : ndarray
        ``(persons, frames, points, 3)`` the association's triangulated skeletons,
        metres, NaN where the person was not found (triangulate ``persons_`` for the
        final result).
    epipolar_px_, reprojection_px_ : ndarray
        ``(persons, frames)``: mean pairwise epipolar distance and median reprojection
        error of each person's views, NaN where not found.
    """

    def __init__(self, *, max_epipolar_px: float = 20.0, max_reprojection_px: float = 25.0,
                 max_track_px: float = 40.0, max_jump_m: float = 0.5,
                 min_birth_cameras: int = 3, max_missing_frames: int = 10,
                 min_track_frames: int = 3, min_confidence: float = 0.2,
                 min_points: int = 4) -> None:
        self.max_epipolar_px = max_epipolar_px
        self.max_reprojection_px = max_reprojection_px
        self.max_track_px = max_track_px
        self.max_jump_m = max_jump_m
        self.min_birth_cameras = min_birth_cameras
        self.max_missing_frames = max_missing_frames
        self.min_track_frames = min_track_frames
        self.min_confidence = min_confidence
        self.min_points = min_points

    def fit(self, detections: Detections, rig: CameraRig, *, rate_hz: float,
            names: Sequence[str] | None = None, t0_s: float = 0.0) -> PersonAssociator:
        """Associate ``detections[camera][frame] (people, points, 3)`` seen by ``rig``.

        Parameters
        ----------
        detections
            See the module docstring; cameras in the rig's order.
        rig
            The calibrated cameras.
        rate_hz
            Frame rate of the detections.
        names
            Keypoint names (default: those of the pose model with as many keypoints,
            :func:`gaitscope.skeleton.keypoint_model_for_count`).
        t0_s
            Time of the first frame.

        Returns
        -------
        PersonAssociator
            ``self``, with the attributes above.

        Raises
        ------
        InvalidInput
            Naming the field: ``rig``, ``detections`` (camera or frame counts),
            ``detections[c][f]`` (shape, confidences), ``names`` or a parameter.
        """
        if not isinstance(rig, CameraRig):
            raise InvalidInput(f"expected CameraRig, got {type(rig).__name__}", source=_SOURCE,
                               field="rig")
        if len(rig) < 2:
            raise InvalidInput(f"need at least 2 cameras, got {len(rig)}", source=_SOURCE,
                               field="rig")
        epi = _number(self.max_epipolar_px, "max_epipolar_px")
        rep = _number(self.max_reprojection_px, "max_reprojection_px")
        track_px = _number(self.max_track_px, "max_track_px")
        jump = _number(self.max_jump_m, "max_jump_m")
        gap = _number(self.max_missing_frames, "max_missing_frames", low=-1, integer=True)
        min_len = _number(self.min_track_frames, "min_track_frames", integer=True)
        birth = min(_number(self.min_birth_cameras, "min_birth_cameras", low=1, integer=True),
                    len(rig))
        min_conf = self.min_confidence
        if not isinstance(min_conf, (int, float, np.number)) or not 0 <= min_conf <= 1:
            raise InvalidInput(f"expected a number in [0, 1], got {min_conf!r}",
                               source=_SOURCE, field="min_confidence")
        min_pts = _number(self.min_points, "min_points", low=1, integer=True)
        rate_hz = _number(rate_hz, "rate_hz")
        arrays, n_points = _arrays(detections, rig)
        names = self._names(names, n_points)

        views = _views(arrays, rig, min_conf)
        F = fundamental_matrices(rig)
        live: list[Track] = []
        done: list[Track] = []
        frees = [[np.ones(len(u), dtype=bool) for u in fv.uv] for fv in views]
        follow_args = dict(max_track_px=track_px, max_reprojection_px=rep, max_jump_m=jump,
                           max_missing_frames=gap, min_points=min_pts)
        for f, (fv, free) in enumerate(zip(views, frees, strict=True)):
            got = follow(live, f, rig, F, fv, free, **follow_args)
            clusters = associate_frame(rig, F, fv, free, max_epipolar_px=epi,
                                       max_reprojection_px=rep, min_points=min_pts)
            for cl in match_new(live, got, clusters, f, max_jump_m=jump):
                if (cl.members >= 0).sum() >= birth:
                    live.append(Track.start(f, cl))
                else:                                      # not confirmed: leave it free
                    for c in np.flatnonzero(cl.members >= 0):
                        free[c][cl.members[c]] = True
            done += [t for t in live if f - t.seen > gap]
            live = [t for t in live if f - t.seen <= gap]
        tracks = sorted((t for t in done + live if len(t.frames) >= min_len),
                        key=lambda t: t.frames[0])
        extend_back(tracks, rig, F, views, frees, **follow_args)   # before they were confirmed
        tracks.sort(key=lambda t: min([t.frames[0]] + [s[0] for s in t.singles]))
        self._collect(tracks, arrays, names, rig, rate_hz, t0_s)
        return self

    @staticmethod
    def _names(names, n_points: int) -> tuple[str, ...]:
        if names is None:
            try:
                return keypoint_names(keypoint_model_for_count(n_points))
            except InvalidInput as exc:
                raise InvalidInput(f"{exc.message}; pass names=", source=_SOURCE,
                                   field="names") from None
        names = tuple(names)
        if len(names) != n_points:
            raise InvalidInput(f"expected {n_points} names (the detections' points), got "
                               f"{len(names)}", source=_SOURCE, field="names")
        return names

    def _collect(self, tracks, arrays, names, rig, rate_hz, t0_s) -> None:
        C, n_frames, P = len(rig), len(arrays[0]), len(names)
        self.labels_ = [[np.full(len(a), -1) for a in row] for row in arrays]
        self.n_persons_ = len(tracks)
        self.persons_ = []
        self.positions_ = np.full((len(tracks), n_frames, P, 3), np.nan)
        self.epipolar_px_ = np.full((len(tracks), n_frames), np.nan)
        self.reprojection_px_ = np.full((len(tracks), n_frames), np.nan)
        for p, t in enumerate(tracks):
            data = np.full((C, n_frames, P, 3), np.nan)
            for f, cl in zip(t.frames, t.clusters, strict=True):
                for c in np.flatnonzero(cl.members >= 0):
                    data[c, f] = arrays[c][f][cl.members[c]]
                    self.labels_[c][f][cl.members[c]] = p
                self.positions_[p, f] = cl.X
                self.epipolar_px_[p, f] = cl.epipolar_px
                self.reprojection_px_[p, f] = cl.reprojection_px
            for f, c, d in t.singles:
                data[c, f] = arrays[c][f][d]
                self.labels_[c][f][d] = p
            self.persons_.append(Keypoints2D(data[..., :2], data[..., 2], names, rate_hz,
                                             rig.names, t0_s))


def merge_detections(persons: Sequence[Keypoints2D], *, rng: np.random.Generator | None = None
                     ) -> tuple[list[list[np.ndarray]], list[list[np.ndarray]]]:
    """Stack single-person keypoints into the multi-person layout, optionally shuffled.

    Parameters
    ----------
    persons
        One :class:`~gaitscope.data.Keypoints2D` per person, all with the same cameras,
        frame count and names.
    rng
        If given, the people of every camera and frame are permuted with it.

    Returns
    -------
    detections
        ``[camera][frame] (people, points, 3)``: x, y, confidence; a person with no
        point detected in that view is left out; missing points are NaN; a detected
        point with a NaN confidence gets confidence 1.
    sources
        ``[camera][frame] (people,)``: the index in ``persons`` of each row.
    """
    persons = list(persons)
    if not persons or not all(isinstance(p, Keypoints2D) for p in persons):
        raise InvalidInput("expected a non-empty sequence of Keypoints2D", source=_SOURCE,
                           field="persons")
    ref = persons[0]
    for p in persons[1:]:
        if (p.camera_names, p.n_frames, p.names) != (ref.camera_names, ref.n_frames, ref.names):
            raise InvalidInput("all persons need the same cameras, frame count and names",
                               source=_SOURCE, field="persons")
    # a detected point without a confidence counts as sure (as io.write_openpose does)
    xyc = np.stack([np.concatenate([p.xy, np.where(np.isnan(p.confidence), 1.0, p.confidence)
                                    [..., None]], axis=-1) for p in persons])  # (S, C, F, P, 3)
    xyc[..., 2][np.isnan(xyc[..., 0])] = np.nan
    seen = np.isfinite(xyc[..., 0]).any(axis=-1)                      # (S, C, F)
    dets, srcs = [], []
    for c in range(ref.n_cameras):
        drow, srow = [], []
        for f in range(ref.n_frames):
            who = np.flatnonzero(seen[:, c, f])
            if rng is not None:
                who = rng.permutation(who)
            drow.append(xyc[who, c, f])
            srow.append(who)
        dets.append(drow)
        srcs.append(srow)
    return dets, srcs
