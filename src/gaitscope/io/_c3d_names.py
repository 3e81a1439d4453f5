"""Names shared by the C3D reader and writer: PiG angle labels, events, PROCESSING keys."""

from __future__ import annotations

import re
from collections.abc import Iterable

from gaitscope.skeleton import PIG_ANGLE_COMPONENTS

__all__ = [
    "ANGLE_AXES", "CONTEXT_SIDE", "KIND_DESCRIPTION", "KIND_ICON", "KIND_LABEL", "LABEL_KIND",
    "OUTPUT_TYPES", "PROCESSING_MM", "SIDE_CONTEXT", "angle_components", "angle_labels",
    "unique",
]

ANGLE_AXES = ("x", "y", "z")

LABEL_KIND = {"foot strike": "heel_strike", "foot off": "toe_off"}
"""Lower-cased C3D ``EVENT:LABELS`` → :data:`gaitscope.data.EVENT_KINDS`; others 'general'."""
KIND_LABEL = {"heel_strike": "Foot Strike", "toe_off": "Foot Off", "general": "General"}
KIND_ICON = {"heel_strike": 1, "toe_off": 2, "general": 0}
KIND_DESCRIPTION = {"heel_strike": "The instant the heel strikes the ground",
                    "toe_off": "The instant the toe leaves the ground", "general": ""}
CONTEXT_SIDE = {"left": "L", "right": "R"}
SIDE_CONTEXT = {"L": "Left", "R": "Right", "": "General"}

OUTPUT_TYPES = {"ANGLES": "ANGLE", "FORCES": "FORCE", "MOMENTS": "MOMENT", "POWERS": "POWER",
                "SCALARS": "SCALAR", "REACTIONS": "REACTION"}
"""Vicon's ``POINT`` lists of model outputs → the stem of their ``*_UNITS`` parameter."""

PROCESSING_MM = {
    "LLegLength": "leg_length_l_m", "RLegLength": "leg_length_r_m",
    "LKneeWidth": "knee_width_l_m", "RKneeWidth": "knee_width_r_m",
    "LAnkleWidth": "ankle_width_l_m", "RAnkleWidth": "ankle_width_r_m",
    "InterAsisDistance": "inter_asis_m",
    "LAsisTrocanterDistance": "asis_trochanter_l_m",
    "RAsisTrocanterDistance": "asis_trochanter_r_m",
    "MarkerDiameter": "marker_diameter_m",
}
"""Vicon ``PROCESSING`` parameters (millimetres) → :data:`SUBJECT_PARAMETERS` (metres)."""


def _pig_components() -> dict[str, tuple[str, str, str]]:
    return dict(PIG_ANGLE_COMPONENTS)


def angle_components(label: str) -> tuple[str, str, str]:
    """Names of the X, Y, Z columns of the C3D angle point ``label``.

    :data:`gaitscope.skeleton.PIG_ANGLE_COMPONENTS` where it knows the label
    (``"LKneeAngles"`` → ``knee_flexion_l`` …), else ``label_x``, ``label_y``, ``label_z``.
    """
    comps = _pig_components().get(label)
    return tuple(comps) if comps else tuple(f"{label}_{a}" for a in ANGLE_AXES)  # type: ignore


_SUFFIX = re.compile(r"^(.+)_([xyz])$")


def angle_labels(names: Iterable[str]) -> tuple[dict[str, list[int | None]], list[str]]:
    """Group angle names back into C3D point labels (the inverse of :func:`angle_components`).

    Returns
    -------
    groups
        ``{label: [column of X, column of Y, column of Z]}`` in order of first use;
        ``None`` where that component is absent.
    unknown
        Names that belong to no label.
    """
    inverse = {name: (label, axis) for label, comps in _pig_components().items()
               for axis, name in enumerate(comps)}
    groups: dict[str, list[int | None]] = {}
    unknown = []
    for col, name in enumerate(names):
        hit = inverse.get(name)
        if hit is None and (m := _SUFFIX.match(name)):
            hit = (m.group(1), ANGLE_AXES.index(m.group(2)))
        if hit is None:
            unknown.append(name)
            continue
        label, axis = hit
        slot = groups.setdefault(label, [None, None, None])
        if slot[axis] is not None:
            unknown.append(name)
        else:
            slot[axis] = col
    return groups, unknown


def unique(names: Iterable[str], fallback: str) -> list[str]:
    """``names`` made non-empty (``fallback`` + index) and unique (``_2``, ``_3`` …)."""
    out: list[str] = []
    seen: set[str] = set()
    for i, name in enumerate(names):
        base = name or f"{fallback}{i + 1}"
        new, k = base, 2
        while new in seen:
            new, k = f"{base}_{k}", k + 1
        seen.add(new)
        out.append(new)
    return out
