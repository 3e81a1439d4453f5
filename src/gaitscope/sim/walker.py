"""A sagittal-plane kinematic walker driven by normative joint-angle curves.

This is the first piece of the digital twin: one subject walking straight ahead with
mean normal kinematics, rendered as joint centres and a Plug-in-Gait lower-body
marker set, with its ground truth (angles, events, segment lengths, speed).

Model
-----
- Lab frame: x forward (walking direction), y left, z up; metres.
- Segment lengths from height with Winter's proportions (Winter DA, *Biomechanics
  and Motor Control of Human Movement*, 4th ed., 2009, Fig. 4.1): thigh 0.245 H,
  shank 0.246 H, foot 0.152 H, ankle height 0.039 H; hip-joint-centre separation
  0.10 H (assumed: Winter gives hip *breadth* 0.191 H; joint centres lie inside it).
- Joint angles over the cycle: Fourier series (8 harmonics, period = one stride) fitted
  to the mean free-speed curves of Schwartz, Rozumalski & Trost (2008), *J Biomech*
  41:1639–1650, "The effect of walking speed on the gait of typically developing
  children" (sagittal pelvis tilt, hip flexion, knee flexion, ankle dorsiflexion;
  fit error ≤ 0.6°).  0 % of the cycle is initial contact of the curves; the foot
  is taken to support the body from 0 % to 60 %.
- Forward kinematics: thigh at (hip flexion − pelvic tilt) from vertical, shank at
  (thigh − knee flexion), foot perpendicular to the shank at 0° ankle, rotated up by
  dorsiflexion.  The pelvis height keeps the lowest point (heel or toe) of the
  stance foot (or feet, in double support) on the floor; the pelvis advances so that
  this contact point does not move (a rolling, non-sliding stance), which fixes
  walking speed from stride geometry and cadence.  ``toe_*`` is the ball of the
  foot (metatarsal heads, where PiG puts its TOE marker), the forefoot's rolling point.
- Ground-truth events are where the motion really touches the floor: a heel strike
  when a foot's lowest point comes within 2 mm of the floor, a toe off when it
  leaves (so they agree with the trajectories, not only with the curves' 0 %).

The full twin (anthropometric variation, six gait patterns, every sensor) extends this.
"""

from __future__ import annotations

import numpy as np

from gaitscope.data import Angles, Events, Motion, Subject, Trial

__all__ = ["walk", "CYCLE_COEFFICIENTS", "FOOT_OFF_FRACTION", "cycle_curve"]

CYCLE_COEFFICIENTS: dict[str, tuple[float, ...]] = {
    # c0, then (cos h, sin h) for h = 1..8, degrees; phase 0 = initial contact
    "pelvis_tilt": (11.588, 0.027, 0.09, 0.413, -0.717, 0.006, 0.015, 0.154, -0.027, 0.001,
                    0.016, -0.05, 0.063, 0.002, 0.01, -0.011, 0.026),
    "hip_flexion": (18.446, 20.872, -3.19, -3.14, -1.542, -0.1, 1.62, -0.103, -0.086, -0.27,
                    0.266, -0.008, 0.095, -0.047, 0.005, 0.008, 0.032),
    "knee_flexion": (22.875, -1.905, -18.747, -13.632, 7.004, -0.696, 4.309, -0.868, 0.633,
                     -0.544, 0.735, 0.07, 0.204, -0.045, 0.028, 0.047, 0.039),
    "ankle_dorsiflexion": (0.751, -2.048, 7.089, 0.818, -7.215, -4.6, 0.858, 2.2, 0.235,
                           -0.521, -1.378, 0.263, 0.547, 0.527, -0.492, -0.078, -0.037),
}
"""Fourier coefficients of the normal sagittal curves (Schwartz et al. 2008, free speed)."""

BALL_FRACTION = 0.72
"""Heel-to-ball (metatarsal heads, the PiG TOE marker) distance as a fraction of foot length."""

FOOT_OFF_FRACTION = 0.60
"""Foot off as a fraction of the gait cycle in the normative curves (about 60 %)."""

CONTACT_THRESHOLD_M = 0.002
"""A foot is in contact while its lowest point (heel or ball) is below this height."""


