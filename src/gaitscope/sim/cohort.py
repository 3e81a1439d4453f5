"""Seed 001's recognition cohort: subjects × gait patterns × repeats, walking diagonally.

Seed 001 §IV.A: 16 subjects each walk the six patterns, several repeats each, diagonally
across a 2 m × 3 m area while the robot films them.  Each synthetic subject keeps one
walking style (:func:`~gaitscope.sim.patterns.random_style`) over all patterns, with a
severity drawn per pattern; each repeat varies speed slightly, starts at a random
phase and has its own stride-to-stride variability.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np

from gaitscope.data import Trial
from gaitscope.errors import InvalidInput
from gaitscope.sim.anthropometry import Body, random_body
from gaitscope.sim.patterns import PATTERNS, random_style
from gaitscope.sim.subject_walk import simulate_walk

__all__ = ["CohortTrial", "cohort", "AREA_M"]

AREA_M = (3.0, 2.0)
"""The walking area of seed 001 (3 m × 2 m); subjects walk along its diagonal."""


@dataclass(frozen=True)
class CohortTrial:
    """One trial of the cohort with its design coordinates, and the subject's body
    (for its static trial, :func:`~gaitscope.sim.subject_walk.static_trial`)."""

    subject: int
    pattern: str
    repeat: int
    trial: Trial
    body: Body | None = None


def cohort(n_subjects: int = 16, patterns: Sequence[str] = PATTERNS, repeats: int = 8, *,
           seed: int = 0, rate_hz: float = 30.0, margin_m: float = 0.6) -> Iterator[CohortTrial]:
    """Generate the cohort lazily, one trial at a time.

    Parameters
    ----------
    n_subjects, patterns, repeats
        Design of seed 001 (16 × 6 × 8 by default).
    seed
        Everything is drawn from ``numpy.random.default_rng(seed)``: the same seed gives
        the same cohort.
    rate_hz
        Sampling rate (seed 001's camera: 30 fps).
    margin_m
        The walk starts and ends this far beyond the corners of the area, so the
        subject crosses it at steady state.

    Yields
    ------
    CohortTrial
        In order subject → pattern → repeat; ``trial.label`` is the pattern and
        ``trial.meta`` holds ``subject_index`` and ``repeat``.
    """
    unknown = [p for p in patterns if p not in PATTERNS]
    if unknown or n_subjects < 1 or repeats < 1:
        raise InvalidInput(f"need n_subjects ≥ 1, repeats ≥ 1 and patterns from {PATTERNS}",
                           source="sim.cohort", field="patterns" if unknown else "n_subjects")
    rng = np.random.default_rng(seed)
    heading = float(np.arctan2(AREA_M[1], AREA_M[0]))
    diagonal = float(np.hypot(*AREA_M)) + 2 * margin_m
    start = -margin_m * np.array([np.cos(heading), np.sin(heading)])
    for s in range(n_subjects):
        body = random_body(rng, subject_id=f"S{s + 1:02d}")
        base = random_style(rng, "normal")
        for pattern in patterns:
            drawn = random_style(rng, pattern)
            style = replace(base, severity=drawn.severity, affected_side=drawn.affected_side)
            for r in range(repeats):
                rep = replace(style, speed_nd=float(style.speed_nd * rng.normal(1.0, 0.03)))
                duration = diagonal / (rep.speed_nd * np.sqrt(9.81 * 0.9)) + 0.3
                trial = simulate_walk(body, pattern, rep, duration_s=duration, rate_hz=rate_hz,
                                      heading_rad=heading, start_xy=tuple(start),
                                      start_phase=float(rng.uniform()), rng=rng)
                trial = trial.replace(meta={**trial.meta, "subject_index": s, "repeat": r})
                yield CohortTrial(s, pattern, r, trial, body)
