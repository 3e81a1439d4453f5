"""The person being measured."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from gaitscope.data.validate import ReadOnlyDict, positive_or_nan, set_frozen
from gaitscope.errors import InvalidInput

__all__ = ["Subject", "SUBJECT_PARAMETERS"]

SUBJECT_PARAMETERS = (
    "leg_length_l_m", "leg_length_r_m",
    "knee_width_l_m", "knee_width_r_m",
    "ankle_width_l_m", "ankle_width_r_m",
    "inter_asis_m", "asis_trochanter_l_m", "asis_trochanter_r_m",
    "marker_diameter_m",
)
"""Known anthropometric parameters (those a Plug-in-Gait-style model needs), metres."""


@dataclass(frozen=True, eq=False)
class Subject:
    """Identity and anthropometry of one subject.

    Parameters
    ----------
    id
        Subject identifier.
    height_m, mass_kg
        Body height (m) and mass (kg); NaN if unknown.
    sex
        ``"F"``, ``"M"`` or ``None``.
    bone_lengths_m
        Measured or known segment lengths, e.g. ``{"thigh_r": 0.42}``, metres.
    parameters
        Anthropometric measurements keyed by :data:`SUBJECT_PARAMETERS`, metres.
    """

    id: str
    height_m: float = math.nan
    mass_kg: float = math.nan
    sex: str | None = None
    bone_lengths_m: Mapping[str, float] = field(default_factory=dict)
    parameters: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        owner = "Subject"
        if not isinstance(self.id, str) or not self.id:
            raise InvalidInput("must be a non-empty string", source=owner, field="id")
        set_frozen(self, "height_m", positive_or_nan(self.height_m, owner, "height_m"))
        set_frozen(self, "mass_kg", positive_or_nan(self.mass_kg, owner, "mass_kg"))
        if self.sex not in (None, "F", "M"):
            raise InvalidInput(f"must be 'F', 'M' or None, got {self.sex!r}", source=owner,
                               field="sex")
        bones = {str(k): positive_or_nan(v, owner, f"bone_lengths_m[{k}]")
                 for k, v in dict(self.bone_lengths_m).items()}
        params = {}
        for k, v in dict(self.parameters).items():
            if k not in SUBJECT_PARAMETERS:
                raise InvalidInput(f"unknown parameter {k!r}; known: "
                                   f"{', '.join(SUBJECT_PARAMETERS)}", source=owner,
                                   field="parameters")
            params[k] = positive_or_nan(v, owner, f"parameters[{k}]")
        set_frozen(self, "bone_lengths_m", ReadOnlyDict(bones))
        set_frozen(self, "parameters", ReadOnlyDict(params))

    def __repr__(self) -> str:
        return f"Subject({self.id!r}, height_m={self.height_m:g}, mass_kg={self.mass_kg:g})"
