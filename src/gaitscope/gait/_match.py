"""Scoring detected events against reference events."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data.events import Events
from gaitscope.gait._signals import (
    SIDES_LR,
)


@dataclass(frozen=True)
class EventMatch:
    """Detected events matched one-to-one to reference events of the same side and kind.

    Attributes
    ----------
    errors_s
        ``kind`` → ``(matched,)`` signed errors detected − reference, seconds.
    missed
        ``kind`` → number of reference events with no detection within tolerance.
    false
        ``kind`` → number of detections matched to no reference event.
    """

    errors_s: dict[str, np.ndarray]
    missed: dict[str, int]
    false: dict[str, int]

    def median_abs_ms(self, kind: str) -> float:
        """Median absolute error of ``kind``, milliseconds (NaN if nothing matched)."""
        e = self.errors_s[kind]
        return float(np.median(np.abs(e)) * 1e3) if len(e) else float("nan")


def match_events(detected: Events, reference: Events, *, start_s: float, end_s: float,
                 margin_s: float = 0.2, tolerance_s: float = 0.15) -> EventMatch:
    """Match detected to reference events inside ``[start_s + margin_s, end_s - margin_s]``.

    Each reference event in the window takes the nearest unused detection of its side
    and kind within ``tolerance_s`` (the detection may lie just outside the window); a
    detection in the window that is left over counts as false unless it lies within
    ``tolerance_s`` of a reference event outside the window.

    Parameters
    ----------
    detected, reference
        The events to compare (``heel_strike`` and ``toe_off`` are used).
    start_s, end_s
        The trial's time span, seconds.
    margin_s
        Events this close to either end are ignored (filters need samples around them).
    tolerance_s
        Largest error counted as a match.
    """
    lo, hi = start_s + margin_s, end_s - margin_s
    errors, missed, false = {}, {}, {}
    for kind in ("heel_strike", "toe_off"):
        errs, n_miss, n_false = [], 0, 0
        for s in SIDES_LR:
            ref = reference.times(side=s, kind=kind)
            det = list(detected.times(side=s, kind=kind))
            used = np.zeros(len(det), bool)
            for r in ref[(ref >= lo) & (ref <= hi)]:
                d = np.array([abs(x - r) if not used[j] else np.inf for j, x in enumerate(det)])
                j = int(np.argmin(d)) if len(d) else -1
                if j >= 0 and d[j] <= tolerance_s:
                    used[j] = True
                    errs.append(det[j] - r)
                else:
                    n_miss += 1
            det_arr = np.asarray(det, float)
            outside = ref[(ref < lo) | (ref > hi)]
            near_outside = np.array([len(outside) > 0 and np.abs(outside - x).min() <= tolerance_s
                                     for x in det_arr], bool)
            n_false += int(((det_arr >= lo) & (det_arr <= hi) & ~used & ~near_outside).sum())
        errors[kind] = np.asarray(errs)
        missed[kind] = n_miss
        false[kind] = n_false
    return EventMatch(errors, missed, false)
