"""Is the static trial a static trial of this subject?

A Plug-in-Gait-style model measures the feet's offsets and the subject's frames on the
static calibration trial; given a walk, or another subject's static, it measures the
wrong things and every angle inherits them.  Before any use, :func:`check_static`
asks the trial what a static trial is:

- **standing** — the body's centre (the mean of every marker seen) travels less than
  ``max_travel_m`` horizontally, and each heel less than ``max_foot_travel_m`` (a walk
  covers metres; walking on the spot moves the heels by a stride's half, 0.3–0.8 m,
  where standing still sways them by millimetres);
- **the same subject** — the distances the walk and the static share that a body does
  not change (between the two ASIS markers, heel to toe of each foot, each a median
  over frames) agree within ``max_difference`` (15 %: two subjects differ by more, while
  a re-applied marker moves by a centimetre or so on a 25 cm pelvis or foot).

Distances a trial does not hold are not compared; a trial without markers to judge
passes.
"""

from __future__ import annotations

import warnings

import numpy as np

from gaitscope.data import Trial
from gaitscope.errors import InvalidInput
from gaitscope.skeleton import canonical_names

__all__ = ["check_static"]

_DISTANCES = {"inter-ASIS distance": ("asis_l", "asis_r"),
              "left foot (heel to toe)": ("heel_l", "toe_l"),
              "right foot (heel to toe)": ("heel_r", "toe_r")}


def _points(trial: Trial) -> dict[str, np.ndarray]:
    m = trial.motion
    return {c: np.asarray(m.positions[:, i], float)
            for i, c in enumerate(canonical_names(m.names))}


def _travel(x: np.ndarray) -> float:
    """Largest horizontal distance of ``x (frames, 3)`` from its median, metres."""
    xy = x[np.isfinite(x).all(axis=1), :2]
    if len(xy) < 2:
        return 0.0
    return float(np.linalg.norm(xy - np.median(xy, axis=0), axis=1).max())


def _distance(p: dict[str, np.ndarray], a: str, b: str) -> float:
    if a not in p or b not in p:
        return float("nan")
    d = np.linalg.norm(p[a] - p[b], axis=1)
    d = d[np.isfinite(d)]
    return float(np.median(d)) if len(d) else float("nan")


def check_static(static: Trial, walk: Trial, *, max_travel_m: float = 0.5,
                 max_foot_travel_m: float = 0.25, max_difference: float = 0.15) -> None:
    """Raise :class:`InvalidInput` naming the static trial's file when it is not a
    standing trial of the walk's subject (module notes).

    Parameters
    ----------
    static, walk
        The static calibration trial and the walk it calibrates.
    max_travel_m, max_foot_travel_m
        Largest horizontal travel of the body's centre and of each heel from its median
        position in a static trial, metres.
    max_difference
        Largest relative difference of a body distance between the two trials.
    """
    source = static.meta.get("source", "static") if static.meta else "static"
    ps = _points(static)
    every = np.stack(list(ps.values()), axis=1) if ps else np.zeros((0, 0, 3))
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a frame with no marker
        centre = np.nanmean(every, axis=1) if every.size else np.zeros((0, 3))
    travel = _travel(centre)
    if travel > max_travel_m:
        raise InvalidInput(f"is not a standing trial: the subject moves {travel:.2f} m (a "
                           "walk?); give the static calibration trial", source=source,
                           field="static")
    for side, name in (("left", "heel_l"), ("right", "heel_r")):
        if name in ps and (t := _travel(ps[name])) > max_foot_travel_m:
            raise InvalidInput(f"is not a standing trial: the {side} heel moves {t:.2f} m "
                               "(walking on the spot?); give the static calibration trial",
                               source=source, field="static")
    pw = _points(walk)
    for label, (a, b) in _DISTANCES.items():
        d_static, d_walk = _distance(ps, a, b), _distance(pw, a, b)
        if np.isfinite(d_static) and np.isfinite(d_walk) and d_walk > 0 and \
                abs(d_static - d_walk) > max_difference * d_walk:
            raise InvalidInput(f"looks like another subject's: its {label} is "
                               f"{1000 * d_static:.0f} mm, the walk's {1000 * d_walk:.0f} mm; "
                               "give this subject's static trial", source=source,
                               field="static")
