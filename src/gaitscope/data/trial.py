"""One recorded (or simulated) walking trial: everything measured together."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from gaitscope.data.analog import Analog
from gaitscope.data.angles import Angles
from gaitscope.data.events import Events
from gaitscope.data.keypoints import Keypoints2D
from gaitscope.data.motion import Motion
from gaitscope.data.pressure import Pressure
from gaitscope.data.subject import Subject
from gaitscope.data.validate import ReadOnlyDict
from gaitscope.errors import InvalidInput

__all__ = ["Trial"]


@dataclass(frozen=True, eq=False)
class Trial:
    """A trial: 3D motion plus whatever else was recorded with it.

    Parameters
    ----------
    motion
        3D point trajectories (may hold zero points, e.g. a pressure-only trial).
    keypoints, pressure, events, angles, analog
        Optional recordings on the same clock as ``motion``.
    subject
        Who walked.
    label
        Gait pattern for classification (``"normal"``, ``"drop_foot"`` ...), if known.
    meta
        Free-form, read-only metadata (source file, software, model outputs ...).
    """

    motion: Motion
    keypoints: Keypoints2D | None = None
    pressure: Pressure | None = None
    events: Events | None = None
    angles: Angles | None = None
    analog: Analog | None = None
    subject: Subject | None = None
    label: str | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        expected = {"motion": Motion, "keypoints": Keypoints2D, "pressure": Pressure,
                    "events": Events, "angles": Angles, "analog": Analog, "subject": Subject}
        for name, cls in expected.items():
            value = getattr(self, name)
            if value is None and name != "motion":
                continue
            if not isinstance(value, cls):
                raise InvalidInput(f"expected {cls.__name__}, got {type(value).__name__}",
                                   source="Trial", field=name)
        if self.label is not None and not isinstance(self.label, str):
            raise InvalidInput(f"expected a string, got {self.label!r}", source="Trial",
                               field="label")
        object.__setattr__(self, "meta", ReadOnlyDict(self.meta))

    def __repr__(self) -> str:
        parts = [repr(self.motion)]
        for name in ("keypoints", "pressure", "events", "angles", "analog", "subject"):
            if getattr(self, name) is not None:
                parts.append(f"{name}={getattr(self, name)!r}")
        if self.label:
            parts.append(f"label={self.label!r}")
        return "Trial(" + ", ".join(parts) + ")"

    def replace(self, **changes: Any) -> Trial:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)
