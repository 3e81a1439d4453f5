"""One simulated walking trial: subject × pattern × style → :class:`~gaitscope.data.Trial`."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from gaitscope.data import Angles, Events, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.gait.reference import normative_mean
from gaitscope.sim.anthropometry import Body, make_body
from gaitscope.sim.patterns import FOOT_OFF, PATTERNS, Style, joint_curves
from gaitscope.sim.walking import skeleton_positions

__all__ = ["simulate_walk", "static_trial", "walk", "stride_phases", "phase_events"]


def stride_phases(n_frames: int, rate_hz: float, stride_hz: float, *, stride_cv: float = 0.0,
                  start_phase: float = 0.0, rng: np.random.Generator | None = None
                  ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Gait phase and stride index of each side at each frame.

    Each stride lasts ``1 / stride_hz`` scaled by ``1 + N(0, stride_cv)``; the left
    side runs half a cycle after the right.

    Returns
    -------
    phase, cycle
        ``{"l": (frames,), "r": (frames,)}``: phase in [0, 1) and integer stride index.
    """
    t = np.arange(n_frames) / rate_hz
    n_strides = int(np.ceil(t[-1] * stride_hz * 1.5)) + 4 if n_frames else 4
    dur = np.full(n_strides, 1.0 / stride_hz)
    if rng is not None and stride_cv:
        dur *= np.clip(1.0 + rng.normal(0.0, stride_cv, n_strides), 0.8, 1.2)
    bounds = np.concatenate([[0.0], np.cumsum(dur)]) - start_phase * dur[0]
    k = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, n_strides - 1)
    total = k + (t - bounds[k]) / dur[k]  # continuous right-side cycle count
    phase, cycle = {}, {}
    for side, offset in (("r", 0.0), ("l", 0.5)):
        x = total + offset
        phase[side] = x % 1.0
        cycle[side] = np.floor(x).astype(int)
    return phase, cycle


def phase_events(phase: dict[str, np.ndarray], cycle: dict[str, np.ndarray], rate_hz: float,
                 t0_s: float = 0.0, *, foot_off: float = FOOT_OFF) -> Events:
    """Heel strikes (phase 0) and toe offs (phase ``foot_off``) of the model, per side.

    These are the events by the twin's own definition — the normative curves start at
    initial contact and the supporting foot is chosen by phase — with crossing times
    interpolated between frames.  Recordings that start or end mid-stance give no
    event there.
    """
    times, sides, kinds = [], [], []
    for s in "lr":
        x = cycle[s] + phase[s]  # continuous cycle coordinate, increasing
        for kind, at in (("heel_strike", 0.0), ("toe_off", foot_off)):
            k = np.arange(np.ceil(x[0] - at), np.floor(x[-1] - at) + 1) + at
            k = k[k > x[0]]
            times += (t0_s + np.interp(k, x, np.arange(len(x))) / rate_hz).tolist()
            sides += [s.upper()] * len(k)
            kinds += [kind] * len(k)
    return Events(times, sides, kinds)


def _truth_angles(curves: dict[str, np.ndarray], rate_hz: float) -> Angles:
    names, cols = [], []
    for s in "lr":
        for comp in ("hip_flexion", "hip_adduction", "hip_rotation", "knee_flexion",
                     "knee_adduction", "knee_rotation", "ankle_dorsiflexion",
                     "foot_progression"):
            names.append(f"{comp}_{s}")
            cols.append(curves[f"{comp}_{s}"])
        names.append(f"ankle_inversion_{s}")
        cols.append(curves[f"foot_inversion_{s}"])
    for comp in ("pelvis_tilt", "pelvis_obliquity", "pelvis_rotation"):
        sign = 1.0 if comp == "pelvis_tilt" else -1.0  # PiG: right = (X, −Y, −Z) of left
        names += [f"{comp}_l", f"{comp}_r"]
        cols += [curves[comp], sign * curves[comp]]
    return Angles(np.column_stack(cols), tuple(names), rate_hz)


