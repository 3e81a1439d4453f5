"""Gait event detection: heel strike (foot strike) and toe off (foot off).

Three detectors, each an algorithm object (parameters in ``__init__``, ``detect``
returns ``self``, the result in ``events_``):

- :class:`ZeniEvents` — the coordinate method of Zeni, Richards & Higginson (2008),
  *Gait Posture* 27:710–714: heel and toe positions relative to the pelvis along the
  walking direction; heel strike at the heel's most anterior point, toe off at the
  toe's most posterior point.  The walking direction is estimated frame by frame from
  the pelvis' smoothed horizontal velocity, so diagonal and gently turning walks work.
  By default both events are refined by the foot's own motion (heel strike: the
  foot centre's landing trough of vertical velocity, O'Connor et al. 2007; toe off:
  the toe's forward speed rising through half the pelvis'), see :class:`ZeniEvents`.
- :class:`OConnorEvents` — the foot-velocity algorithm of O'Connor, Thorpe, O'Malley &
  Vaughan (2007), *Gait Posture* 25:469–474: foot centre = mean(heel, toe); heel
  strike at a trough of its vertical velocity, toe off at a peak, with the paper's
  height and velocity gates.
- :class:`ContactEvents` — onset and end of foot contact from a pressure walkway
  (footprints found as connected regions in space–time) or from per-foot vertical
  forces with a threshold.

Marker names: canonical (``heel_l``, ``toe_l``, ``sacrum``, ``psis_l`` ...) and
Plug-in Gait (``LHEE``, ``LTOE``, ``SACR``, ``LPSI`` ...) are both accepted.  The lab's
vertical axis is +z (metres).
"""

from __future__ import annotations

import numpy as np

from gaitscope.data.motion import Motion
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.gait._contact import ContactEvents
from gaitscope.gait._match import EventMatch, match_events
from gaitscope.gait._signals import (
    SIDES_LR,
    _events,
    _lowpass,
    _motion_of,
    _peaks,
    foot_points,
    progression_xy,
)

__all__ = ["ZeniEvents", "OConnorEvents", "ContactEvents", "EventMatch", "foot_points",
           "match_events", "progression_xy", "with_foot_stand_ins"]


