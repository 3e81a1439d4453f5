"""Contact cues that move Zeni's events to the instant the foot's own motion marks.

Zeni's extrema (heel most anterior, toe most posterior relative to the pelvis) sit
about 40 ms before initial contact and 25 ms after foot off, for a reason that holds
in every walker (the heel still swings forward, the toe already moves as fast as the
pelvis).  The cues below look for the contact itself near each extremum; each is one
trajectory crossing a level or turning, found with sub-frame (linear or parabolic)
interpolation.  Frames are indices into ``(frames,)`` signals; a cue that finds
nothing in its window is NaN.
"""

from __future__ import annotations

import numpy as np

from gaitscope.gait._signals import _peaks

HEEL_STRIKE_CUES = ("landing", "heel_arrest", "heel_stop")
"""Heel-strike cues (see :func:`heel_strike_cues`)."""

TOE_OFF_CUES = ("toe_rise",)
"""Toe-off cues (see :func:`toe_off_cues`)."""


def _crossing(x: np.ndarray, level: np.ndarray | float, lo: int, hi: int, *, rising: bool,
              first: bool) -> float:
    """First (or last) crossing of ``level`` by ``x`` within frames ``[lo, hi]``, NaN if none."""
    lo, hi = max(0, lo), min(len(x) - 1, hi)
    if hi <= lo:
        return float("nan")
    seg = x[lo:hi + 1] - (level if np.ndim(level) == 0 else level[lo:hi + 1])
    a, b = seg[:-1], seg[1:]
    hit = (a <= 0) & (b > 0) if rising else (a >= 0) & (b < 0)
    k = np.flatnonzero(hit & np.isfinite(a) & np.isfinite(b))
    if not len(k):
        return float("nan")
    j = k[0] if first else k[-1]
    return float(lo + j + seg[j] / (seg[j] - seg[j + 1]))


def _first_trough(x: np.ndarray, lo: int, hi: int) -> float:
    """First interior local minimum of ``x`` within frames ``[lo, hi]``, NaN if none."""
    lo, hi = max(0, lo), min(len(x) - 1, hi)
    loc = _peaks(-x[lo:hi + 1], distance=1, prominence=0.0) if hi - lo >= 2 else []
    return float(lo + loc[0]) if len(loc) else float("nan")


def heel_strike_cues(zeni_frames: np.ndarray, *, heel_z_m_s: np.ndarray,
                     centre_z_m_s: np.ndarray, heel_ground_m_s: np.ndarray,
                     walking_m_s: np.ndarray, window: int, heel_speed_fraction: float
                     ) -> dict[str, np.ndarray]:
    """Three cues of initial contact after each of Zeni's heel strikes.

    - ``landing``: the first trough of the foot centre's vertical velocity within
      ``window`` frames (O'Connor et al. 2007: the foot's descent is arrested at
      contact);
    - ``heel_arrest``: the heel's vertical velocity rising through zero within
      ``2 × window`` (the heel's lowest point: it stops descending when it lands, then
      rises a little as the foot rolls over it);
    - ``heel_stop``: the heel's forward speed over the floor falling through
      ``heel_speed_fraction`` × the walking speed within ``2 × window`` (the heel stops
      moving forward once it carries weight; Ghoussayni et al. 2004, *Gait Posture*
      20:266, threshold the heel's speed the same way).

    Each cue is biased by where the markers sit (a heel marker high on a shoe reaches
    its lowest point after contact; a soft heel pad keeps it moving), in different
    directions, so their median is steadier than any one (against the force plates of
    the Vicon walks in ``bench/events_vs_vicon.py``: SD 7 ms, where each cue alone
    has 10–15).  In a flat-foot or forefoot landing the heel cues come late or not at
    all and the median leans on the foot centre.  On the twin, whose heel point lies
    on the sole and so never rises after contact, ``heel_arrest`` comes about 35 ms
    late and the median 5–10 ms late (100 and 60 Hz).

    Parameters
    ----------
    zeni_frames
        Shape ``(events,)``: Zeni's heel strikes, fractional frames.
    heel_z_m_s, centre_z_m_s
        Shape ``(frames,)``: vertical velocity of the heel and of the foot centre
        (mean of heel and toe), m/s.
    heel_ground_m_s
        Shape ``(frames,)``: the heel's forward velocity over the floor, m/s.
    walking_m_s
        Shape ``(frames,)``: walking speed, m/s.
    window
        Search window, frames.
    heel_speed_fraction
        Level of ``heel_stop``, fraction of the walking speed.

    Returns
    -------
    dict
        Cue name → ``(events,)`` fractional frames (NaN: not found).
    """
    out: dict[str, list[float]] = {k: [] for k in HEEL_STRIKE_CUES}
    for f in np.asarray(zeni_frames, float):
        i = int(np.floor(f))
        out["landing"].append(_first_trough(centre_z_m_s, i, i + window))
        out["heel_arrest"].append(_crossing(heel_z_m_s, 0.0, i, i + 2 * window, rising=True,
                                            first=True))
        out["heel_stop"].append(_crossing(heel_ground_m_s, heel_speed_fraction * walking_m_s,
                                          i, i + 2 * window, rising=False, first=True))
    return {k: np.asarray(v, float) for k, v in out.items()}


def toe_off_cues(zeni_frames: np.ndarray, *, toe_ground_m_s: np.ndarray,
                 walking_m_s: np.ndarray, window: int, toe_speed_fraction: float
                 ) -> dict[str, np.ndarray]:
    """The cue of foot off before each of Zeni's toe offs.

    ``toe_rise``: the last instant within ``2 × window`` frames before (and one after)
    Zeni's toe off at which the toe's forward speed over the floor rises through
    ``toe_speed_fraction`` × the walking speed (the toe leaving the floor accelerates
    from rest).

    Parameters
    ----------
    zeni_frames
        Shape ``(events,)``: Zeni's toe offs, fractional frames.
    toe_ground_m_s
        Shape ``(frames,)``: the toe's forward velocity over the floor, m/s.
    walking_m_s
        Shape ``(frames,)``: walking speed, m/s.
    window
        Search window, frames.
    toe_speed_fraction
        Level of ``toe_rise``, fraction of the walking speed.

    Returns
    -------
    dict
        ``{"toe_rise": (events,)}`` fractional frames (NaN: not found).
    """
    level = toe_speed_fraction * walking_m_s
    rise = [_crossing(toe_ground_m_s, level, int(np.ceil(f)) - 2 * window, int(np.ceil(f)) + 1,
                      rising=True, first=False) for f in np.asarray(zeni_frames, float)]
    return {"toe_rise": np.asarray(rise, float)}


def combine(zeni_frames: np.ndarray, cues: dict[str, np.ndarray], use: tuple[str, ...]
            ) -> np.ndarray:
    """Median of the cues in ``use`` that were found, per event; Zeni's frame if none.

    Returns
    -------
    numpy.ndarray
        Shape ``(events,)``, fractional frames.
    """
    zeni = np.asarray(zeni_frames, float)
    if not use or not len(zeni):
        return zeni
    stack = np.stack([cues[k] for k in use], axis=1)
    found = np.isfinite(stack).any(axis=1)
    med = np.full(len(zeni), np.nan)
    if found.any():
        med[found] = np.nanmedian(stack[found], axis=1)
    return np.where(found, med, zeni)