def simulate_walk(body: Body | None = None, pattern: str = "normal", style: Style | None = None,
                  *, duration_s: float = 6.0, rate_hz: float = 100.0, heading_rad: float = 0.0,
                  start_xy: tuple[float, float] = (0.0, 0.0), start_phase: float = 0.0,
                  rng: np.random.Generator | None = None, label: str | None = None) -> Trial:
    """Simulate one walking trial with its ground truth.

    Parameters
    ----------
    body
        The subject (default: :func:`make_body` with Winter's mean proportions).
    pattern
        One of :data:`gaitscope.sim.patterns.PATTERNS`.
    style
        The subject's walking style (default: the mean normal style, no variability).
    duration_s, rate_hz
        Length and sampling rate.
    heading_rad, start_xy
        Walking direction in the floor plane and start position of the pelvis.
    start_phase
        Right-side gait phase at t = 0.
    rng
        Stride-to-stride variability (none if ``None``).
    label
        Trial label (default: the pattern).

    Returns
    -------
    Trial
        ``motion`` (joint centres, PiG lower-body markers, upper body and face points;
        lab frame, metres), ``angles`` (the true joint angles, PiG conventions),
        ``events`` (heel strikes at 0 % and toe offs at 60 % of each side's cycle, when
        the model's foot starts and stops carrying the body), ``subject``, ``label``
        and ``meta`` (pattern, style, true speed, cadence, step width, support foot).
    """
    if pattern not in PATTERNS:
        raise InvalidInput(f"unknown gait pattern {pattern!r}; known: {', '.join(PATTERNS)}",
                           source="sim.simulate_walk", field="pattern")
    body = body if body is not None else make_body()
    style = style if style is not None else Style()
    n = int(round(duration_s * rate_hz)) + 1
    leg = body.subject.parameters["leg_length_r_m"]
    cadence = style.cadence_steps_min(leg)
    phase, cycle = stride_phases(n, rate_hz, cadence / 120.0, stride_cv=style.stride_cv,
                                 start_phase=start_phase, rng=rng)
    curves = joint_curves(pattern, style, phase, cycle, rng)
    points, support, curves = skeleton_positions(body, curves, phase, cycle,
                                                 heading_rad=heading_rad, start_xy=start_xy,
                                                 rate_hz=rate_hz)
    names = tuple(points)
    motion = Motion(np.stack([points[k] for k in names], axis=1), names, rate_hz, frame="lab")
    events = phase_events(phase, cycle, rate_hz)
    pelvis = points["mid_hip"]
    dist = np.linalg.norm(pelvis[-1, :2] - pelvis[0, :2])
    meta = {
        "pattern": pattern, "style": asdict(style),
        "speed_m_s": float(dist / (motion.duration_s or 1.0)),
        "cadence_steps_min": cadence, "heading_rad": heading_rad,
        "support_point": support, "generator": "gaitscope.sim.simulate_walk",
    }
    return Trial(motion, events=events, angles=_truth_angles(curves, rate_hz),
                 subject=body.subject, label=label or pattern, meta=meta)


def walk(*, height_m: float = 1.75, mass_kg: float = 70.0, duration_s: float = 4.0,
         rate_hz: float = 100.0, pattern: str = "normal", subject_id: str = "demo01") -> Trial:
    """The mean subject walking straight along +x with the mean style, no variability.

    A convenience for demos and tests: :func:`simulate_walk` with
    :func:`~gaitscope.sim.anthropometry.make_body` (Winter's exact proportions).
    """
    body = make_body(height_m, mass_kg, subject_id=subject_id)
    return simulate_walk(body, pattern, duration_s=duration_s, rate_hz=rate_hz)


def static_trial(body: Body | None = None, *, duration_s: float = 1.0, rate_hz: float = 100.0,
                 style: Style | None = None) -> Trial:
    """The subject standing still in the neutral pose — a Plug-in-Gait static trial.

    Pelvis at its mean tilt with the thighs vertical, knees straight, ankles neutral
    (feet flat on the floor), feet turned out by the mean mid-stance foot progression
    of the walking curves; no variability.

    Returns
    -------
    Trial
        ``motion`` with the same points as :func:`simulate_walk`, label ``"static"``.
    """
    body = body if body is not None else make_body()
    style = style if style is not None else Style()
    n = int(round(duration_s * rate_hz)) + 1
    mid = np.linspace(0.1, 0.5, 41)
    tilt = float(np.mean(normative_mean("pelvis_tilt", mid, style.speed_nd)))
    fp = float(np.mean(normative_mean("foot_progression", mid, style.speed_nd)))
    zero = np.zeros(n)
    curves = {"pelvis_tilt": zero + tilt, "pelvis_obliquity": zero, "pelvis_rotation": zero}
    for s in "lr":
        curves.update({f"hip_flexion_{s}": zero + tilt, f"hip_adduction_{s}": zero,
                       f"hip_rotation_{s}": zero, f"knee_flexion_{s}": zero,
                       f"knee_adduction_{s}": zero, f"knee_rotation_{s}": zero,
                       f"ankle_dorsiflexion_{s}": zero, f"foot_progression_{s}": zero + fp,
                       f"foot_inversion_{s}": zero})
    phase = {s: np.full(n, 0.3) for s in "lr"}  # both feet in mid stance
    cycle = {s: np.zeros(n, dtype=int) for s in "lr"}
    points, _, curves = skeleton_positions(body, curves, phase, cycle, rate_hz=rate_hz)
    names = tuple(points)
    motion = Motion(np.stack([points[k] for k in names], axis=1), names, rate_hz, frame="lab")
    return Trial(motion, angles=_truth_angles(curves, rate_hz), subject=body.subject,
                 label="static", meta={"generator": "gaitscope.sim.static_trial"})
