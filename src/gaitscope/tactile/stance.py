"""Each foot's stance, seen by the camera and by the walkway (beyond seed 000).

Seed 000 ties the camera's clock to the walkway's through the moments of widest feet
(:mod:`gaitscope.tactile.temporal`).  On the twin those come 31–46 ms after the
walkway's moments of equal load (the feet are widest at heel strike, the loads equal in
mid double support), and the feet distance knows no sides, so in a periodic gait with
few moments the clock may also be a whole step off.  A second event both sensors see
directly removes both: each foot's stance.

- **Walkway:** every step's contact and lift-off, to sub-frame precision
  (:attr:`~gaitscope.tactile.footprints.Footprint.onset_s` / ``offset_s``).
- **Camera** (:func:`stance_intervals`): the intervals in which a foot stands still in
  the image — its heel or its toe slower than ``speed_fraction`` of that foot's fastest
  toe speed (from heel strike to toe off), with sub-frame threshold crossings.

:func:`refine_offset` matches each walkway step with the camera stance of the same side
whose midpoint is nearest (within ``window_s`` of the coarse clock, lasting within
``max_stance_error_s`` as long as the walkway's stance — noisy tracks break or stretch
stillness — each camera stance used once), and takes the median of the midpoint
differences: the minimiser of the same L1 matching function over these moments.
Midpoints, because both sensors' thresholds shift start and end by similar amounts in
opposite directions (the walkway's load rises through its threshold after heel strike
and falls before toe off; the camera's speed falls through its threshold before heel
strike and rises after toe off), which cancels.

Whole steps.  The coarse clock is kept when at least half the walkway steps agree with
it.  Otherwise the offsets one and two steps either side (the step period from the
walkway's own steps) are scored the same way; one is taken only if at least two stances
agree with it, more than with the coarse clock and more than with the opposite shift.
No agreeing stance: the coarse clock stays.

Measured on the twin (``bench/walkway_twin.py`` Part 5: seeds 0–5, 2.33 / 1.85 m,
camera right and left, 30 / 60 fps, joints hidden by the body): median 0.6–1.8 ms,
worst 4.7 ms, against +31…+46 ms (and one step off) for the paper's moments alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.filters import lowpass, true_runs
from gaitscope.tactile._signal import bridge_gaps, camera_xy

__all__ = ["refine_offset", "stance_intervals"]

_SOURCE = "tactile.stance"


def stance_intervals(keypoints: Keypoints2D, *, camera: int = 0, toe: str = "toe",
                     heel: str = "heel", speed_fraction: float = 0.05,
                     cutoff_hz: float | None = None, min_duration_s: float = 0.25
                     ) -> list[tuple[str, float, float]]:
    """The intervals in which each foot stands still in the image (module notes).

    Parameters
    ----------
    keypoints
        2D keypoints with ``{toe}_l/_r`` and ``{heel}_l/_r``.
    camera
        Which camera.
    speed_fraction
        A foot is still while its heel or its toe moves slower than this fraction of
        its fastest toe speed (the 98th percentile, robust to detection spikes).
    cutoff_hz
        Optional zero-phase low-pass of the pixel tracks first (noisy detections),
        ``0 < cutoff_hz < rate / 2``.
    min_duration_s
        Shorter still intervals are ignored (a walking stance lasts ≥ 0.4 s; noisy
        tracks break stillness into fragments).

    Returns
    -------
    list of (side, start, end)
        ``"L"``/``"R"`` and sub-frame times in seconds from frame 0, in order of side
        then time; intervals touching the ends of the recording are left out.  Empty
        for fewer than 3 frames.
    """
    xy = camera_xy(keypoints, camera, _SOURCE)
    rate = keypoints.rate_hz
    if cutoff_hz is not None and not 0 < cutoff_hz < rate / 2:
        raise InvalidInput(f"need 0 < cutoff_hz < rate_hz / 2 = {rate / 2:g}, got "
                           f"{cutoff_hz!r}", source=_SOURCE, field="cutoff_hz")
    if not 0 < speed_fraction < 1:
        raise InvalidInput(f"expected 0 < speed_fraction < 1, got {speed_fraction!r}",
                           source=_SOURCE, field="speed_fraction")
    out: list[tuple[str, float, float]] = []
    if len(xy) < 3:
        return out
    for side in "lr":
        speed = []
        for name in (f"{heel}_{side}", f"{toe}_{side}"):
            p = np.stack([bridge_gaps(xy[:, keypoints.index(name), a], 5) for a in (0, 1)],
                         -1)
            if cutoff_hz is not None:
                p = lowpass(p, rate, cutoff_hz)
            speed.append(np.linalg.norm(np.gradient(p, axis=0), axis=1) * rate)
        if not np.isfinite(speed[1]).any():
            continue
        v = np.fmin(*speed)
        threshold = speed_fraction * np.nanpercentile(speed[1], 98)
        still = v < threshold
        for a, b in zip(*true_runs(still), strict=True):
            if a == 0 or b == len(v) or (b - a) / rate < min_duration_s:
                continue
            if not np.isfinite(v[[a - 1, a, b - 1, b]]).all():
                continue
            ta = a - 1 + (v[a - 1] - threshold) / (v[a - 1] - v[a])
            tb = b - 1 + (threshold - v[b - 1]) / (v[b] - v[b - 1])
            out.append((side.upper(), ta / rate, tb / rate))
    return out


def refine_offset(coarse_s: float, keypoints: Keypoints2D,
                  steps: Sequence[tuple[str, float, float]], *, speed_fraction: float = 0.05,
                  cutoff_hz: float | None = None, window_s: float = 0.15,
                  max_stance_error_s: float = 0.06,
                  bounds_s: tuple[float, float] | None = None
                  ) -> tuple[float, int, np.ndarray] | None:
    """The camera → walkway offset from the feet's stances (module notes).

    Parameters
    ----------
    coarse_s
        Walkway time of camera frame 0 from the paper's moments.
    keypoints
        The camera's 2D keypoints (heels and toes).
    steps
        Walkway stances ``(side, contact, lift-off)`` of steps wholly on the sensing
        area, seconds.
    speed_fraction, cutoff_hz
        As :func:`stance_intervals`.
    window_s
        How far a camera stance midpoint may lie from its walkway step on a candidate
        clock.
    max_stance_error_s
        How much a camera stance's duration may differ from the walkway's.
    bounds_s
        Optional ``(lo, hi)`` the offset must stay within.

    Returns
    -------
    (offset, step_shift, residuals) or None
        The refined offset, the whole steps it moved from ``coarse_s`` and the signed
        midpoint differences about it; ``None`` if no stance agreed.
    """
    steps = [(str(side), float(a), float(b)) for side, a, b in steps]
    for side, a, b in steps:
        if side not in ("L", "R") or not (np.isfinite(a) and np.isfinite(b) and b > a):
            raise InvalidInput(f"expected (side 'L'/'R', contact, later lift-off), got "
                               f"{(side, a, b)}", source=_SOURCE, field="steps")
    if not steps:
        return None
    still = stance_intervals(keypoints, speed_fraction=speed_fraction, cutoff_hz=cutoff_hz)
    mids = sorted(0.5 * (a + b) for _, a, b in steps)
    step_s = float(np.median(np.diff(mids))) if len(mids) > 1 else 0.0

    def agreeing(centre: float) -> list[float]:
        """Midpoint differences of the stances that agree with ``centre``."""
        pairs = []
        for i, (side, a, b) in enumerate(steps):
            mid, length = 0.5 * (a + b), b - a
            for j, (s, ca, cb) in enumerate(still):
                d = mid - 0.5 * (ca + cb)
                if (s == side and abs((cb - ca) - length) <= max_stance_error_s
                        and abs(d - centre) <= window_s):
                    pairs.append((abs(d - centre), i, j, d))
        used_i, used_j, out = set(), set(), []
        for _, i, j, d in sorted(pairs):                 # nearest first, each used once
            if i not in used_i and j not in used_j:
                used_i.add(i)
                used_j.add(j)
                out.append(d)
        return out

    def inside(offset: float) -> bool:
        return bounds_s is None or bounds_s[0] <= offset <= bounds_s[1]

    score = {0: agreeing(coarse_s)}
    best = 0
    if 2 * len(score[0]) < len(steps) and step_s > 2 * window_s:
        for k in (-1, 1, -2, 2):
            if inside(coarse_s + k * step_s):
                score[k] = agreeing(coarse_s + k * step_s)
        moves = [k for k in score if k != 0 and len(score[k]) >= 2
                 and len(score[k]) > len(score[0])
                 and len(score[k]) > len(score.get(-k, []))]
        if moves:
            best = max(moves, key=lambda k: (len(score[k]), -abs(k)))
    if not score[best]:
        return None
    offset = float(np.median(score[best]))
    if not inside(offset):
        return None
    return offset, best, np.asarray(score[best]) - offset