def cycle_curve(name: str, phase: np.ndarray) -> np.ndarray:
    """Evaluate one normative curve at ``phase`` (fraction of the cycle), degrees."""
    c = np.asarray(CYCLE_COEFFICIENTS[name])
    h = np.arange(1, (len(c) - 1) // 2 + 1)
    ang = 2 * np.pi * np.asarray(phase, dtype=float)[..., None] * h
    return c[0] + (c[1::2] * np.cos(ang) + c[2::2] * np.sin(ang)).sum(axis=-1)


def _leg(hip: np.ndarray, phase: np.ndarray, lengths: dict[str, float]) -> dict[str, np.ndarray]:
    """Joint positions of one leg relative to the pelvis, each ``(frames, 3)``."""
    tilt = np.deg2rad(cycle_curve("pelvis_tilt", phase))
    a_thigh = np.deg2rad(cycle_curve("hip_flexion", phase)) - tilt
    a_shank = a_thigh - np.deg2rad(cycle_curve("knee_flexion", phase))
    a_foot = a_shank + np.deg2rad(cycle_curve("ankle_dorsiflexion", phase))

    def sagittal(angle: np.ndarray, along: float, down: float) -> np.ndarray:
        # `along` the foot/segment forward direction, `down` perpendicular below it
        fwd = np.stack([np.cos(angle), np.zeros_like(angle), np.sin(angle)], -1)
        dwn = np.stack([np.sin(angle), np.zeros_like(angle), -np.cos(angle)], -1)
        return along * fwd + down * dwn

    knee = hip + sagittal(a_thigh, 0.0, lengths["thigh"])
    ankle = knee + sagittal(a_shank, 0.0, lengths["shank"])
    heel = ankle + sagittal(a_foot, -0.22 * lengths["foot"], lengths["ankle_height"])
    toe = heel + sagittal(a_foot, BALL_FRACTION * lengths["foot"], 0.0)
    return {"hip": np.broadcast_to(hip, knee.shape), "knee": knee, "ankle": ankle,
            "heel": heel, "toe": toe}


def walk(*, height_m: float = 1.75, mass_kg: float = 70.0, cadence_steps_min: float = 110.0,
         duration_s: float = 4.0, rate_hz: float = 100.0, subject_id: str = "demo01") -> Trial:
    """Simulate a straight walk with mean normal sagittal kinematics.

    Parameters
    ----------
    height_m, mass_kg
        Subject height and mass; segment lengths scale with height.
    cadence_steps_min
        Steps per minute; one stride is two steps.
    duration_s, rate_hz
        Length and sampling rate of the recording.
    subject_id
        Identifier stored in the trial's :class:`~gaitscope.data.Subject`.

    Returns
    -------
    Trial
        ``motion``: joint centres (``mid_hip``, ``hip_*``, ``knee_*``, ``ankle_*``,
        ``heel_*``, ``toe_*``) and PiG lower-body markers (canonical names), shape
        ``(frames, points, 3)``; ``angles``: the generating sagittal angles; ``events``:
        heel strikes and toe offs from floor contact; ``subject`` with the true segment
        lengths; ``meta["speed_m_s"]``: the true mean walking speed.
    """
    H = float(height_m)
    lengths = {"thigh": 0.245 * H, "shank": 0.246 * H, "foot": 0.152 * H,
               "ankle_height": 0.039 * H, "hip_width": 0.10 * H}
    n = int(round(duration_s * rate_hz)) + 1
    t = np.arange(n) / rate_hz
    stride_hz = cadence_steps_min / 120.0
    phases = {"r": (t * stride_hz) % 1.0, "l": (t * stride_hz + 0.5) % 1.0}
    legs = {s: _leg(np.array([0.0, (1 if s == "l" else -1) * lengths["hip_width"] / 2, 0.0]),
                    phases[s], lengths) for s in "rl"}

    # pelvis trajectory: lowest foot point on the floor, and not sliding
    contacts = np.stack([legs[s][p] for s in "rl" for p in ("heel", "toe")], axis=1)  # (n,4,3)
    stance = np.stack([phases[s] < FOOT_OFF_FRACTION for s in "rl" for _ in range(2)], axis=1)
    lowest = np.argmin(np.where(stance, contacts[..., 2], np.inf), axis=1)
    z_pelvis = -contacts[np.arange(n), lowest, 2]
    dx = contacts[np.arange(1, n), lowest[:-1], 0] - contacts[np.arange(n - 1), lowest[:-1], 0]
    x_pelvis = np.concatenate([[0.0], -np.cumsum(dx)])
    pelvis = np.stack([x_pelvis, np.zeros(n), z_pelvis], axis=-1)

    points: dict[str, np.ndarray] = {"mid_hip": pelvis}
    for s in "rl":
        for joint, rel in legs[s].items():
            points[f"{joint}_{s}"] = pelvis + rel
    points.update(_pig_markers(points, pelvis, lengths))
    names = tuple(points)
    motion = Motion(np.stack([points[k] for k in names], axis=1), names, rate_hz, frame="lab")

    angles = Angles(
        np.column_stack([cycle_curve(curve, phases[s]) for s in "rl" for curve in
                         ("pelvis_tilt", "hip_flexion", "knee_flexion", "ankle_dorsiflexion")]),
        tuple(f"{curve}_{s}" for s in "rl" for curve in
              ("pelvis_tilt", "hip_flexion", "knee_flexion", "ankle_dorsiflexion")),
        rate_hz,
    )
    events = _contact_events(points, t)
    bones = {f"{seg}_{s}": lengths[seg] for seg in ("thigh", "shank") for s in "lr"}
    bones["pelvis_width"] = lengths["hip_width"]
    subject = Subject(subject_id, height_m=H, mass_kg=mass_kg, bone_lengths_m=bones)
    speed = (x_pelvis[-1] - x_pelvis[0]) / (t[-1] - t[0])
    return Trial(motion, events=events, angles=angles, subject=subject, label="normal",
                 meta={"speed_m_s": float(speed), "cadence_steps_min": cadence_steps_min,
                       "generator": "gaitscope.sim.walker.walk"})


def _pig_markers(points: dict[str, np.ndarray], pelvis: np.ndarray,
                 lengths: dict[str, float]) -> dict[str, np.ndarray]:
    """Plug-in-Gait lower-body markers on the skin, offset from the joint centres."""
    out: dict[str, np.ndarray] = {}
    for s, sign in (("r", -1.0), ("l", 1.0)):
        lat = np.array([0.0, sign, 0.0])
        out[f"asis_{s}"] = pelvis + np.array([0.06, sign * 0.125, 0.08])
        out[f"psis_{s}"] = pelvis + np.array([-0.10, sign * 0.045, 0.09])
        out[f"thigh_wand_{s}"] = (points[f"hip_{s}"] + points[f"knee_{s}"]) / 2 + 0.09 * lat
        out[f"knee_lat_{s}"] = points[f"knee_{s}"] + 0.05 * lat
        out[f"tibia_wand_{s}"] = (points[f"knee_{s}"] + points[f"ankle_{s}"]) / 2 + 0.08 * lat
        out[f"ankle_lat_{s}"] = points[f"ankle_{s}"] + 0.035 * lat
    return out


def _contact_events(points: dict[str, np.ndarray], t: np.ndarray,
                    threshold_m: float = CONTACT_THRESHOLD_M) -> Events:
    """Heel strikes and toe offs where the foot's lowest point crosses ``threshold_m``.

    The crossing time is interpolated linearly between frames; a recording that starts
    or ends in contact gives no event there.
    """
    times, sides, kinds = [], [], []
    for s in "rl":
        h = np.minimum(points[f"heel_{s}"][:, 2], points[f"toe_{s}"][:, 2]) - threshold_m
        below = h < 0
        for kind, edges in (("heel_strike", ~below[:-1] & below[1:]),
                            ("toe_off", below[:-1] & ~below[1:])):
            i = np.flatnonzero(edges)
            frac = h[i] / (h[i] - h[i + 1])
            times += (t[i] + frac * (t[i + 1] - t[i])).tolist()
            sides += [s.upper()] * len(i)
            kinds += [kind] * len(i)
    return Events(times, sides, kinds)
