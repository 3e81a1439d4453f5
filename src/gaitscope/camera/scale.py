"""Metric scale and a floor-based world frame from the marked rod (seed 002 §5.1.3).

A reconstruction from calibrated but unscaled cameras (or a rig whose baseline is only
known up to a factor) gives 3D points in arbitrary units.  Seed 002 §5.1.3: "to convert
the 3D coordinates into metric units an iron rod with markers placed on it was used",
placed "on the walking path".  :class:`RodScale` recovers metres per unit from the
triangulated markers; :func:`world_from_rod` puts the world frame on the floor with the
rod as its x axis; :func:`scale_rig` and :func:`transform_rig` carry both over to the
cameras (world → camera convention of :class:`~gaitscope.data.Camera`:
``x_c = R X + t``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.data import CameraRig
from gaitscope.data.validate import positive_finite, rigid_pose
from gaitscope.errors import InvalidInput

__all__ = ["RodScale", "world_from_rod", "scale_rig", "transform_rig"]

_COLLINEAR_TOL = 1e-6
_MIN_FLOOR_SPREAD = 0.05  # floor points this far (× rod length) off the rod's line


def _points(value: object, owner: str, field: str, *, views: bool) -> np.ndarray:
    try:
        p = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"cannot be read as numbers: {type(value).__name__}", source=owner,
                           field=field) from None
    if views and p.ndim == 2:
        p = p[None]
    want = 3 if views else 2
    if p.ndim != want or p.shape[-1] != 3:
        shape = "(views, markers, 3) or (markers, 3)" if views else "(points, 3)"
        raise InvalidInput(f"expected shape {shape}, got {p.shape}", source=owner, field=field)
    if np.isinf(p).any():
        raise InvalidInput("contains infinite values (use NaN for missing)", source=owner,
                           field=field)
    return p


class RodScale:
    """Metres per reconstruction unit from a rod with markers at known spacings.

    Each view ``v`` of the rod (one placement) is modelled as the straight line
    ``p_vi = a_v + u_v · s_i / scale`` with ``s_i`` the known marker positions along the
    rod (metres), ``u_v`` a unit direction and ``scale`` (metres per unit) shared by all
    views.  Per view, ``p`` is regressed on ``s`` (least squares) giving ``b_v = u_v /
    scale``; ``scale_ = 1 / mean_v |b_v|``.  Markers with NaN coordinates are left out.

    Parameters
    ----------
    marker_spacing_m
        Marker positions along the rod from its first marker, shape ``(markers,)``,
        metres (seed 002 §5.1.3).

    Attributes
    ----------
    scale_ : float
        Metres per reconstruction unit.
    direction_ : numpy.ndarray
        ``(views, 3)``: the rod's unit direction in each view (reconstruction frame).
    residuals_m_ : numpy.ndarray
        ``(views, markers)``: distance of each scaled marker from its place on the fitted
        metric rod, metres (NaN for missing markers).
    rms_m_ : float
        RMS of ``residuals_m_``.
    """

    def __init__(self, marker_spacing_m: Sequence[float] = (0.0, 0.25, 0.5, 0.75, 1.0)) -> None:
        self.marker_spacing_m = marker_spacing_m

    def fit(self, points_3d: np.ndarray) -> RodScale:
        """Fit the scale to triangulated rod markers.

        Parameters
        ----------
        points_3d
            ``(views, markers, 3)`` or ``(markers, 3)``: the markers in arbitrary units,
            in the order of ``marker_spacing_m``.

        Returns
        -------
        RodScale
            ``self``, with ``scale_``, ``direction_``, ``residuals_m_`` and ``rms_m_``.
        """
        owner = "RodScale.fit"
        s = np.asarray(self.marker_spacing_m, dtype=float).reshape(-1)
        if s.size < 2 or not np.isfinite(s).all() or np.ptp(s) <= 0:
            raise InvalidInput("need at least two distinct, finite marker positions",
                               source="RodScale", field="marker_spacing_m")
        p = _points(points_3d, owner, "points_3d", views=True)
        if p.shape[1] != s.size:
            raise InvalidInput(f"expected {s.size} markers (marker_spacing_m), got "
                               f"{p.shape[1]}", source=owner, field="points_3d")
        slopes, centres, s_means = [], [], []
        for v, pv in enumerate(p):
            ok = np.isfinite(pv).all(axis=1)
            if ok.sum() < 2 or np.ptp(s[ok]) <= 0:
                raise InvalidInput(f"view {v} has fewer than two distinct valid markers",
                                   source=owner, field="points_3d")
            sv = s[ok] - s[ok].mean()
            b = sv @ (pv[ok] - pv[ok].mean(axis=0)) / (sv @ sv)
            if not np.linalg.norm(b) > 0:
                raise InvalidInput(f"view {v}: the markers coincide", source=owner,
                                   field="points_3d")
            slopes.append(b)
            centres.append(pv[ok].mean(axis=0))
            s_means.append(s[ok].mean())
        slopes = np.array(slopes)
        lengths = np.linalg.norm(slopes, axis=1)
        scale = float(1.0 / lengths.mean())
        direction = slopes / lengths[:, None]
        model = (np.array(centres)[:, None] + direction[:, None]
                 * (s[None, :, None] - np.array(s_means)[:, None, None]) / scale)
        residuals = np.linalg.norm(p - model, axis=-1) * scale
        self.scale_ = scale
        self.direction_ = direction
        self.residuals_m_ = residuals
        self.rms_m_ = float(np.sqrt(np.nanmean(residuals ** 2)))
        return self


def world_from_rod(rod_points: np.ndarray, *, floor_points: np.ndarray | None = None,
                   up: Sequence[float] | None = None,
                   above: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World frame from a rod lying on the floor: ``X_world = R X + t``.

    Origin at the rod's first marker, x along the rod (first → last marker, fitted line),
    z up along the floor normal, y = z × x (right-handed).  The normal comes from the
    best-fit plane (SVD) through the rod and ``floor_points`` when they hold at least
    three non-collinear points (some floor point at least 5 % of the rod's length off
    its line), otherwise from ``up`` made orthogonal to the rod.

    Parameters
    ----------
    rod_points
        ``(markers, 3)``: the rod's markers in order, in the input frame (metric after
        :class:`RodScale`).  NaN rows are ignored; the first valid one is the origin.
    floor_points
        ``(points, 3)``: further points on the floor (e.g. the rod in other placements).
    up
        ``(3,)``: a direction pointing up, in the input frame (e.g. a standing rod or
        the dropped object's fall, reversed).  Also fixes the sign of the plane's normal.
    above
        ``(3,)``: a point known to be above the floor (e.g. a camera centre), to fix the
        sign of the normal when ``up`` is not given; default the input frame's origin.

    Returns
    -------
    R, t
        ``(3, 3)`` rotation and ``(3,)`` translation, input frame → world frame.
    """
    owner = "world_from_rod"
    rod = _points(rod_points, owner, "rod_points", views=False)
    rod = rod[np.isfinite(rod).all(axis=1)]
    if len(rod) < 2:
        raise InvalidInput("need at least two valid rod markers", source=owner,
                           field="rod_points")
    origin = rod[0]
    centred = rod - rod.mean(axis=0)
    x = np.linalg.svd(centred, full_matrices=False)[2][0]
    if x @ (rod[-1] - rod[0]) < 0:
        x = -x
    span = float(np.linalg.norm(rod[-1] - rod[0]))
    if not span > 0:
        raise InvalidInput("the rod's markers coincide", source=owner, field="rod_points")
    up_v = None
    if up is not None:
        up_v = np.asarray(up, dtype=float).reshape(-1)
        if up_v.shape != (3,) or not np.isfinite(up_v).all():
            raise InvalidInput(f"expected 3 finite numbers, got {up_v.tolist()}",
                               source=owner, field="up")
    pts, planar = rod, False
    if floor_points is not None:
        extra = _points(floor_points, owner, "floor_points", views=False)
        extra = extra[np.isfinite(extra).all(axis=1)]
        off_line = extra - rod.mean(axis=0)
        off_line = off_line - np.outer(off_line @ x, x)
        pts = np.vstack([rod, extra])
        planar = len(extra) > 0 and np.linalg.norm(off_line, axis=1).max() >= \
            _MIN_FLOOR_SPREAD * span
    if planar:
        z = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)[2][2]
        z = z - (z @ x) * x
        if up_v is not None:
            sign_ref = up_v
        else:
            ref = np.zeros(3) if above is None else np.asarray(above, dtype=float).reshape(3)
            sign_ref = ref - pts.mean(axis=0)
            if abs(sign_ref @ z) < _COLLINEAR_TOL * span:
                raise InvalidInput("cannot tell up from down: the reference point lies on "
                                   "the floor; pass `up` or `above`", source=owner,
                                   field="above")
        if sign_ref @ z < 0:
            z = -z
    elif up_v is not None:
        z = up_v - (up_v @ x) * x
        if not np.linalg.norm(z) > _COLLINEAR_TOL * np.linalg.norm(up_v):
            raise InvalidInput("`up` is parallel to the rod", source=owner, field="up")
    else:
        raise InvalidInput("the floor is undetermined: give floor_points not collinear with "
                           "the rod, or `up`", source=owner, field="floor_points")
    z = z / np.linalg.norm(z)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ origin


