"""Spatiotemporal gait parameters and segment (bone) lengths.

Definitions (per side ``s``, other side ``o``; positions are the heel marker at the
event, horizontal plane, walking direction ``u`` from
:func:`gaitscope.gait.events.progression_xy`):

- stride time: between consecutive heel strikes of ``s``; stride length: the heel's
  horizontal displacement between them;
- step time: from the last heel strike of ``o`` to the heel strike of ``s``; step
  length: ``(heel_s − heel_o) · u`` at the heel strike of ``s``;
- step width: distance of heel ``s`` at its strike from the line through heel ``o``
  at the strikes before and after (or, lacking the later one, across ``u``);
- stance %: heel strike to toe off of ``s`` over the stride; swing % = 100 − stance;
  double support %: (initial: heel strike ``s`` → toe off ``o``; terminal: heel
  strike ``o`` → toe off ``s``) over the stride;
- speed = stride length / stride time; cadence = 60 / step time (steps/min).

Symmetry index (Robinson, Herzog & Nigg 1987, *J Manipulative Physiol Ther* 10:172):
``SI = 100 · (X_R − X_L) / (0.5 · (X_R + X_L))`` percent, on the side means; 0 is
perfect symmetry.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gaitscope.data.events import Events
from gaitscope.data.motion import Motion
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.gait._signals import _lowpass, foot_points, progression_xy
from gaitscope.skeleton import SEGMENTS, canonical_names

__all__ = ["SpatioTemporal", "spatiotemporal", "bone_lengths", "symmetry_index", "PARAMETERS"]

PARAMETERS = ("stride_time_s", "step_time_s", "stride_length_m", "step_length_m",
              "step_width_m", "stance_pct", "swing_pct", "double_support_pct", "speed_m_s",
              "cadence_steps_min")
"""Names of the per-side parameters, units in the names."""


def symmetry_index(right: float, left: float) -> float:
    """Robinson et al. (1987) symmetry index ``100 (R − L) / (0.5 (R + L))``, percent."""
    den = 0.5 * (right + left)
    return float(100.0 * (right - left) / den) if den != 0 else float("nan")


@dataclass(frozen=True)
class SpatioTemporal:
    """Spatiotemporal parameters of one trial.

    Attributes
    ----------
    per_side
        ``"L"``/``"R"`` → parameter name (:data:`PARAMETERS`) → ``(mean, sd)`` over the
        side's strides or steps (NaN where none).
    values
        ``"L"``/``"R"`` → parameter name → ``(n,)`` the individual values.
    speed_m_s, cadence_steps_min
        Both sides together: mean stride length / stride time, and 60 / mean step
        time.
    symmetry_index_pct
        Parameter name → Robinson symmetry index of the side means, percent.
    """

    per_side: dict[str, dict[str, tuple[float, float]]]
    values: dict[str, dict[str, np.ndarray]] = field(repr=False)
    speed_m_s: float
    cadence_steps_min: float
    symmetry_index_pct: dict[str, float]

    def as_dict(self) -> dict[str, float]:
        """Flat ``{"stance_pct_L_mean": ..., "speed_m_s": ...}`` view."""
        out = {"speed_m_s": self.speed_m_s, "cadence_steps_min": self.cadence_steps_min}
        for s, params in self.per_side.items():
            for k, (m, sd) in params.items():
                out[f"{k}_{s}_mean"], out[f"{k}_{s}_sd"] = m, sd
        out.update({f"{k}_symmetry_index_pct": v for k, v in self.symmetry_index_pct.items()})
        return out


def _at(x: np.ndarray, t0: float, rate: float, times: np.ndarray) -> np.ndarray:
    """``x (frames, k)`` linearly interpolated at ``times``, shape ``(len(times), k)``."""
    f = (np.asarray(times) - t0) * rate
    grid = np.arange(x.shape[0])
    return np.column_stack([np.interp(f, grid, x[:, k], left=np.nan, right=np.nan)
                            for k in range(x.shape[1])])


def _stats(v: np.ndarray) -> tuple[float, float]:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    if not len(v):
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0


def spatiotemporal(trial: Trial, *, events: Events | None = None,
                   cutoff_hz: float | None = 12.0, max_step_s: float = 1.5) -> SpatioTemporal:
    """Spatiotemporal parameters of a walking trial (definitions: module notes).

    Parameters
    ----------
    trial
        A Trial whose ``motion`` has heel and toe markers and a pelvis point (see
        :func:`gaitscope.gait.events.foot_points`).
    events
        Heel strikes and toe offs of both sides (default: ``trial.events``).
    cutoff_hz
        Low-pass cut-off of the marker trajectories before sampling them.
    max_step_s
        A heel strike more than this after the other side's last one starts no step
        (a pause or a gap in the events).

    Returns
    -------
    SpatioTemporal
    """
    events = events if events is not None else trial.events
    if not isinstance(events, Events) or not len(events):
        raise InvalidInput("needs events (heel strikes and toe offs); detect them first, "
                           "e.g. ZeniEvents().detect(trial).events_", source="spatiotemporal",
                           field="events")
    m: Motion = trial.motion
    rate, t0 = m.rate_hz, m.t0_s
    pts = {k: _lowpass(v, rate, cutoff_hz) for k, v in foot_points(m).items()}
    u_all = progression_xy(pts["pelvis"], rate)
    hs = {s: events.times(side=s, kind="heel_strike") for s in "LR"}
    to = {s: events.times(side=s, kind="toe_off") for s in "LR"}
    values: dict[str, dict[str, np.ndarray]] = {}
    for s, o in (("L", "R"), ("R", "L")):
        v: dict[str, list[float]] = {k: [] for k in PARAMETERS}
        h = hs[s]
        heel_s = _at(pts[f"heel_{s}"][:, :2], t0, rate, h)
        heel_o = _at(pts[f"heel_{o}"][:, :2], t0, rate, hs[o])
        u = _at(u_all, t0, rate, h)
        for a, b, pa, pb in zip(h[:-1], h[1:], heel_s[:-1], heel_s[1:], strict=True):
            T = b - a
            length = float(np.linalg.norm(pb - pa))
            v["stride_time_s"].append(T)
            v["stride_length_m"].append(length)
            v["speed_m_s"].append(length / T)
            toe_s = to[s][(to[s] > a) & (to[s] < b)]
            toe_o = to[o][(to[o] > a) & (to[o] < b)]
            hs_o = hs[o][(hs[o] > a) & (hs[o] < b)]
            stance = (toe_s[0] - a) if len(toe_s) else np.nan
            v["stance_pct"].append(100 * stance / T)
            v["swing_pct"].append(100 - 100 * stance / T)
            ds = np.nan
            if len(toe_s) and len(toe_o) and len(hs_o):
                ds = (toe_o[0] - a) + (toe_s[0] - hs_o[0])
            v["double_support_pct"].append(100 * ds / T)
        for k, t in enumerate(h):
            before = np.flatnonzero(hs[o] < t)
            if not len(before) or t - hs[o][before[-1]] > max_step_s:
                continue
            j = before[-1]
            v["step_time_s"].append(t - hs[o][j])
            v["cadence_steps_min"].append(60.0 / (t - hs[o][j]))
            d = heel_s[k] - heel_o[j]
            v["step_length_m"].append(float(d @ u[k]))
            if j + 1 < len(hs[o]) and hs[o][j + 1] - t < max_step_s:
                line = heel_o[j + 1] - heel_o[j]
                n = np.linalg.norm(line)
                w = abs(line[0] * d[1] - line[1] * d[0]) / n if n > 1e-9 else np.nan
            else:
                w = abs(u[k][0] * d[1] - u[k][1] * d[0])
            v["step_width_m"].append(float(w))
        values[s] = {k: np.asarray(x, float) for k, x in v.items()}
    per_side = {s: {k: _stats(x) for k, x in values[s].items()} for s in "LR"}
    strides = np.concatenate([values[s]["stride_length_m"] for s in "LR"])
    times = np.concatenate([values[s]["stride_time_s"] for s in "LR"])
    steps = np.concatenate([values[s]["step_time_s"] for s in "LR"])
    speed = float(np.nanmean(strides) / np.nanmean(times)) if len(times) else float("nan")
    cadence = float(60.0 / np.nanmean(steps)) if len(steps) else float("nan")
    si = {k: symmetry_index(per_side["R"][k][0], per_side["L"][k][0]) for k in PARAMETERS}
    return SpatioTemporal(per_side, values, speed, cadence, si)


def bone_lengths(motion: Motion, segments: dict[str, tuple[str, str]] = SEGMENTS
                 ) -> dict[str, tuple[float, float]]:
    """Length of each segment over the trial.

    Parameters
    ----------
    motion
        Joint or marker trajectories ``(frames, points, 3)``, metres; canonical or PiG
        names.
    segments
        Segment name → (proximal, distal) point names (default:
        :data:`gaitscope.skeleton.SEGMENTS`).  Segments whose points are absent are
        left out.

    Returns
    -------
    dict
        Segment name → ``(mean, sd)`` of the point-to-point distance in metres over
        the frames where both points are present (NaN if none; sd with ddof = 0).
    """
    if not isinstance(motion, Motion):
        raise InvalidInput(f"expected a Motion, got {type(motion).__name__}",
                           source="bone_lengths", field="motion")
    names = canonical_names(motion.names)
    index = {n: i for i, n in enumerate(names)}
    out = {}
    for seg, (a, b) in segments.items():
        if a not in index or b not in index:
            continue
        d = np.linalg.norm(motion.positions[:, index[a]] - motion.positions[:, index[b]], axis=1)
        d = d[np.isfinite(d)]
        out[seg] = (float(d.mean()), float(d.std())) if len(d) else (float("nan"),
                                                                     float("nan"))
    return out
