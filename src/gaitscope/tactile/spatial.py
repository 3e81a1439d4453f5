"""Spatial fusion of one camera with a pressure walkway (seed 000, §2.1.2, eqs. 2–6).

Coordinate systems
    *O1-xyz* (seed 000 Fig. 8): origin at the optical centre, Z along the optical axis;
    eq. (3) ``(X, Y, Z) = −γ (x, y, p)`` puts the image plane at z = +p and the scene at
    Z < 0.  With OpenCV camera axes (x right, y down, z forward) this is
    ``O1 = (x_cv, −y_cv, −z_cv)``: X points to the image's left, Y up, and the image
    coordinates are ``x' = −p x_n``, ``y' = p y_n`` (``x_n, y_n`` the normalised,
    undistorted coordinates).  All lengths here are metres (image-plane coordinates
    too: ``p`` is the focal length in metres, e.g. 0.027 m in seed 000 §3).

    *O2-xy* (walkway coordinates): origin at frame corner *b*, x along *bc* (length L),
    y along *ba* (width W), metres; sensor ``(i, j)`` sits at ``(j cs, i cs)`` —
    *i* counts sensors along *ba*, *j* along *bc* (seed 000 eq. (6)).

Assumptions
    Eq. (6) as printed lacks the minus sign of eq. (3); we keep eq. (3)'s sign so that
    the walkway lies at Z < 0 like every other point (lengths do not change either way).
    Eq. (6) is exact (not an approximation) because *a, b, c* are corners of a
    rectangle: the point is ``b + (x/L)(c − b) + (y/W)(a − b)``.
"""

from __future__ import annotations

import cv2
import numpy as np

from gaitscope.data import Camera, Pressure
from gaitscope.errors import InvalidInput

__all__ = ["image_coordinates", "lab_to_o1", "o1_to_lab", "eq2_deviation", "frame_gammas",
           "walkway_to_camera", "sensor_to_camera", "sensing_columns"]

_SRC = "tactile.spatial"


def _array(value: object, shape_tail: tuple[int, ...], field: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim < len(shape_tail) or arr.shape[arr.ndim - len(shape_tail):] != shape_tail:
        raise InvalidInput(f"expected shape (..., {', '.join(map(str, shape_tail))}), got "
                           f"{arr.shape}", source=_SRC, field=field)
    return arr


def _positive(value: object, field: str) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=_SRC,
                           field=field) from None
    if not (np.isfinite(x) and x > 0):
        raise InvalidInput(f"must be finite and > 0, got {x!r}", source=_SRC, field=field)
    return x


def image_coordinates(camera: Camera, uv_px: np.ndarray, *, focal_m: float) -> np.ndarray:
    """Pixels → seed 000 image-plane coordinates ``(x', y')`` in O1, metres.

    Parameters
    ----------
    camera
        The camera (intrinsics and lens model are used, not its pose).
    uv_px
        Pixel points, ``(..., 2)``; NaN stays NaN.
    focal_m
        The focal length p of eq. (3), metres (seed 000: 0.027).  Any positive value
        gives the same 3D results; it only sets the unit of γ.

    Returns
    -------
    np.ndarray
        ``(..., 2)``: ``x' = −p x_n``, ``y' = p y_n`` (module notes).
    """
    if not isinstance(camera, Camera):
        raise InvalidInput(f"expected a Camera, got {type(camera).__name__}", source=_SRC,
                           field="camera")
    p = _positive(focal_m, "focal_m")
    xy = camera.undistort_points(_array(uv_px, (2,), "uv_px"), normalised=True)
    return np.stack([-p * xy[..., 0], p * xy[..., 1]], axis=-1)


def lab_to_o1(camera: Camera, points_m: np.ndarray) -> np.ndarray:
    """World points ``(..., 3)`` → O1-xyz ``(..., 3)``: ``(x_cv, −y_cv, −z_cv)``."""
    pc = camera.to_camera(_array(points_m, (3,), "points_m"))
    return pc * np.array([1.0, -1.0, -1.0])


def o1_to_lab(camera: Camera, points_o1: np.ndarray) -> np.ndarray:
    """O1-xyz points ``(..., 3)`` → world points ``(..., 3)`` (inverse of :func:`lab_to_o1`)."""
    pc = _array(points_o1, (3,), "points_o1") * np.array([1.0, -1.0, -1.0])
    return (pc - camera.t) @ camera.R


def eq2_deviation(corners: np.ndarray) -> float:
    """How far the frame image is from seed 000 eq. (2), dimensionless.

    Eq. (2): ``y_a'/x_a' = y_b'/x_b' = −y_c'/x_c' = −y_d'/x_d'``.

    Parameters
    ----------
    corners
        Image-plane coordinates of a', b', c', d' in O1 (:func:`image_coordinates`),
        ``(4, 2)``.

    Returns
    -------
    float
        ``max |r_k − mean(r)|`` over the four ratios ``r`` of eq. (2); 0 when it holds.
    """
    c = _array(corners, (2,), "corners")
    if c.shape != (4, 2) or not np.isfinite(c).all():
        raise InvalidInput(f"expected 4 finite corners (4, 2), got {c.shape}", source=_SRC,
                           field="corners")
    if (np.abs(c[:, 0]) < 1e-15).any():
        raise InvalidInput("a corner lies on the image's y axis (x' = 0): eq. (2) is "
                           "undefined", source=_SRC, field="corners")
    r = c[:, 1] / c[:, 0] * np.array([1.0, 1.0, -1.0, -1.0])
    return float(np.max(np.abs(r - r.mean())))