class ZeniEvents:
    """Coordinate-based events of Zeni et al. (2008), optionally refined.

    Heel strike at each maximum of the heel's position relative to the pelvis along
    the walking direction, toe off at each minimum of the toe's (Zeni 2008, eqs. 1–2).
    Both extrema come late or early for a reason: the heel is most anterior while the
    leg still swings forward (before contact), and the toe is most posterior when it
    already moves forward as fast as the pelvis (after it lifts).  Two refinements,
    on by default, move each event to the nearby instant the foot's own motion marks:

    - heel strike → the first trough of the foot centre's vertical velocity after the
      Zeni heel strike, within ``refine_window_s`` (the landing trough of O'Connor et
      al. 2007; the foot's descent is arrested at contact);
    - toe off → the last instant within ``refine_window_s`` × 2 before the Zeni toe
      off at which the toe's forward speed rises through ``toe_speed_fraction`` × the
      pelvis' forward speed (the toe leaving the floor accelerates from rest).

    Parameters
    ----------
    cutoff_hz
        Low-pass cut-off applied to the marker trajectories (zero-lag Butterworth).
    min_interval_s
        Least time between two events of the same side and kind.
    min_prominence_m
        Least prominence of an extremum, metres (rejects wobbles while standing).
    heading_window_s
        Window of the walking-direction estimate (:func:`progression_xy`).
    refine_heel_strike, refine_toe_off
        Apply the refinements above (both ``False``: the paper's method unchanged).
    refine_window_s
        Heel-strike search window after the Zeni heel strike, seconds (twice this
        before the Zeni toe off).
    toe_speed_fraction
        Toe-off threshold on the toe's forward speed, fraction of the pelvis'.
    hs_offset_s, to_offset_s
        Constant corrections added to the heel-strike and toe-off times (0: none).

    Attributes
    ----------
    events_ : Events
        Detected heel strikes and toe offs of both sides.
    signals_ : dict
        ``heel_L, toe_L, heel_R, toe_R`` → ``(frames,)`` metres along the walking
        direction, relative to the pelvis.
    """

    def __init__(self, *, cutoff_hz: float | None = 12.0, min_interval_s: float = 0.5,
                 min_prominence_m: float = 0.05, heading_window_s: float = 1.0,
                 refine_heel_strike: bool = True, refine_toe_off: bool = True,
                 refine_window_s: float = 0.12, toe_speed_fraction: float = 0.5,
                 hs_offset_s: float = 0.0, to_offset_s: float = 0.0) -> None:
        self.cutoff_hz = cutoff_hz
        self.min_interval_s = min_interval_s
        self.min_prominence_m = min_prominence_m
        self.heading_window_s = heading_window_s
        self.refine_heel_strike = refine_heel_strike
        self.refine_toe_off = refine_toe_off
        self.refine_window_s = refine_window_s
        self.toe_speed_fraction = toe_speed_fraction
        self.hs_offset_s = hs_offset_s
        self.to_offset_s = to_offset_s

    def detect(self, data: Trial | Motion) -> ZeniEvents:
        """Detect the events of ``data`` (a Trial or Motion); returns ``self``."""
        if not 0.0 < self.toe_speed_fraction <= 1.0:
            raise InvalidInput(f"expected a fraction in (0, 1], got {self.toe_speed_fraction!r}",
                               source="ZeniEvents", field="toe_speed_fraction")
        motion = _motion_of(data, "ZeniEvents")
        rate, t0 = motion.rate_hz, motion.t0_s
        pts = {k: _lowpass(v, rate, self.cutoff_hz) for k, v in foot_points(motion).items()}
        u = progression_xy(pts["pelvis"], rate, window_s=self.heading_window_s)
        dist = int(round(self.min_interval_s * rate))
        window = max(1, int(round(self.refine_window_s * rate)))

        def forward_speed(p: np.ndarray) -> np.ndarray:
            return np.einsum("fk,fk->f", np.gradient(p[:, :2], axis=0) * rate, u)

        v_pelvis = forward_speed(pts["pelvis"])
        times, sig = {}, {}
        for s in SIDES_LR:
            heel = np.einsum("fk,fk->f", pts[f"heel_{s}"][:, :2] - pts["pelvis"][:, :2], u)
            toe = np.einsum("fk,fk->f", pts[f"toe_{s}"][:, :2] - pts["pelvis"][:, :2], u)
            sig[f"heel_{s}"], sig[f"toe_{s}"] = heel, toe
            hs = _peaks(heel, distance=dist, prominence=self.min_prominence_m)
            to = _peaks(-toe, distance=dist, prominence=self.min_prominence_m)
            if self.refine_heel_strike:
                vz = np.gradient(0.5 * (pts[f"heel_{s}"][:, 2] + pts[f"toe_{s}"][:, 2])) * rate
                hs = _velocity_refine(hs, vz, window)
            if self.refine_toe_off:
                g = forward_speed(pts[f"toe_{s}"]) - self.toe_speed_fraction * v_pelvis
                to = _rise_refine(to, g, 2 * window)
            times[(s, "heel_strike")] = t0 + hs / rate + self.hs_offset_s
            times[(s, "toe_off")] = t0 + to / rate + self.to_offset_s
        self.signals_ = sig
        self.events_ = _events(times)
        return self


def _velocity_refine(hs_frames: np.ndarray, vz: np.ndarray, window: int) -> np.ndarray:
    """Each heel strike moved to the first vertical-velocity trough after it.

    ``vz (frames,)`` m/s; the trough marks the landing; if none lies within
    ``window`` frames the event is kept where it was.  Returns fractional frames.
    """
    out = []
    for f in hs_frames:
        i0 = int(np.floor(f))
        i1 = min(len(vz) - 1, i0 + window)
        loc = _peaks(-vz[i0:i1 + 1], distance=1, prominence=0.0)
        out.append(i0 + loc[0] if len(loc) else f)
    return np.asarray(out, float)


def _rise_refine(to_frames: np.ndarray, g: np.ndarray, window: int) -> np.ndarray:
    """Each toe off moved to the last upward zero crossing of ``g`` before it.

    ``g (frames,)``: toe forward speed minus the threshold; searched over ``window``
    frames before (and one after) the Zeni toe off; kept where it was if there is
    none.  Returns fractional frames (linear interpolation of the crossing).
    """
    out = []
    for f in to_frames:
        i = int(np.ceil(f))
        j0 = max(0, i - window)
        seg = g[j0:min(len(g), i + 2)]
        k = np.flatnonzero((seg[:-1] <= 0) & (seg[1:] > 0))
        if len(k):
            a, b = seg[k[-1]], seg[k[-1] + 1]
            out.append(j0 + k[-1] + (-a) / (b - a))
        else:
            out.append(f)
    return np.asarray(out, float)


