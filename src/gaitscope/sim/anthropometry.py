"""Synthetic subjects: segment lengths from height, with individual variation.

Proportions of body height H (Winter DA, *Biomechanics and Motor Control of Human
Movement*, 4th ed., Wiley 2009, Fig. 4.1, after Drillis & Contini 1966):

============================  =======  ===========================================
length                        × H      Winter's landmark
============================  =======  ===========================================
thigh (hip–knee)              0.245    greater trochanter 0.530 H – knee 0.285 H
shank (knee–ankle)            0.246    knee 0.285 H – ankle 0.039 H
foot length (heel–toe tip)    0.152
ankle height                  0.039
foot width                    0.055
trunk (hip centre–shoulders)  0.288    shoulder 0.818 H – trochanter 0.530 H
upper arm (shoulder–elbow)    0.186
forearm (elbow–wrist)         0.146
shoulder width                0.200    biacromial breadth 0.259 H, joint centres
                                       taken 0.03 H inside each acromion (assumed)
hip width (hip centres)       0.100    hip breadth 0.191 H; joint centres inside (assumed)
============================  =======  ===========================================

Individual variation: each length is scaled by its own factor ``1 + N(0, cv)`` (cv
3 %, shared by both sides) and a side factor ``1 + N(0, 0.5 %)`` — segment-length
CVs of adults at a given height are 3–5 % (Winter 2009, ch. 4).  Heights and masses
of random subjects follow sex-specific adult distributions (height 1.77 ± 0.07 m
men, 1.64 ± 0.065 m women; BMI 24 ± 3 kg/m²; assumed from typical European data).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gaitscope.data import Subject
from gaitscope.data.validate import ReadOnlyDict
from gaitscope.errors import InvalidInput

__all__ = ["Body", "PROPORTIONS", "make_body", "random_body"]

PROPORTIONS: dict[str, float] = {
    "thigh": 0.245, "shank": 0.246, "foot": 0.152, "ankle_height": 0.039, "foot_width": 0.055,
    "trunk": 0.288, "upper_arm": 0.186, "forearm": 0.146, "shoulder_width": 0.200,
    "hip_width": 0.100,
}
"""Segment lengths as fractions of height (Winter 2009, Fig. 4.1)."""

_SIDED = ("thigh", "shank", "foot", "ankle_height", "foot_width", "upper_arm", "forearm")


@dataclass(frozen=True, eq=False)
class Body:
    """A synthetic subject: identity plus every length the twin's skeleton needs.

    Attributes
    ----------
    subject
        The :class:`~gaitscope.data.Subject` (height, mass, sex, true bone lengths and
        the PiG parameters: leg length, knee and ankle widths, inter-ASIS distance).
    lengths_m
        Per-side lengths ``{"thigh_l": …, "shank_r": …, "foot_l": …}`` and unsided
        ``trunk``, ``shoulder_width``, ``hip_width``, metres.
    """

    subject: Subject
    lengths_m: ReadOnlyDict = field(default_factory=ReadOnlyDict)

    @property
    def height_m(self) -> float:
        return self.subject.height_m

    def length(self, segment: str, side: str | None = None) -> float:
        """Length of ``segment`` (``side`` ``"l"``/``"r"`` for sided segments)."""
        key = f"{segment}_{side}" if side else segment
        if key not in self.lengths_m:
            raise InvalidInput(f"no length {key!r}", source="sim.Body", field="lengths_m")
        return self.lengths_m[key]


def make_body(height_m: float = 1.75, mass_kg: float = 70.0, sex: str | None = None, *,
              subject_id: str = "sim01", rng: np.random.Generator | None = None,
              cv: float = 0.03) -> Body:
    """Build a subject of the given height and mass.

    Parameters
    ----------
    height_m, mass_kg, sex
        Identity; lengths scale with height.
    subject_id
        Stored in the Subject.
    rng
        Source of individual variation; ``None`` gives Winter's exact proportions.
    cv
        Coefficient of variation of each segment length (shared by both sides).
    """
    if not np.isfinite(height_m) or not 0.5 < height_m < 2.5:
        raise InvalidInput(f"height must be in (0.5, 2.5) m, got {height_m!r}",
                           source="sim.make_body", field="height_m")
    lengths: dict[str, float] = {}
    for seg, frac in PROPORTIONS.items():
        base = frac * height_m * (1.0 + (rng.normal(0.0, cv) if rng is not None else 0.0))
        if seg in _SIDED:
            for s in "lr":
                side = 1.0 + (rng.normal(0.0, 0.005) if rng is not None else 0.0)
                lengths[f"{seg}_{s}"] = base * side
        else:
            lengths[seg] = base
    bones = {f"{seg}_{s}": lengths[f"{seg}_{s}"] for seg in ("thigh", "shank", "foot",
                                                          "upper_arm", "forearm") for s in "lr"}
    bones.update(pelvis_width=lengths["hip_width"], shoulder_width=lengths["shoulder_width"],
                 trunk=lengths["trunk"])
    params = {
        **{f"leg_length_{s}_m": lengths[f"thigh_{s}"] + lengths[f"shank_{s}"]
           + 0.5 * lengths[f"ankle_height_{s}"] + 0.03 * height_m for s in "lr"},
        **{f"knee_width_{s}_m": 0.058 * height_m for s in "lr"},
        **{f"ankle_width_{s}_m": 0.040 * height_m for s in "lr"},
        "inter_asis_m": 0.143 * height_m,
    }
    subject = Subject(subject_id, height_m=height_m, mass_kg=mass_kg, sex=sex,
                      bone_lengths_m=bones, parameters=params)
    return Body(subject, ReadOnlyDict(lengths))


def random_body(rng: np.random.Generator, *, sex: str | None = None,
                subject_id: str = "sim01") -> Body:
    """A random adult: sex (if not given), height, BMI-based mass and lengths from ``rng``."""
    sex = sex if sex is not None else str(rng.choice(["F", "M"]))
    mean, sd = (1.77, 0.07) if sex == "M" else (1.64, 0.065)
    height = float(np.clip(rng.normal(mean, sd), mean - 3 * sd, mean + 3 * sd))
    bmi = float(np.clip(rng.normal(24.0, 3.0), 18.0, 32.0))
    return make_body(height, round(bmi * height ** 2, 1), sex, subject_id=subject_id, rng=rng)
