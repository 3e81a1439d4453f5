"""What else a subject does in front of the sensors: stand and balance, walk on a belt.

Real recordings are not all overground walks: a subject balancing on the spot between
trials, a treadmill session.  Their truth is what the gait check must say — no gait;
walking on a treadmill at the belt's speed — so the twin renders them too.

- :func:`balance_trial` — the subject standing, swaying and shifting the weight, lifting
  each foot in turn a few centimetres and putting it back (a balance test): no step.
- :func:`on_treadmill` — a walk seen from the lab while the belt carries the subject
  back: every point minus the walk's mean progression, so the pelvis stays near one spot
  while the feet cycle.  The events and angles are the walk's; the truth speed is the
  belt's.
"""

from __future__ import annotations

import numpy as np

from gaitscope.data import Events, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.sim.anthropometry import Body, make_body
from gaitscope.sim.subject_walk import static_trial

__all__ = ["ACTIVITIES", "balance_trial", "on_treadmill"]

ACTIVITIES = ("walk", "balance", "treadmill")
"""What the subject does: walk overground, stand and balance, walk on a treadmill."""


def _smooth_noise(rng: np.random.Generator, n: int, rate_hz: float, cutoff_hz: float,
                  amplitude: float, dims: int) -> np.ndarray:
    """Band-limited random motion ``(n, dims)`` of RMS ``amplitude`` (a Gaussian
    random walk low-passed by a moving average of ``1 / cutoff_hz``)."""
    w = max(1, int(round(rate_hz / cutoff_hz)))
    x = rng.normal(size=(n + 2 * w, dims))
    kernel = np.ones(w) / w
    for _ in range(3):
        x = np.apply_along_axis(lambda c: np.convolve(c, kernel, mode="same"), 0, x)
    x = x[w:w + n]
    x -= x.mean(axis=0)
    return x * amplitude / max(float(x.std()), 1e-12)


def balance_trial(body: Body | None = None, *, duration_s: float = 8.0,
                  rate_hz: float = 100.0, sway_m: float = 0.02, lift_m: float = 0.06,
                  rng: np.random.Generator | None = None) -> Trial:
    """The subject standing and balancing: no gait.

    The static pose (:func:`~gaitscope.sim.subject_walk.static_trial`) sways as a whole
    (band-limited below 0.5 Hz, RMS ``sway_m`` horizontally, turning by a few degrees);
    every ~2 s one foot, in turn, is lifted by ``lift_m`` (heel higher than the toe,
    shifted ±3 cm along the foot) for about a second and put back where it stood —
    the weight shifts of a balance test.  Nothing walks: the truth holds no events.

    Returns
    -------
    Trial
        ``motion`` with the points of :func:`~gaitscope.sim.subject_walk.simulate_walk`,
        no events, label ``"balance"``, ``meta["speed_m_s"] = 0``.
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    body = body if body is not None else make_body()
    base = static_trial(body, duration_s=duration_s, rate_hz=rate_hz).motion
    pos = np.array(base.positions)
    n = base.n_frames
    t = np.arange(n) / rate_hz
    names = base.names
    # whole-body sway: a translation and a small turn about the feet's midpoint
    centre = pos[0, [names.index(f"ankle_{s}") for s in "lr"]].mean(axis=0)
    shift = _smooth_noise(rng, n, rate_hz, 0.5, sway_m, 2)
    yaw = np.radians(_smooth_noise(rng, n, rate_hz, 0.3, 3.0, 1)[:, 0])
    c, s_ = np.cos(yaw), np.sin(yaw)
    rel = pos[..., :2] - centre[:2]
    pos[..., 0] = centre[0] + c[:, None] * rel[..., 0] - s_[:, None] * rel[..., 1] \
        + shift[:, :1]
    pos[..., 1] = centre[1] + s_[:, None] * rel[..., 0] + c[:, None] * rel[..., 1] \
        + shift[:, 1:]
    # foot lifts: a raised-cosine bump on the foot points, half of it at the knee
    period = 2.0
    for k, start in enumerate(np.arange(1.0, duration_s - 1.2, period)):
        side = "lr"[k % 2]
        length = rng.uniform(0.7, 1.1)
        u = np.clip((t - start) / length, 0.0, 1.0)
        bump = 0.5 * (1 - np.cos(2 * np.pi * u)) * ((t >= start) & (t <= start + length))
        along = rng.uniform(-0.03, 0.03)
        for i, name in enumerate(names):
            if not name.endswith(f"_{side}"):
                continue
            part = name[:-2]
            if part in ("heel", "toe", "small_toe", "ankle", "ankle_lat", "ankle_med"):
                gain, tilt = 1.0, (0.3 if part == "heel" else 0.0)
            elif part in ("knee", "knee_lat", "knee_med", "tibia_wand"):
                gain, tilt = 0.5, 0.0
            else:
                continue
            pos[:, i, 2] += lift_m * (gain + tilt) * bump
            pos[:, i, 0] += along * gain * bump
    motion = Motion(pos, names, rate_hz, frame="lab")
    return Trial(motion, events=Events.empty(), subject=body.subject, label="balance",
                 meta={"speed_m_s": 0.0, "generator": "gaitscope.sim.balance_trial"})


def on_treadmill(trial: Trial, *, belt_speed_m_s: float | None = None) -> Trial:
    """``trial`` as a treadmill walk: every point moved back at the belt's speed.

    Parameters
    ----------
    trial
        An overground walk of :func:`~gaitscope.sim.subject_walk.simulate_walk`.
    belt_speed_m_s
        The belt's speed; default the walk's own mean speed (``meta["speed_m_s"]``), so
        the pelvis stays near where it started.

    Returns
    -------
    Trial
        The same events, angles and subject; ``meta["belt_speed_m_s"]`` and
        ``meta["speed_m_s"]`` the belt's speed, label ``"<label>_treadmill"``.
    """
    speed = float(belt_speed_m_s if belt_speed_m_s is not None else trial.meta["speed_m_s"])
    if not 0 < speed < 5:
        raise InvalidInput(f"expected a belt speed in m/s (0–5), got {speed!r}",
                           source="sim.on_treadmill", field="belt_speed_m_s")
    heading = float(trial.meta.get("heading_rad", 0.0))
    u = np.array([np.cos(heading), np.sin(heading), 0.0])
    m = trial.motion
    t = m.times_s - m.t0_s
    pos = m.positions - (speed * t)[:, None, None] * u
    meta = {**trial.meta, "speed_m_s": speed, "belt_speed_m_s": speed,
            "generator": "gaitscope.sim.on_treadmill"}
    return trial.replace(motion=Motion(pos, m.names, m.rate_hz, t0_s=m.t0_s, frame=m.frame),
                         label=f"{trial.label}_treadmill", meta=meta)
