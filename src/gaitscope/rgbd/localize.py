"""Camera localisation in a pre-built map, with seed 001's human mask (§II.B).

Each frame: ORB features outside the *human mask* — the bounding square of the
person's 2D joints enlarged to their neighbourhood, which "is also influenced by the
human movement … motion blur and illumination vibration" (seed 001, §II.B) — are
matched to the map's descriptors (Hamming brute force, ratio test) and the pose is
found with PnP-RANSAC and refined with Levenberg–Marquardt.  Between relocalisations
(or when one fails) the camera is tracked frame to frame: PnP of the current features
on the previous frame's features back-projected with its depth.

The feature helpers (:func:`detect_orb`, :func:`backproject`, :func:`match_ratio`,
:func:`solve_pnp`, in ``rgbd._features``) are shared with :mod:`gaitscope.rgbd.mapping`;
the TUM RGB-D benchmark's metrics (:mod:`gaitscope.rgbd.metrics`) score the
trajectories.  Both are re-exported here.

Poses are world → camera ``x_c = R x_w + t`` (OpenCV axes); ``R_cw``/``centers_m``
are camera → world.  A lost frame has NaN pose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gaitscope.data import Camera, PoseSequence
from gaitscope.errors import InvalidInput
from gaitscope.rgbd._features import (
    OrbParams,
    PnPResult,
    backproject,
    detect_orb,
    match_ratio,
    rotation_angle_deg,
    solve_pnp,
)
from gaitscope.rgbd.mapping import KeyframeMap
from gaitscope.rgbd.metrics import align_rigid, ate_rmse, relative_pose_error

__all__ = ["human_mask", "Localizer", "CameraPose", "Trajectory", "OrbParams", "detect_orb",
           "backproject", "match_ratio", "PnPResult", "solve_pnp", "rotation_angle_deg",
           "align_rigid", "ate_rmse", "relative_pose_error"]


# -- the human mask (seed 001, §II.B) -------------------------------------------------
def human_mask(keypoints_xy: np.ndarray, image_size: tuple[int, int], margin: float = 0.1
               ) -> np.ndarray:
    """Seed 001's square human mask from the person's 2D joints.

    The bounding box of the finite joints, made square (its longer side) and grown by
    ``margin`` × that side on every side, so that it covers the body beyond the joint
    centres and its neighbourhood; clipped to the image.

    Parameters
    ----------
    keypoints_xy
        Joints ``(J, 2)`` (or ``(people, J, 2)``: one square per person), pixels; NaN
        rows are ignored.
    image_size
        ``(width, height)``.
    margin
        Growth per side as a fraction of the square's side.

    Returns
    -------
    numpy.ndarray
        ``(height, width)`` bool, True on the person (features are not taken there);
        all False when no joint is finite.
    """
    w, h = (int(v) for v in image_size)
    kp = np.asarray(keypoints_xy, float)
    if kp.shape[-1] != 2:
        raise InvalidInput(f"expected (..., 2) pixel coordinates, got {kp.shape}",
                           source="human_mask", field="keypoints_xy")
    if not margin >= 0:
        raise InvalidInput(f"must be ≥ 0, got {margin!r}", source="human_mask", field="margin")
    people = kp.reshape(-1, kp.shape[-2] if kp.ndim > 1 else 1, 2)
    mask = np.zeros((h, w), bool)
    for p in people:
        p = p[np.isfinite(p).all(axis=1)]
        if not len(p):
            continue
        lo, hi = p.min(axis=0), p.max(axis=0)
        half = (hi - lo).max() * (0.5 + margin)
        c = (lo + hi) / 2
        c0, r0 = np.maximum(np.floor(c - half).astype(int), 0)
        c1, r1 = np.minimum(np.ceil(c + half).astype(int) + 1, (w, h))
        if c1 > c0 and r1 > r0:
            mask[r0:r1, c0:c1] = True
    return mask


# -- results -----------------------------------------------------------------------
class CameraPose(NamedTuple):
    """One frame's pose: ``R (3, 3)``, ``t (3,)`` world → camera (NaN: lost), quality."""

    R: np.ndarray
    t: np.ndarray
    n_inliers: int
    error_px: float
    mode: str

    @property
    def R_cw(self) -> np.ndarray:
        """Camera → world rotation ``(3, 3)``."""
        return self.R.T

    @property
    def center_m(self) -> np.ndarray:
        """Optical centre in the world ``(3,)``: ``−Rᵀ t``."""
        return -self.R.T @ self.t