# --- O'Connor 2007 --------------------------------------------------------------------
class OConnorEvents:
    """Foot-velocity algorithm after O'Connor et al. (2007).

    The foot centre is the mean of heel and toe (O'Connor 2007).  In late swing its
    vertical velocity has a large trough (the foot's descent), a small rebound and a
    second, smaller trough at landing; heel strike is that second trough (the first
    local minimum within ``search_s`` after the descent trough) while the foot centre
    is low (below ``height_fraction`` of its height range above the trial's
    minimum); toe off is the peak of upward velocity, above
    ``min_peak_velocity_m_s``.  The paper's ingredients (7 Hz filtering, a height
    gate, a velocity gate, one event of each kind per side and cycle) are kept; the
    gate values are ours, chosen on the twin and checked on the Vicon files
    (``bench/events_vs_vicon.py``).

    Parameters
    ----------
    cutoff_hz
        Low-pass cut-off of the marker trajectories.
    min_interval_s
        Least time between two events of the same side and kind.
    height_fraction
        Heel-strike gate on the foot centre's height, fraction of its range.
    min_peak_velocity_m_s
        Toe-off gate on the vertical velocity, m/s.
    search_s
        Heel-strike search window after the descent trough, seconds.

    Attributes
    ----------
    events_ : Events
        Detected heel strikes and toe offs of both sides.
    velocity_ : dict
        ``"L"``, ``"R"`` → foot-centre vertical velocity, ``(frames,)`` m/s.
    """

    def __init__(self, *, cutoff_hz: float | None = 7.0, min_interval_s: float = 0.5,
                 height_fraction: float = 0.35, min_peak_velocity_m_s: float = 0.1,
                 search_s: float = 0.3) -> None:
        self.search_s = search_s
        self.cutoff_hz = cutoff_hz
        self.min_interval_s = min_interval_s
        self.height_fraction = height_fraction
        self.min_peak_velocity_m_s = min_peak_velocity_m_s

    def detect(self, data: Trial | Motion) -> OConnorEvents:
        """Detect the events of ``data`` (a Trial or Motion); returns ``self``."""
        motion = _motion_of(data, "OConnorEvents")
        rate, t0 = motion.rate_hz, motion.t0_s
        pts = {k: _lowpass(v, rate, self.cutoff_hz) for k, v in foot_points(motion).items()}
        dist = int(round(self.min_interval_s * rate))
        times, vel = {}, {}
        for s in SIDES_LR:
            z = 0.5 * (pts[f"heel_{s}"][:, 2] + pts[f"toe_{s}"][:, 2])
            vz = np.gradient(z) * rate
            vel[s] = vz
            gate = np.nanmin(z) + self.height_fraction * (np.nanmax(z) - np.nanmin(z))
            descent = _peaks(-vz, distance=dist, prominence=0.05)
            search = int(round(self.search_s * rate))
            hs = []
            for d in descent:
                i0 = int(np.ceil(d)) + 1
                loc = _peaks(-vz[i0:i0 + search], distance=1, prominence=0.02)
                if len(loc) and z[int(round(i0 + loc[0]))] < gate:
                    hs.append(i0 + loc[0])
            hs = np.asarray(hs, float)
            to = _peaks(vz, distance=dist, prominence=0.05)
            to = to[vz[np.round(to).astype(int)] > self.min_peak_velocity_m_s]
            times[(s, "heel_strike")] = t0 + hs / rate
            times[(s, "toe_off")] = t0 + to / rate
        self.velocity_ = vel
        self.events_ = _events(times)
        return self


# --- contact ------------------------------------------------------------------------


def with_foot_stand_ins(motion: Motion) -> tuple[Motion, bool]:
    """``motion`` with what event detection needs from a pose model without foot points.

    Pose models without feet (COCO-17, COCO-18) get heel and toe points at the ankle,
    so that gait events can be detected from the ankles (the ankle's most anterior and
    posterior positions relative to the pelvis stand in for the heel's and the toe's,
    Zeni 2008; expect later heel strikes and earlier toe offs than from feet).  A
    missing ``mid_hip`` is the hips' midpoint.

    Returns
    -------
    motion, stand_in
        The completed motion, and whether foot stand-ins were added (the ankle angle
        is then not measured).
    """
    m = motion
    if "mid_hip" not in m and "hip_l" in m and "hip_r" in m:   # the pelvis, for events
        m = m.with_points(((m["hip_l"] + m["hip_r"]) / 2)[:, None], ["mid_hip"])
    feet = [f"{p}_{s}" for p in ("heel", "toe") for s in "lr"]
    if all(n in m for n in feet) or not all(f"ankle_{s}" in m for s in "lr"):
        return m, False
    add = [n for n in feet if n not in m]
    pos = np.stack([m[f"ankle_{n[-1]}"] for n in add], axis=1)
    return m.with_points(pos, add), True