def scale_rig(rig: CameraRig, scale: float) -> CameraRig:
    """The rig with its world frame rescaled: ``X' = scale · X``.

    Rotations and intrinsics are unchanged; translations are multiplied by ``scale``
    (camera centres move with the points).  With ``scale = RodScale.scale_`` (metres per
    unit) a rig in arbitrary units becomes metric.
    """
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected CameraRig, got {type(rig).__name__}", source="scale_rig",
                           field="rig")
    k = positive_finite(scale, "scale_rig", "scale")
    return CameraRig(tuple(c.with_pose(c.R, c.t * k) for c in rig))


def transform_rig(rig: CameraRig, R: np.ndarray, t: np.ndarray) -> CameraRig:
    """The rig in a new world frame ``X' = R X + t`` (e.g. from :func:`world_from_rod`).

    A camera ``x_c = R_c X + t_c`` becomes ``x_c = (R_c Rᵀ) X' + (t_c − R_c Rᵀ t)``; every
    camera sees every point at the same pixel as before.

    Parameters
    ----------
    rig
        The cameras.
    R, t
        ``(3, 3)`` proper rotation and ``(3,)`` translation, old world → new world.
    """
    owner = "transform_rig"
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected CameraRig, got {type(rig).__name__}", source=owner,
                           field="rig")
    R, t = rigid_pose(R, t, owner, atol=1e-9)
    return CameraRig(tuple(c.with_pose(c.R @ R.T, c.t - c.R @ R.T @ t) for c in rig))
