"""Vectorised geometry of the Plug-in-Gait-style model: frames, chord function, Cardan angles.

Every function works on many frames at once; a segment frame is a rotation matrix of
shape ``(frames, 3, 3)`` whose columns are the segment's X, Y, Z axes in lab
coordinates (X anterior, Y left, Z proximal/up, as Plug-in Gait defines them).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "unit", "frame_from_xz", "frame_from_yz", "chord_centre", "davis_hip_centres",
    "harrington_hip_centres",
    "relative", "cardan_yxz", "cardan_yzx", "rot_y", "rot_z",
]


def unit(v: np.ndarray) -> np.ndarray:
    """Vectors ``(..., 3)`` scaled to length 1 (NaN where the length is 0 or NaN)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / n, np.nan)


def frame_from_xz(x: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """Right-handed frames ``(frames, 3, 3)`` with X along ``x`` and Z in the x–z_hint plane."""
    x = unit(x)
    y = unit(np.cross(z_hint, x))
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def frame_from_yz(y_hint: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Right-handed frames ``(frames, 3, 3)`` with Z along ``z`` and Y in the y_hint–z plane."""
    z = unit(z)
    x = unit(np.cross(y_hint, z))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def chord_centre(proximal: np.ndarray, wand: np.ndarray, lateral: np.ndarray,
                 offset_m: float | np.ndarray) -> np.ndarray:
    """Joint centre by Plug-in Gait's chord function, shape ``(frames, 3)``, metres.

    The centre ``J`` lies in the plane of ``proximal``, ``wand`` and ``lateral``, at
    ``offset_m`` (half the joint width plus the marker radius) from ``lateral``, with a
    right angle at ``J`` between ``proximal`` and ``lateral``, on the side of the
    ``lateral``→``proximal`` line away from the wand marker (which is lateral).

    Parameters
    ----------
    proximal
        The proximal joint centre (hip centre for the knee, knee centre for the ankle),
        shape ``(frames, 3)``.
    wand, lateral
        The wand marker (THI / TIB) and the lateral joint marker (KNE / ANK), ``(frames, 3)``.
    offset_m
        Distance from ``lateral`` to the centre, metres.
    """
    d_vec = proximal - lateral
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    u = d_vec / d
    t = wand - lateral
    w = -unit(t - np.sum(t * u, axis=-1, keepdims=True) * u)
    with np.errstate(invalid="ignore"):
        c = offset_m / d
        s = np.sqrt(1.0 - c**2)
    return lateral + offset_m * (c * u + s * w)


def davis_hip_centres(leg_length_m: float, inter_asis_m: float, asis_trochanter_m: tuple,
                      marker_radius_m: float) -> np.ndarray:
    """Hip joint centres in the pelvis frame by the Davis et al. (1991) regression.

    Parameters
    ----------
    leg_length_m
        Mean leg length, metres.
    inter_asis_m
        Distance between the ASIS markers, metres.
    asis_trochanter_m
        ASIS–trochanter distance of the (left, right) side, metres.
    marker_radius_m
        Marker radius, metres.

    Returns
    -------
    numpy.ndarray
        Shape ``(2, 3)``: the (left, right) hip centres, metres, in the pelvis frame
        (origin mid-ASIS, X anterior, Y left, Z up).
    """
    theta, beta = 0.5, 0.314  # rad, Davis et al. (1991) as used by Plug-in Gait
    c = leg_length_m * 0.115 - 0.0153
    out = np.empty((2, 3))
    for i, (at, sign) in enumerate(zip(asis_trochanter_m, (1.0, -1.0), strict=True)):
        out[i, 0] = (-at - marker_radius_m) * np.cos(beta) + c * np.cos(theta) * np.sin(beta)
        out[i, 1] = sign * (inter_asis_m / 2.0 - c * np.sin(theta))
        out[i, 2] = (-at - marker_radius_m) * np.sin(beta) - c * np.cos(theta) * np.cos(beta)
    return out


def harrington_hip_centres(pelvis_width_m: float, pelvis_depth_m: float) -> np.ndarray:
    """Hip joint centres in the pelvis frame by Harrington et al. (2007), J Biomech 40:595.

    Their regression (ISB pelvis frame: X anterior, Y up, Z right, origin mid-ASIS):
    ``x = −0.24 PD − 9.9 mm``, ``y = −0.30 PW − 10.9 mm``, ``z = ±(0.33 PW + 7.3 mm)``,
    with PW the inter-ASIS and PD the mid-ASIS to mid-PSIS (or sacral marker) distance.
    Assumption: PW and PD are measured between the skin markers as given, without
    removing the marker radius (the regression was fitted to landmark positions; a
    14 mm marker makes PD about 14 mm longer, moving the centre 3 mm posterior).

    Parameters
    ----------
    pelvis_width_m, pelvis_depth_m
        PW and PD, metres.

    Returns
    -------
    numpy.ndarray
        Shape ``(2, 3)``: (left, right) hip centres, metres, in the Plug-in-Gait pelvis
        frame (origin mid-ASIS, X anterior, Y left, Z up).
    """
    x = -0.24 * pelvis_depth_m - 0.0099
    y = 0.33 * pelvis_width_m + 0.0073
    z = -0.30 * pelvis_width_m - 0.0109
    return np.array([[x, y, z], [x, -y, z]])


def relative(proximal: np.ndarray, distal: np.ndarray) -> np.ndarray:
    """Rotation of ``distal`` in ``proximal`` coordinates, ``(frames, 3, 3)``."""
    return np.einsum("fji,fjk->fik", proximal, distal)


def cardan_yxz(R: np.ndarray) -> np.ndarray:
    """Angles ``(a, b, c)`` with ``R = Ry(a) Rx(b) Rz(c)``, shape ``(frames, 3)``, radians."""
    a = np.arctan2(R[:, 0, 2], R[:, 2, 2])
    b = np.arcsin(np.clip(-R[:, 1, 2], -1.0, 1.0))
    c = np.arctan2(R[:, 1, 0], R[:, 1, 1])
    return np.stack([a, b, c], axis=-1)


def cardan_yzx(R: np.ndarray) -> np.ndarray:
    """Angles ``(a, b, c)`` with ``R = Ry(a) Rz(c) Rx(b)``, shape ``(frames, 3)``, radians.

    ``a`` is about Y, ``b`` about the distal X (last), ``c`` about the floating Z.
    """
    a = np.arctan2(-R[:, 2, 0], R[:, 0, 0])
    c = np.arcsin(np.clip(R[:, 1, 0], -1.0, 1.0))
    b = np.arctan2(R[:, 1, 2], R[:, 1, 1])
    return np.stack([a, b, c], axis=-1)


def rot_y(angle_rad: np.ndarray | float) -> np.ndarray:
    """Rotation about Y, ``(3, 3)`` or ``(frames, 3, 3)``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.moveaxis(np.array([[c, z, s], [z, o, z], [-s, z, c]]), (0, 1), (-2, -1))


def rot_z(angle_rad: np.ndarray | float) -> np.ndarray:
    """Rotation about Z, ``(3, 3)`` or ``(frames, 3, 3)``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.moveaxis(np.array([[c, -s, z], [s, c, z], [z, z, o]]), (0, 1), (-2, -1))