@dataclass(frozen=True, eq=False)
class Trajectory(PoseSequence):
    """Per-frame poses: ``R (F, 3, 3)``, ``t (F, 3)`` world → camera, NaN where lost;
    ``n_inliers (F,)`` (0: lost), ``error_px (F,)`` RMS inlier reprojection error and
    ``mode (F,)`` (``"relocalized"``, ``"tracked"`` or ``"lost"``)."""

    R: np.ndarray
    t: np.ndarray
    n_inliers: np.ndarray
    error_px: np.ndarray
    mode: np.ndarray

    def __len__(self) -> int:
        return len(self.R)




_LOST = "lost"


class Localizer:
    """Relocalise an RGB-D camera in a :class:`~gaitscope.rgbd.mapping.KeyframeMap`.

    Parameters
    ----------
    keyframe_map
        The offline map.
    camera
        Intrinsics and distortion of the frames; ``None``: the map's.
    n_features, scale_factor, n_levels
        ORB settings (seed 001, Table II).
    ratio
        Lowe ratio of the matching.
    reprojection_px, ransac_iterations
        PnP-RANSAC threshold (pixels) and hypotheses.
    min_inliers, min_track_inliers
        The fewest inliers of an accepted relocalisation and of a tracked pose
        (ORB-SLAM's 50 and 30: with fewer, the twin's masked frames gave wrong poses
        metres away with 33–40 inliers).
    relocalize_every
        Relocalise every n-th frame and track in between (1: every frame; 0: only
        when tracking is impossible or fails).  A failed relocalisation falls back on
        tracking and vice versa.
    mask_tracking
        Whether the mask also applies to frame-to-frame tracking.  Seed 001 masks the
        relocalisation only ("in the re-localization module … features are only
        extracted from the image outside the human mask"); tracking then uses the
        whole frame and RANSAC rejects the moving person.
    prior_margin
        After a localised frame, relocalisation first matches only the map points the
        last pose projects into the image grown by this fraction per side, seen by
        keyframes looking within 60° of it (ORB-SLAM's local map; faster, fewer
        ambiguous matches), then the whole map.
    depth_range_m, edge_jump
        Back-projection of the tracked frames (see :func:`backproject`).
    """

    def __init__(self, keyframe_map: KeyframeMap, camera: Camera | None = None, *,
                 n_features: int = 2000, scale_factor: float = 1.2, n_levels: int = 4,
                 ratio: float = 0.8, reprojection_px: float = 3.0, min_inliers: int = 50,
                 min_track_inliers: int = 30,
                 ransac_iterations: int = 300, relocalize_every: int = 1,
                 mask_tracking: bool = False,
                 prior_margin: float = 0.25, depth_range_m: tuple[float, float] = (0.3, 6.0),
                 edge_jump: float = 0.03) -> None:
        self.keyframe_map = keyframe_map
        self.camera = camera
        self.n_features = n_features
        self.scale_factor = scale_factor
        self.n_levels = n_levels
        self.ratio = ratio
        self.reprojection_px = reprojection_px
        self.min_inliers = min_inliers
        self.min_track_inliers = min_track_inliers
        self.ransac_iterations = ransac_iterations
        self.relocalize_every = relocalize_every
        self.mask_tracking = mask_tracking
        self.prior_margin = prior_margin
        self.depth_range_m = depth_range_m
        self.edge_jump = edge_jump
        self.reset()

    def reset(self) -> Localizer:
        """Forget the tracking state (the previous frame)."""
        self._prev: tuple[np.ndarray, np.ndarray] | None = None
        self._last: tuple[np.ndarray, np.ndarray] | None = None
        self._count = 0
        self._orb = None
        return self

    def _cam(self) -> tuple[np.ndarray, np.ndarray]:
        c = self.camera if self.camera is not None else self.keyframe_map.camera
        return c.K, c.dist

    def _pnp(self, obj: np.ndarray, uv: np.ndarray, min_inliers: int) -> PnPResult | None:
        K, dist = self._cam()
        return solve_pnp(obj, uv, K, dist, reprojection_px=self.reprojection_px,
                         min_inliers=min_inliers, iterations=self.ransac_iterations)

    def _relocalize(self, uv: np.ndarray, desc: np.ndarray) -> PnPResult | None:
        m = self.keyframe_map
        if self._last is not None:               # first the points the last pose could see
            xc = m.points_m @ self._last[0].T + self._last[1]
            K, _ = self._cam()
            w, h = m.image_size
            with np.errstate(divide="ignore", invalid="ignore"):
                pix = xc[:, :2] / xc[:, 2:] * np.diag(K)[:2] + K[:2, 2]
            pad = self.prior_margin * np.array([w, h])
            axes = m.keyframe_rotation[m.keyframe, 2]      # its keyframe's viewing axis
            sel = np.flatnonzero((xc[:, 2] > self.depth_range_m[0])
                                 & (pix >= -pad).all(axis=1) & (pix <= [w, h] + pad).all(axis=1)
                                 & (axes @ self._last[0][2] > np.cos(np.deg2rad(60.0))))
            if len(sel) >= 3 * self.min_inliers:
                q, t = match_ratio(desc, m.descriptors[sel], self.ratio, m.points_m[sel])
                est = self._pnp(m.points_m[sel[t]], uv[q], self.min_inliers)
                if est is not None:
                    return est
        q, t = match_ratio(desc, m.descriptors, self.ratio, m.points_m)
        return self._pnp(m.points_m[t], uv[q], self.min_inliers)

    def _track(self, uv: np.ndarray, desc: np.ndarray) -> PnPResult | None:
        if self._prev is None:
            return None
        q, t = match_ratio(desc, self._prev[0], self.ratio)
        return self._pnp(self._prev[1][t], uv[q], self.min_track_inliers)

    def localize(self, color: np.ndarray, depth: np.ndarray | None = None,
                 mask: np.ndarray | None = None) -> Localizer:
        """Localise one frame (frames of a sequence in order).

        Parameters
        ----------
        color
            ``(H, W, 3)`` uint8 BGR (or grey).
        depth
            ``(H, W)`` metres (NaN: none); needed to track the next frame from this one.
        mask
            ``(H, W)`` bool, True where features are not taken (seed 001's human mask,
            :func:`human_mask`), for relocalisation (and tracking when
            ``mask_tracking``); ``None``: the whole image.

        Returns
        -------
        Localizer
            With ``pose_`` (:class:`CameraPose`).
        """
        if self._orb is None:
            self._orb = OrbParams(self.n_features, self.scale_factor, self.n_levels).create()
        allow = None if mask is None else ~np.asarray(mask, bool)
        uv, desc = detect_orb(self._orb, color, allow)
        if allow is not None and not self.mask_tracking:
            uv_t, desc_t = detect_orb(self._orb, color)
        else:
            uv_t, desc_t = uv, desc
        due = self._prev is None or (self.relocalize_every > 0
                                     and self._count % self.relocalize_every == 0)
        order = (("relocalized", lambda: self._relocalize(uv, desc)),
                 ("tracked", lambda: self._track(uv_t, desc_t)))
        est, mode = None, _LOST
        for name, step in (order if due else order[::-1]):
            est = step()
            if est is not None:
                mode = name
                break
        self._count += 1
        if est is None:
            self.pose_ = CameraPose(np.full((3, 3), np.nan), np.full(3, np.nan), 0,
                                    float("nan"), _LOST)
            return self
        if depth is not None:
            K, dist = self._cam()
            xc = backproject(uv_t, depth, K, dist, depth_range_m=self.depth_range_m,
                             edge_jump=self.edge_jump)
            ok = np.isfinite(xc).all(axis=1)
            self._prev = (desc_t[ok], (xc[ok] - est.t) @ est.R)
        self._last = (est.R, est.t)
        self.pose_ = CameraPose(est.R, est.t, est.n_inliers, est.error_px, mode)
        return self

    def localize_sequence(self, colors: np.ndarray, depths: np.ndarray | None = None,
                          masks: np.ndarray | None = None) -> Localizer:
        """Localise every frame of ``colors (F, H, W, 3)`` in order (after a reset).

        ``depths (F, H, W)`` and ``masks (F, H, W)`` as in :meth:`localize`.

        Returns
        -------
        Localizer
            With ``trajectory_`` (:class:`Trajectory`).
        """
        f = len(colors)
        for name, arr in (("depths", depths), ("masks", masks)):
            if arr is not None and len(arr) != f:
                raise InvalidInput(f"expected {f} frames, got {len(arr)}",
                                   source="Localizer.localize_sequence", field=name)
        self.reset()
        poses = [self.localize(colors[i], None if depths is None else depths[i],
                               None if masks is None else masks[i]).pose_ for i in range(f)]
        self.trajectory_ = Trajectory(np.stack([p.R for p in poses]),
                                      np.stack([p.t for p in poses]),
                                      np.array([p.n_inliers for p in poses]),
                                      np.array([p.error_px for p in poses]),
                                      np.array([p.mode for p in poses]))
        return self
