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

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy import ndimage, signal

from gaitscope.data.events import Events
from gaitscope.data.motion import Motion
from gaitscope.data.pressure import Pressure
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.skeleton import canonical_names

__all__ = ["ZeniEvents", "OConnorEvents", "ContactEvents", "EventMatch", "foot_points",
           "match_events", "progression_xy"]

SIDES_LR = ("L", "R")


# --- shared helpers -------------------------------------------------------------------
def _motion_of(data: Trial | Motion, owner: str) -> Motion:
    motion = data.motion if isinstance(data, Trial) else data
    if not isinstance(motion, Motion):
        raise InvalidInput(f"expected a Trial or Motion, got {type(data).__name__}",
                           source=owner, field="data")
    return motion.rename(dict(zip(motion.names, canonical_names(motion.names), strict=True)))


def _fill(x: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN runs along axis 0 (ends held), shape kept."""
    x = np.array(x, dtype=float)
    flat = x.reshape(x.shape[0], -1)
    t = np.arange(x.shape[0])
    for j in range(flat.shape[1]):
        ok = np.isfinite(flat[:, j])
        if ok.sum() >= 2 and not ok.all():
            flat[:, j] = np.interp(t, t[ok], flat[ok, j])
    return flat.reshape(x.shape)


def _lowpass(x: np.ndarray, rate_hz: float, cutoff_hz: float | None) -> np.ndarray:
    """Zero-lag Butterworth low-pass along axis 0 (NaN gaps bridged first).

    2nd order run forwards and backwards (4th order overall); ``cutoff_hz=None``, a
    cut-off at or above Nyquist, or fewer than 16 frames leave ``x`` unfiltered.
    """
    x = _fill(x)
    if cutoff_hz is None or cutoff_hz >= 0.5 * rate_hz or x.shape[0] < 16:
        return x
    sos = signal.butter(2, cutoff_hz / (0.5 * rate_hz), output="sos")
    return signal.sosfiltfilt(sos, x, axis=0)


def foot_points(data: Trial | Motion) -> dict[str, np.ndarray]:
    """Heel, toe and pelvis reference trajectories.

    Parameters
    ----------
    data
        A Trial or Motion with ``heel_l/r`` and ``toe_l/r`` (PiG ``LHEE``/``LTOE``...)
        and a pelvis point: ``sacrum`` (``SACR``), else the mean of ``psis_l/r``,
        else ``mid_hip``, else the mean of ``asis_l/r``.

    Returns
    -------
    dict
        ``heel_L, toe_L, heel_R, toe_R, pelvis`` → ``(frames, 3)`` metres (NaN kept).
    """
    m = _motion_of(data, "gait.events")
    out: dict[str, np.ndarray] = {}
    for s in SIDES_LR:
        for part in ("heel", "toe"):
            name = f"{part}_{s.lower()}"
            if name not in m:
                raise InvalidInput(f"needs marker {name!r} (PiG {s}{part[:3].upper()}); "
                                   f"have {', '.join(m.names[:12])}...", source="gait.events",
                                   field="names")
            out[f"{part}_{s}"] = m[name]
    for names in (("sacrum",), ("psis_l", "psis_r"), ("mid_hip",), ("asis_l", "asis_r")):
        if all(n in m for n in names):
            out["pelvis"] = np.mean([m[n] for n in names], axis=0)
            break
    else:
        raise InvalidInput("needs a pelvis point: sacrum/SACR, psis_l+psis_r, mid_hip or "
                           "asis_l+asis_r", source="gait.events", field="names")
    return out


def progression_xy(pelvis_m: np.ndarray, rate_hz: float, *, window_s: float = 1.0
                   ) -> np.ndarray:
    """Walking direction in the floor plane, frame by frame.

    The pelvis' horizontal velocity averaged over a centred ``window_s`` (about one
    stride, so the pelvis' side-to-side sway cancels); frames where the pelvis barely
    moves take the whole trial's mean direction.

    Parameters
    ----------
    pelvis_m
        Shape ``(frames, 3)``, metres.
    rate_hz
        Sampling rate.
    window_s
        Averaging window, seconds.

    Returns
    -------
    numpy.ndarray
        Shape ``(frames, 2)``: unit vectors (x, y).
    """
    p = _fill(np.asarray(pelvis_m, float)[:, :2])
    if not np.isfinite(p).all():
        raise InvalidInput("the pelvis point is missing in (almost) every frame",
                           source="gait.events", field="pelvis")
    v = np.gradient(p, axis=0) * rate_hz
    w = max(1, int(round(window_s * rate_hz)))
    kernel = np.ones(w) / w
    vs = np.column_stack([np.convolve(np.pad(v[:, k], (w // 2, w - 1 - w // 2), mode="edge"),
                                      kernel, mode="valid") for k in range(2)])
    total = p[-1] - p[0]
    norm_total = np.linalg.norm(total)
    mean_dir = total / norm_total if norm_total > 1e-9 else np.array([1.0, 0.0])
    speed = np.linalg.norm(vs, axis=1)
    u = np.where(speed[:, None] > 0.1, vs / np.maximum(speed, 1e-12)[:, None], mean_dir)
    return u


def _peaks(x: np.ndarray, *, distance: int, prominence: float) -> np.ndarray:
    """Interior local maxima of ``x`` with sub-frame (parabolic) positions, in frames."""
    idx, _ = signal.find_peaks(x, distance=max(1, distance), prominence=prominence)
    idx = idx[(idx > 0) & (idx < len(x) - 1)]
    a, b, c = x[idx - 1], x[idx], x[idx + 1]
    den = a - 2 * b + c
    delta = np.where(np.abs(den) > 1e-15, 0.5 * (a - c) / np.where(den == 0, 1, den), 0.0)
    return idx + np.clip(delta, -0.5, 0.5)


def _events(times: dict[tuple[str, str], np.ndarray]) -> Events:
    t, side, kind = [], [], []
    for (s, k), ts in times.items():
        t += list(ts)
        side += [s] * len(ts)
        kind += [k] * len(ts)
    return Events(np.asarray(t, float), np.asarray(side, dtype=object),
                  np.asarray(kind, dtype=object))


# --- Zeni 2008 ------------------------------------------------------------------------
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
@dataclass(frozen=True)
class _Contact:
    start_s: float
    end_s: float
    side: str


class ContactEvents:
    """Heel strike and toe off as the start and end of foot contact.

    Parameters
    ----------
    threshold_n
        A foot is in contact while its vertical force exceeds this, newtons.  For a
        pressure walkway a sensel is loaded above ``threshold_kpa``.
    threshold_kpa
        Sensel threshold for pressure data, kPa.
    min_contact_s
        Contacts shorter than this are ignored (noise).
    skip_partial
        Ignore footprints that touch the edge of the sensing area (only part of the
        foot is on it, so its contact times are not the foot's).

    Attributes
    ----------
    events_ : Events
        Heel strikes (contact onsets) and toe offs (contact ends).  Contacts that are
        already loaded in the first frame or still loaded in the last give only the
        event that is observed.
    contacts_ : list
        One record per contact with ``start_s``, ``end_s`` (NaN where unobserved) and
        ``side``.  A pressure contact starts midway between its last unloaded and
        first loaded frame and ends midway between its last loaded and first
        unloaded frame; a force contact is timed at the interpolated threshold
        crossing.
    """

    def __init__(self, *, threshold_n: float = 20.0, threshold_kpa: float = 1.0,
                 min_contact_s: float = 0.1, skip_partial: bool = True) -> None:
        self.skip_partial = skip_partial
        self.threshold_n = threshold_n
        self.threshold_kpa = threshold_kpa
        self.min_contact_s = min_contact_s

    def detect(self, data: Trial | Pressure | Mapping[str, np.ndarray], *,
               rate_hz: float | None = None, t0_s: float = 0.0) -> ContactEvents:
        """Detect contacts; returns ``self``.

        Parameters
        ----------
        data
            A :class:`Pressure` (footprints: connected loaded regions in
            frames × rows × cols; side from the lower heel of ``trial.motion`` at the
            onset when a Trial is given, else from the footprint's side of the walk
            line, taking +col as the walker's left when walking towards +row); a Trial
            with ``pressure``; or a mapping ``{"L": force_n, "R": force_n}`` of
            per-foot vertical forces, each ``(samples,)`` newtons.
        rate_hz, t0_s
            Sampling rate and first-sample time; required (rate) for forces.
        """
        if isinstance(data, Mapping):
            if rate_hz is None:
                raise InvalidInput("per-foot forces need rate_hz", source="ContactEvents",
                                   field="rate_hz")
            contacts = []
            for s, f in data.items():
                if s not in SIDES_LR:
                    raise InvalidInput(f"sides must be 'L'/'R', got {s!r}",
                                       source="ContactEvents", field="data")
                contacts += self._from_force(np.asarray(f, float), s, rate_hz, t0_s)
        else:
            trial = data if isinstance(data, Trial) else None
            pressure = data.pressure if isinstance(data, Trial) else data
            if not isinstance(pressure, Pressure):
                raise InvalidInput("expected a Pressure, a Trial with pressure, or per-foot "
                                   f"forces; got {type(data).__name__}",
                                   source="ContactEvents", field="data")
            contacts = self._from_pressure(pressure, trial)
        times: dict[tuple[str, str], list[float]] = {(s, k): [] for s in SIDES_LR
                                                     for k in ("heel_strike", "toe_off")}
        for c in contacts:
            if np.isfinite(c.start_s):
                times[(c.side, "heel_strike")].append(c.start_s)
            if np.isfinite(c.end_s):
                times[(c.side, "toe_off")].append(c.end_s)
        self.contacts_ = contacts
        self.events_ = _events({k: np.asarray(v) for k, v in times.items()})
        return self

    def _from_force(self, f: np.ndarray, side: str, rate: float, t0: float) -> list[_Contact]:
        on = np.nan_to_num(f, nan=0.0) > self.threshold_n
        edges = np.diff(on.astype(int))
        starts, ends = list(np.flatnonzero(edges == 1) + 1), list(np.flatnonzero(edges == -1) + 1)
        if on[0]:
            starts.insert(0, 0)
        if on[-1]:
            ends.append(len(on))
        out = []
        for a, b in zip(starts, ends, strict=True):
            if (b - a) / rate < self.min_contact_s:
                continue
            # sub-sample crossing by linear interpolation of the force
            ta = np.nan if a == 0 else a - 1 + _cross(f[a - 1], f[a], self.threshold_n)
            tb = np.nan if b == len(on) else b - 1 + _cross(f[b - 1], f[b], self.threshold_n)
            out.append(_Contact(t0 + ta / rate, t0 + tb / rate, side))
        return out

    def _from_pressure(self, p: Pressure, trial: Trial | None) -> list[_Contact]:
        loaded = np.nan_to_num(p.kpa, nan=0.0) > self.threshold_kpa
        labels, n = ndimage.label(loaded, structure=np.ones((3, 3, 3), bool))
        if n == 0:
            return []
        objs = ndimage.find_objects(labels)
        heading = 1.0
        prints = []
        for k, sl in enumerate(objs, start=1):
            a, b = sl[0].start, sl[0].stop
            if (b - a) / p.rate_hz < self.min_contact_s:
                continue
            if self.skip_partial and (sl[1].start == 0 or sl[1].stop == p.shape[0]
                                      or sl[2].start == 0 or sl[2].stop == p.shape[1]):
                continue
            _, rr, cc = np.nonzero(labels[sl] == k)
            prints.append((a, b, rr.mean() + sl[1].start, cc.mean() + sl[2].start))
        if len(prints) >= 2:
            order = sorted(prints)
            heading = np.sign(order[-1][2] - order[0][2]) or 1.0
        rows_c = np.array([q[2] for q in prints])
        cols_c = np.array([q[3] for q in prints])
        if len(prints) >= 3 and np.ptp(rows_c) > 0:
            walk_line = np.polyval(np.polyfit(rows_c, cols_c, 1), rows_c)
        else:
            walk_line = np.full(len(prints), cols_c.mean() if len(prints) else 0.0)
        heel_z = None
        if trial is not None and "heel_l" in (m := _motion_of(trial, "ContactEvents")) \
                and "heel_r" in m:
            heel_z = (m, m["heel_l"][:, 2], m["heel_r"][:, 2])
        out = []
        t = p.t0_s + np.arange(p.n_frames + 1) / p.rate_hz
        for (a, b, _, col), mid_col in zip(prints, walk_line, strict=True):
            side = "L" if (col - mid_col) * heading > 0 else "R"
            if heel_z is not None:  # the foot landing is the lower heel at the onset
                m, zl, zr = heel_z
                i = int(np.clip(round((t[a] - m.t0_s) * m.rate_hz), 0, m.n_frames - 1))
                if np.isfinite(zl[i]) and np.isfinite(zr[i]):
                    side = "L" if zl[i] < zr[i] else "R"
            start = np.nan if a == 0 else t[a] - 0.5 / p.rate_hz
            end = np.nan if b == p.n_frames else t[b] - 0.5 / p.rate_hz
            out.append(_Contact(start, end, side))
        return out


def _cross(f0: float, f1: float, level: float) -> float:
    """Fraction in [0, 1] of the way from ``f0`` to ``f1`` where ``level`` is crossed."""
    d = f1 - f0
    if not np.isfinite(d) or d == 0:
        return 0.5
    return float(np.clip((level - f0) / d, 0.0, 1.0))


# --- evaluation -----------------------------------------------------------------------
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
