"""The subject measurements a Plug-in-Gait-style model uses, and where each came from.

Plug-in Gait takes the subject's measurements (leg length, knee and ankle widths …)
from the static session.  Vicon writes them into the ``PROCESSING`` group of both the
static and the walking trial's C3D files, and some exports leave the static's at zero;
a zero (or a missing value) is no measurement.  :func:`subject_measurements` takes
each measurement from the first place that has it, in order of precedence:

1. given for the analysis (``gaitscope analyze --measure``);
2. the static trial's subject measurements;
3. the walking trial's;

and :func:`completed` adds what the model can derive: a side missing from the other
side, the inter-ASIS distance measured between the ASIS markers, the ASIS–trochanter
distance by Plug-in Gait's regression on leg length.  Every value keeps its source
(:class:`Measurement`), for the result files and the report.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from gaitscope.data.subject import SUBJECT_PARAMETERS
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput

__all__ = ["Measurement", "MEASUREMENT_SOURCES", "subject_measurements", "completed",
           "missing_measurement", "words"]

MEASUREMENT_SOURCES = {
    "given": "given for this analysis",
    "static": "the static trial's subject measurements",
    "walk": "the walking trial's subject measurements",
    "markers": "measured between the markers",
    "regression": "Plug-in Gait's regression on leg length (0.1288 × leg length − 48.56 mm)",
    "other_side": "the other side's",
    "default": "the usual value (not measured)",
}
""":attr:`Measurement.source` → what it means, in words."""

_WORDS = {"leg_length": "leg length", "knee_width": "knee width",
          "ankle_width": "ankle width", "inter_asis": "inter-ASIS distance",
          "asis_trochanter": "ASIS–trochanter distance", "marker_diameter": "marker diameter",
          "pelvis_depth": "pelvis depth"}


@dataclass(frozen=True)
class Measurement:
    """One subject measurement and its source.

    Attributes
    ----------
    value_m
        Metres.
    source
        A key of :data:`MEASUREMENT_SOURCES`.
    file
        The file it was read or measured from, where there is one.
    """

    value_m: float
    source: str
    file: str = ""

    def as_dict(self) -> dict[str, float | str]:
        """Value, source (key and words) and file, for result files."""
        return {"value_m": self.value_m, "source": self.source,
                "description": MEASUREMENT_SOURCES[self.source], "file": self.file}


def words(key: str) -> str:
    """``"leg_length_l_m"`` → ``"leg length (left)"``."""
    base = key.removesuffix("_m")
    side = {"_l": " (left)", "_r": " (right)"}.get(base[-2:], "")
    base = base[:-2] if side else base
    return _WORDS.get(base, base.replace("_", " ")) + side


def _positive(value: object) -> float | None:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def subject_measurements(given: Mapping[str, float] | None = None,
                         trials: Sequence[tuple[str, Trial | None]] = (), *,
                         owner: str = "PlugInGait") -> dict[str, Measurement]:
    """The measurements known for a subject, each from its first source (module notes).

    Parameters
    ----------
    given
        Measurements given for the analysis, keys of
        :data:`gaitscope.data.SUBJECT_PARAMETERS`, metres (zero or NaN: not given).
    trials
        ``(source, trial)`` pairs in order of precedence, ``source`` ``"static"`` or
        ``"walk"``; each trial's ``subject.parameters`` (a trial may be ``None``).
    owner
        Named in the error.

    Returns
    -------
    dict
        Key → :class:`Measurement`, only the keys some source holds.

    Raises
    ------
    InvalidInput
        A given key is unknown or its value is not a number.
    """
    out: dict[str, Measurement] = {}
    for key, value in dict(given or {}).items():
        if key not in SUBJECT_PARAMETERS:
            raise InvalidInput(f"unknown measurement; known: {', '.join(SUBJECT_PARAMETERS)}",
                               source=owner, field=f"measurements[{key}]")
        try:
            float(value)
        except (TypeError, ValueError):
            raise InvalidInput(f"expected a number in metres, got {value!r}",
                               source=owner, field=f"measurements[{key}]") from None
        if (v := _positive(value)) is not None:
            out[key] = Measurement(v, "given")
    for source, trial in trials:
        if trial is None or trial.subject is None:
            continue
        file = str(trial.meta.get("source", ""))
        for key, value in trial.subject.parameters.items():
            if key not in out and (v := _positive(value)) is not None:
                out[key] = Measurement(v, source, file)
    return out


def completed(known: Mapping[str, Measurement], *,
              inter_asis: Callable[[], tuple[float, str]]) -> dict[str, Measurement]:
    """``known`` with what the model derives: a side from the other side, the
    inter-ASIS distance measured (``inter_asis() -> (metres, file)``, called only when
    it is not known) and the ASIS–trochanter distance from leg length (Plug-in Gait's
    regression ``0.1288 · leg length − 48.56 mm``)."""
    m = dict(known)
    for base in ("leg_length", "knee_width", "ankle_width"):
        left, right = f"{base}_l_m", f"{base}_r_m"
        for a, b in ((left, right), (right, left)):
            if a not in m and b in m:
                m[a] = Measurement(m[b].value_m, "other_side", m[b].file)
    if "inter_asis_m" not in m:
        value, file = inter_asis()
        if _positive(value) is not None:
            m["inter_asis_m"] = Measurement(float(value), "markers", file)
    for s in ("l", "r"):
        leg = m.get(f"leg_length_{s}_m")
        if f"asis_trochanter_{s}_m" not in m and leg is not None:
            m[f"asis_trochanter_{s}_m"] = Measurement(0.1288 * leg.value_m - 0.04856,
                                                      "regression", leg.file)
    return m


def missing_measurement(key: str, source: str) -> InvalidInput:
    """The error for a measurement the model needs and no source holds."""
    name = key.removesuffix("_m")
    return InvalidInput(f"the subject's {words(key)} is needed and is neither in the static "
                        f"nor in the walking trial (a zero there is no measurement): measure "
                        f"it and give it in millimetres, e.g. {name}=100", source=source,
                        field=key)
