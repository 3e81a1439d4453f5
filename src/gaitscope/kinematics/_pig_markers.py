"""Plug-in Gait's markers: finding a label, the pelvis frame, and joint-centre placement.

Private to :mod:`gaitscope.kinematics.pig`.  A label is looked up as the PiG label
(``LKNE``) or its canonical name (``knee_lat_l``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gaitscope.data.motion import Motion
from gaitscope.errors import InvalidInput
from gaitscope.kinematics import _pig_geometry as geo
from gaitscope.kinematics.measurements import Measurement, missing_measurement
from gaitscope.skeleton import PIG_MARKERS

__all__ = ["HIP_CENTRES", "find", "marker", "pelvis", "mean_distance", "joint_centre",
           "hip_centres"]

HIP_CENTRES = ("davis", "harrington", "markers")
"""How the Plug-in-Gait model places the hip centres (``PlugInGait(hip_centre=…)``)."""
_SIDES = ("l", "r")


def find(motion: Motion, label: str) -> np.ndarray | None:
    """Trajectory ``(frames, 3)`` of a PiG label or its canonical name; None if absent."""
    for name in (label, PIG_MARKERS.get(label, label)):
        if name in motion.names:
            return motion[name]
    return None


def marker(motion: Motion, label: str, source: str) -> np.ndarray:
    """Trajectory ``(frames, 3)`` of a PiG label, or of its canonical name."""
    found = find(motion, label)
    if found is None:
        raise InvalidInput(f"marker {label} ({PIG_MARKERS.get(label, label)}) is missing",
                           source=source, field=label)
    return found


def pelvis(mo: Motion, src: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Origin ``(frames, 3)``, frame ``(frames, 3, 3)`` and the sacrum point used
    ``(frames, 3)``: SACR where it is seen, else the PSIs' mid-point (frame by frame)."""
    lasi, rasi = marker(mo, "LASI", src), marker(mo, "RASI", src)
    sacr = find(mo, "SACR")
    lpsi, rpsi = find(mo, "LPSI"), find(mo, "RPSI")
    psi = None if lpsi is None or rpsi is None else (lpsi + rpsi) / 2.0
    if sacr is None and psi is None:
        raise InvalidInput("marker SACR (sacrum) is missing, and LPSI/RPSI are not both "
                           "there", source=src, field="SACR")
    if sacr is None:
        back = psi
    elif psi is None:
        back = sacr
    else:
        back = np.where(np.isfinite(sacr).all(axis=1, keepdims=True), sacr, psi)
    origin = (lasi + rasi) / 2.0
    y = geo.unit(lasi - rasi)
    x = geo.unit((origin - back) - np.sum((origin - back) * y, axis=1, keepdims=True) * y)
    return origin, np.stack([x, y, np.cross(x, y)], axis=-1), back


def mean_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance of two trajectories ``(frames, 3)`` over the frames showing both."""
    d = np.linalg.norm(a - b, axis=1)
    d = d[np.isfinite(d)]
    return float(np.mean(d)) if d.size else float("nan")


def joint_centre(mo: Motion, proximal: np.ndarray, lateral: np.ndarray, medial: str,
                 wand: str, m: Mapping[str, Measurement], width: str, src: str
                 ) -> np.ndarray:
    """A knee or ankle centre ``(frames, 3)``: the mid-point of the lateral and medial
    markers where the medial (label ``medial``) is seen, else Plug-in Gait's chord
    function on the ``wand`` marker with half the joint ``width`` plus the marker radius."""
    med = find(mo, medial)
    seen = None if med is None else np.isfinite(med).all(axis=1, keepdims=True)
    if seen is not None and seen.all():
        return (lateral + med) / 2.0
    if width not in m:
        raise missing_measurement(width, src)
    chord = geo.chord_centre(proximal, marker(mo, wand, src), lateral,
                             m[width].value_m / 2.0 + m["marker_diameter_m"].value_m / 2.0)
    return chord if seen is None else np.where(seen, (lateral + med) / 2.0, chord)


def hip_centres(method: str, mo: Motion, origin: np.ndarray, frame: np.ndarray,
                m: Mapping[str, Measurement], src: str) -> np.ndarray:
    """Hip centres ``(2, 3)`` (left, right) in the pelvis frame, metres, by ``method``
    (:data:`HIP_CENTRES`); ``origin (frames, 3)`` and ``frame (frames, 3, 3)`` are the
    pelvis's."""
    if method not in HIP_CENTRES:
        raise InvalidInput(f"expected one of {', '.join(HIP_CENTRES)}, got {method!r}",
                           source="PlugInGait", field="hip_centre")

    def need(key: str) -> float:
        if key not in m:
            raise missing_measurement(key, src)
        return m[key].value_m

    if method == "markers":
        local = [np.einsum("fji,fj->fi", frame, marker(mo, f"hip_{s}", src) - origin)
                 for s in _SIDES]
        seen = [v[np.isfinite(v).all(axis=1)] for v in local]
        if not all(len(v) for v in seen):
            raise InvalidInput("no frame shows the hip centre with the pelvis markers",
                               source=src, field="hip_l")
        return np.stack([v.mean(axis=0) for v in seen])
    if method == "harrington":
        return geo.harrington_hip_centres(need("inter_asis_m"), need("pelvis_depth_m"))
    leg = (need("leg_length_l_m") + need("leg_length_r_m")) / 2.0
    return geo.davis_hip_centres(leg, need("inter_asis_m"),
                                 (need("asis_trochanter_l_m"), need("asis_trochanter_r_m")),
                                 need("marker_diameter_m") / 2.0)
