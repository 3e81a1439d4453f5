"""The direction of progression: the frame pelvis and foot-progression angles are read in.

Plug-in Gait (Vicon Nexus) and pyCGM2 read the pelvis's rotation and the foot
progression against the lab axis (±X or ±Y) along which the pelvis moved most.  A walk
that does not run along a lab axis then shows its own heading as pelvis rotation and
foot progression: the twin's cohort walks its room's diagonal (34°) and read −33° of
pelvis rotation that way.  :func:`progression_frame` offers both:

- ``"walk"`` — X is the walk's own heading: the main horizontal axis (first principal
  component) of the pelvis's path over the trial, pointing the way it travelled (from
  its first seen to its last seen position).  A heading within
  ``lab_axis_tolerance_deg`` of a lab axis is taken as that axis: walkways are laid
  along one, the path's own drift of a few tenths of a degree is no change of heading,
  and such walks then give Vicon's numbers exactly (``bench/pig_vs_vicon.py``).
- ``"lab"`` — the lab axis along which the pelvis moved most (Vicon, pyCGM2).

In both, a pelvis that travelled less than ``min_travel_m`` over the trial (a treadmill,
standing) gives no heading: X is then the lab axis nearest the direction the pelvis
faces (its mean anterior axis), and :attr:`Progression.method` says so.  Z is the lab's
vertical (+z, up); Y = Z × X points to the walker's left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["Progression", "PROGRESSION_MODES", "PROGRESSION_METHODS", "progression_frame"]

PROGRESSION_MODES = ("walk", "lab")
"""How the direction of progression is chosen (module notes)."""

PROGRESSION_METHODS = {
    "heading": "the walk's own heading",
    "lab_axis": "the lab axis along the walk",
    "facing": "the lab axis the pelvis faces (the pelvis did not travel: treadmill or "
              "standing)",
}
""":attr:`Progression.method` → what it means, in words."""


@dataclass(frozen=True)
class Progression:
    """The direction of progression of one trial.

    Attributes
    ----------
    frame
        ``(3, 3)``: columns X (forward), Y (left), Z (up) in lab coordinates.
    heading_deg
        The angle of X from lab +X about lab +Z, degrees (−180, 180].
    method
        A key of :data:`PROGRESSION_METHODS`.
    travel_m
        How far the pelvis travelled over the trial (first to last seen frame), metres.
    """

    frame: np.ndarray
    heading_deg: float
    method: str
    travel_m: float

    def as_dict(self) -> dict[str, float | str]:
        """The heading, the method (key and words) and the travel, for result files."""
        return {"heading_deg": self.heading_deg, "method": self.method,
                "description": PROGRESSION_METHODS[self.method], "travel_m": self.travel_m}


def _lab_axis(d: np.ndarray) -> np.ndarray:
    """The lab axis (±X or ±Y) nearest the horizontal direction ``d (2,)``."""
    axis = int(np.argmax(np.abs(d)))
    out = np.zeros(2)
    out[axis] = np.sign(d[axis]) or 1.0
    return out


def progression_frame(origin_m: np.ndarray, anterior: np.ndarray, *, mode: str = "walk",
                      lab_axis_tolerance_deg: float = 3.0, min_travel_m: float = 0.5,
                      source: str = "progression") -> Progression:
    """The direction of progression of a trial (module notes).

    Parameters
    ----------
    origin_m
        The pelvis's path, ``(frames, 3)`` metres in the lab (z up); NaN where unseen.
    anterior
        The pelvis's anterior axis, ``(frames, 3)`` (unit or not), for a trial without
        travel; NaN where unseen.
    mode
        ``"walk"`` or ``"lab"`` (:data:`PROGRESSION_MODES`).
    lab_axis_tolerance_deg
        With ``"walk"``: a heading this close to a lab axis is taken as that axis.
    min_travel_m
        Less travel than this gives no heading (treadmill, standing).
    source
        Named in the error.

    Returns
    -------
    Progression

    Raises
    ------
    InvalidInput
        An unknown ``mode``, or no frame shows the pelvis.
    """
    if mode not in PROGRESSION_MODES:
        raise InvalidInput(f"expected one of {', '.join(PROGRESSION_MODES)}, got {mode!r}",
                           source=source, field="progression")
    origin = np.asarray(origin_m, dtype=float)
    seen = np.flatnonzero(np.isfinite(origin).all(axis=1))
    if seen.size == 0:
        raise InvalidInput("no frame shows the whole pelvis", source=source, field="pelvis")
    path = origin[seen, :2]
    travel = path[-1] - path[0]
    travel_m = float(np.hypot(*travel))
    if travel_m < min_travel_m:
        ant = np.asarray(anterior, dtype=float)
        ant = ant[np.isfinite(ant).all(axis=1)]
        if not len(ant):
            raise InvalidInput("no frame shows the whole pelvis", source=source,
                               field="pelvis")
        x2, method = _lab_axis(np.mean(ant, axis=0)[:2]), "facing"
    elif mode == "lab":
        x2, method = _lab_axis(travel), "lab_axis"
    else:
        centred = path - path.mean(axis=0)
        _, vectors = np.linalg.eigh(centred.T @ centred)
        x2 = vectors[:, -1] * (1.0 if vectors[:, -1] @ travel >= 0 else -1.0)
        axis = _lab_axis(x2)
        off_deg = np.degrees(np.arccos(np.clip(x2 @ axis, -1.0, 1.0)))
        x2, method = (axis, "lab_axis") if off_deg <= lab_axis_tolerance_deg else \
            (x2, "heading")
    x = np.array([x2[0], x2[1], 0.0]) / np.hypot(*x2)
    z = np.array([0.0, 0.0, 1.0])
    heading = float(np.degrees(np.arctan2(x[1], x[0])))
    return Progression(np.stack([x, np.cross(z, x), z], axis=-1), heading, method, travel_m)