def frame_gammas(corners: np.ndarray, *, length_m: float = 2.035) -> np.ndarray:
    """Distance ratios γ_a, γ_b, γ_c of the frame corners (seed 000, eqs. 4–5).

    ``γ_b = γ_c = L / (x_b' − x_c')`` (eq. 4, from ``X_c − X_b = L``) and
    ``γ_a = γ_b x_b' / x_a'`` (eq. 5, from ``X_a = X_b``); exact when eq. (2) holds.

    Parameters
    ----------
    corners
        a', b', c', d' in O1 image-plane metres, ``(4, 2)`` (d' is not used).
    length_m
        Frame length L (seed 000 §3: 2.035 m).

    Returns
    -------
    np.ndarray
        ``(3,)``: ``(γ_a, γ_b, γ_c)``, dimensionless.
    """
    c = _array(corners, (2,), "corners")
    if c.shape != (4, 2) or not np.isfinite(c[:3]).all():
        raise InvalidInput(f"expected corners (4, 2) with finite a', b', c', got {c.shape}",
                           source=_SRC, field="corners")
    L = _positive(length_m, "length_m")
    (xa, _), (xb, _), (xc, _) = c[:3]
    if not xb - xc > 0 or xa == 0:
        raise InvalidInput(f"need x_b' > x_c' and x_a' ≠ 0, got x_a'={xa:g}, x_b'={xb:g}, "
                           f"x_c'={xc:g}", source=_SRC, field="corners")
    gb = L / (xb - xc)
    return np.array([gb * xb / xa, gb, gb])


def walkway_to_camera(xy_m: np.ndarray, corners: np.ndarray, gammas: np.ndarray, *,
                      focal_m: float, length_m: float = 2.035,
                      width_m: float = 0.455) -> np.ndarray:
    """Walkway points (O2-xy, metres) → O1-xyz, seed 000 eq. (6).

    ``P = b + (x/L)(c − b) + (y/W)(a − b)`` with ``a = −γ_a (x_a', y_a', p)`` etc.
    (eq. 3; sign: module notes).

    Parameters
    ----------
    xy_m
        ``(..., 2)``: x along *bc*, y along *ba*, from *b*.  NaN stays NaN.
    corners
        a', b', c', d' in O1 image-plane metres, ``(4, 2)``.
    gammas
        ``(γ_a, γ_b, γ_c)``, ``(3,)`` (:func:`frame_gammas`).
    focal_m
        p, metres.
    length_m, width_m
        Frame L and W (2.035 × 0.455 m).

    Returns
    -------
    np.ndarray
        ``(..., 3)`` in O1, metres.
    """
    xy = _array(xy_m, (2,), "xy_m")
    c = _array(corners, (2,), "corners")
    g = np.asarray(gammas, dtype=float)
    if c.shape != (4, 2) or g.shape != (3,) or not np.isfinite(g).all():
        raise InvalidInput(f"expected corners (4, 2) and gammas (3,), got {c.shape} and "
                           f"{g.shape}", source=_SRC, field="gammas")
    p = _positive(focal_m, "focal_m")
    L, W = _positive(length_m, "length_m"), _positive(width_m, "width_m")
    abc = -g[:, None] * np.column_stack([c[:3], np.full(3, p)])
    a, b, cc = abc
    return b + xy[..., :1] / L * (cc - b) + xy[..., 1:2] / W * (a - b)


def sensor_to_camera(ij: np.ndarray, corners: np.ndarray, gammas: np.ndarray, *,
                     focal_m: float, pitch_m: float = 0.0084, length_m: float = 2.035,
                     width_m: float = 0.455) -> np.ndarray:
    """Sensor indices ``(i, j)`` → O1-xyz, seed 000 eq. (6) with unit ``cs``.

    Parameters
    ----------
    ij
        ``(..., 2)``: *i* along *ba*, *j* along *bc* (may be fractional), in units of
        the sensor side ``cs = pitch_m``; ``(0, 0)`` is corner *b* (seed 000 Fig. 9).
    corners, gammas, focal_m, length_m, width_m
        As in :func:`walkway_to_camera`.
    pitch_m
        Sensor side cs (8.4 mm).

    Returns
    -------
    np.ndarray
        ``(..., 3)`` in O1, metres.
    """
    ij = _array(ij, (2,), "ij")
    cs = _positive(pitch_m, "pitch_m")
    return walkway_to_camera(ij[..., ::-1] * cs, corners, gammas, focal_m=focal_m,
                             length_m=length_m, width_m=width_m)


def sensing_columns(pressure: Pressure, corners_px: np.ndarray, length_m: float,
                    width_m: float, offset_m: tuple[float, float]) -> tuple[float, float]:
    """Image column range ``(u_min, u_max)`` of the walkway's sensing area.

    The sensing area (``pressure``'s rows × columns of sensels, its corner at
    ``offset_m`` in the frame's O2 coordinates) is mapped into the image through the
    homography of the frame's corners ``corners_px (4, 2)`` (a = (0, W), b = (0, 0),
    c = (L, 0), d = (L, W)).  Temporal fusion counts only the double supports seen over
    these columns: those the walkway sees too.
    """
    frame = np.float32([[0, width_m], [0, 0], [length_m, 0], [length_m, width_m]])
    H = cv2.getPerspectiveTransform(frame, np.float32(corners_px))
    rows, cols = pressure.kpa.shape[1:]
    pr, pc = np.broadcast_to(np.asarray(pressure.pitch_m, float), (2,))
    o = np.asarray(offset_m, float)
    area = np.float32([[o, o + [rows * pr, 0], o + [rows * pr, cols * pc], o + [0, cols * pc]]])
    u = cv2.perspectiveTransform(area, H)[0][:, 0]
    return float(u.min()), float(u.max())
