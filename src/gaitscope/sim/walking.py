"""Forward kinematics of a walking subject in 3D, with feet that do not slide.

The chain (lab frame x forward, y left, z up; each segment frame x forward, y left,
z up along the segment when the joint is neutral):

- pelvis: ``R_p = H · Rz(−rotation) · Rx(obliquity) · Ry(tilt)`` (``H`` the walking
  heading; PiG signs: anterior tilt, left side up, left side forward positive), hip
  joint centres at ``±hip_width / 2`` along its y axis;
- thigh: ``R_p · Ry(−flexion) · Rx(σ adduction) · Rz(σ internal rotation)``, with
  ``σ = +1`` right, ``−1`` left (medial is +y for the right leg);
- shank: ``R_thigh · Ry(knee flexion) · Rx(σ adduction) · Rz(σ rotation)``;
- foot: ``R_shank · Rz(σ ψ) · Ry(−dorsiflexion) · R_subtalar(σ inversion)``, where ψ
  (rotation of the foot about the shank, i.e. tibial torsion plus ankle rotation) is
  one constant per side, solved so the foot progression angle meets its target curve
  on average over mid stance, and the subtalar
  axis points 42° up and 23° medial of the foot's long axis (Inman VT, *The Joints of
  the Ankle*, 1976);
- trunk counter-rotates half of the pelvis rotation; arms swing with the opposite
  leg (shoulder flexion 0.6 × the contralateral hip flexion about its mean).

The pelvis height puts the lowest sole point (heel or ball) of the supporting foot on
the floor, and the pelvis moves horizontally so that this point stays still: stance
feet do not slide, and speed follows from stride geometry and cadence.  A foot may
support the body during its stance phase (0–60 % of its cycle); of two stance feet
the one needing the higher pelvis supports, with a short hand-over ramp at heel
strike and toe off (:func:`_handover_m`) so the pelvis path stays continuous.
"""

from __future__ import annotations

import numpy as np

from gaitscope.sim.anthropometry import Body
from gaitscope.sim.patterns import FOOT_OFF

__all__ = ["skeleton_positions", "rotations", "SUBTALAR_AXIS", "BALL_FRACTION"]

BALL_FRACTION = 0.72
"""Heel-to-ball (metatarsal heads / second phalangeal end M) as a fraction of foot length."""

SUBTALAR_AXIS = np.array([np.cos(np.radians(42)) * np.cos(np.radians(23)),
                          np.cos(np.radians(42)) * np.sin(np.radians(23)),
                          np.sin(np.radians(42))])
"""Subtalar axis of a right foot in the foot frame (forward, medial, up components)."""


def rotations(axis: str, angle_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices about a frame axis, ``(n, 3, 3)`` for angles ``(n,)``."""
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    rows = {
        "x": ((one, zero, zero), (zero, c, -s), (zero, s, c)),
        "y": ((c, zero, s), (zero, one, zero), (-s, zero, c)),
        "z": ((c, -s, zero), (s, c, zero), (zero, zero, one)),
    }[axis]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _axis_angle(axis: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Rodrigues rotation matrices about one unit ``axis (3,)`` by ``angle_rad (n,)``."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = np.asarray(angle_rad, dtype=float)[:, None, None]
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * (k @ k)


def _apply(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R (n,3,3) @ v`` for a vector ``(3,)`` or per-frame vectors ``(n,3)``."""
    return np.einsum("nij,nj->ni", R, np.broadcast_to(v, (R.shape[0], 3)))


def _foot_progression(R_foot: np.ndarray, heading: float, sigma: float) -> np.ndarray:
    """Foot progression angle (internal positive) of foot frames ``(n,3,3)``, radians."""
    fwd = R_foot[:, :, 0]
    ang = np.arctan2(fwd[:, 1], fwd[:, 0]) - heading
    ang = (ang + np.pi) % (2 * np.pi) - np.pi
    return sigma * ang


def _leg(body: Body, side: str, R_p: np.ndarray, hip: np.ndarray, c: dict[str, np.ndarray],
         heading: float, phase: np.ndarray) -> dict[str, np.ndarray]:
    """Joint centres, markers and segment frames of one leg, relative to the pelvis."""
    sigma = 1.0 if side == "r" else -1.0
    rad = {k: np.radians(v) for k, v in c.items()}
    L = body.lengths_m
    H = body.height_m
    R_t = R_p @ rotations("y", -rad[f"hip_flexion_{side}"]) \
        @ rotations("x", sigma * rad[f"hip_adduction_{side}"]) \
        @ rotations("z", sigma * rad[f"hip_rotation_{side}"])
    knee = hip + _apply(R_t, np.array([0.0, 0.0, -L[f"thigh_{side}"]]))
    R_s = R_t @ rotations("y", rad[f"knee_flexion_{side}"]) \
        @ rotations("x", sigma * rad[f"knee_adduction_{side}"]) \
        @ rotations("z", sigma * rad[f"knee_rotation_{side}"])
    ankle = knee + _apply(R_s, np.array([0.0, 0.0, -L[f"shank_{side}"]]))
    dorsi = rotations("y", -rad[f"ankle_dorsiflexion_{side}"])
    target = rad[f"foot_progression_{side}"]
    # ψ (tibial torsion + ankle rotation) is anatomically fixed: one value per side,
    # chosen so the foot progression meets its target on average over mid stance,
    # where the shank is near vertical and the progression angle is defined clinically
    mid = (phase >= 0.1) & (phase <= 0.5)
    mid = mid if mid.any() else np.ones_like(mid)
    psi = 0.0
    for _ in range(3):
        R_f = R_s @ rotations("z", np.full(len(target), sigma * psi)) @ dorsi
        psi += float(np.mean((target - _foot_progression(R_f, heading, sigma))[mid]))
    psi = np.full(len(target), psi)
    axis = SUBTALAR_AXIS * np.array([1.0, sigma, 1.0])
    R_f = R_s @ rotations("z", sigma * psi) @ dorsi \
        @ _axis_angle(axis, sigma * rad[f"foot_inversion_{side}"])
    lf, ha, wf = L[f"foot_{side}"], L[f"ankle_height_{side}"], L[f"foot_width_{side}"]
    heel = ankle + _apply(R_f, np.array([-0.22 * lf, 0.0, -ha]))
    toe = ankle + _apply(R_f, np.array([(BALL_FRACTION - 0.22) * lf, 0.0, -ha]))
    small_toe = ankle + _apply(R_f, np.array([(BALL_FRACTION - 0.27) * lf, -sigma * 0.45 * wf,
                                              -ha]))
    lat = -sigma  # lateral is −y for the right leg
    params = body.subject.parameters
    return {
        f"hip_{side}": hip, f"knee_{side}": knee, f"ankle_{side}": ankle,
        f"heel_{side}": heel, f"toe_{side}": toe, f"small_toe_{side}": small_toe,
        f"thigh_wand_{side}": hip + _apply(R_t, np.array([0.0, lat * 0.085 * H / 1.75,
                                                          -0.6 * L[f"thigh_{side}"]])),
        f"knee_lat_{side}": knee + _apply(R_t, np.array(
            [0.0, lat * params[f"knee_width_{side}_m"] / 2, 0.0])),
        f"tibia_wand_{side}": knee + _apply(R_s, np.array([0.0, lat * 0.07 * H / 1.75,
                                                           -0.55 * L[f"shank_{side}"]])),
        f"ankle_lat_{side}": ankle + _apply(R_s, np.array(
            [0.0, lat * params[f"ankle_width_{side}_m"] / 2, 0.0])),
    }


def _upper_body(body: Body, R_p: np.ndarray, c: dict[str, np.ndarray], heading: float
                ) -> dict[str, np.ndarray]:
    """Trunk, head and arms relative to the pelvis centre."""
    H = body.height_m
    L = body.lengths_m
    n = R_p.shape[0]
    Hz = rotations("z", np.full(n, heading))
    tilt = np.radians(c["pelvis_tilt"])
    R_tr = Hz @ rotations("z", 0.5 * np.radians(c["pelvis_rotation"])) \
        @ rotations("x", -0.3 * np.radians(c["pelvis_obliquity"])) \
        @ rotations("y", np.radians(4.0) + 0.3 * (tilt - tilt.mean()))
    mid_sh = _apply(R_tr, np.array([0.0, 0.0, L["trunk"]]))
    out = {"mid_shoulder": mid_sh}
    neck = mid_sh + _apply(R_tr, np.array([0.0, 0.0, 0.02 * H]))
    head = neck + _apply(R_tr, np.array([0.005 * H, 0.0, 0.075 * H]))
    out.update(neck=neck, head=head,
               nose=head + _apply(R_tr, np.array([0.058 * H, 0.0, -0.012 * H])),
               eye_l=head + _apply(R_tr, np.array([0.048 * H, 0.018 * H, 0.008 * H])),
               eye_r=head + _apply(R_tr, np.array([0.048 * H, -0.018 * H, 0.008 * H])),
               ear_l=head + _apply(R_tr, np.array([0.0, 0.043 * H, 0.0])),
               ear_r=head + _apply(R_tr, np.array([0.0, -0.043 * H, 0.0])))
    for s, sigma, other in (("r", 1.0, "l"), ("l", -1.0, "r")):
        shoulder = mid_sh + _apply(R_tr, np.array([0.0, -sigma * L["shoulder_width"] / 2, 0.0]))
        hip_other = c[f"hip_flexion_{other}"]
        swing = 0.6 * (hip_other - hip_other.mean())
        elbow_flex = np.radians(20.0 + 0.5 * np.clip(swing, 0.0, None))
        R_ua = R_tr @ rotations("y", -np.radians(swing)) @ rotations("x", -sigma * np.radians(7.0))
        elbow = shoulder + _apply(R_ua, np.array([0.0, 0.0, -L[f"upper_arm_{s}"]]))
        R_fa = R_ua @ rotations("y", -elbow_flex)
        wrist = elbow + _apply(R_fa, np.array([0.0, 0.0, -L[f"forearm_{s}"]]))
        out.update({f"shoulder_{s}": shoulder, f"elbow_{s}": elbow, f"wrist_{s}": wrist})
    return out


HANDOVER = 0.04
"""Fraction of the cycle over which a foot takes (after heel strike) and gives up
(before toe off) its share of carrying the body."""


def _handover_m(phase: np.ndarray, depth_m: float = 0.03) -> np.ndarray:
    """How far below the floor-touching height a foot's claim on the pelvis is, metres.

    0 in mid stance, ramping to ``depth_m`` at heel strike and toe off, and infinite in
    swing: the pelvis height is the largest claim, so it changes continuously when the
    supporting foot changes.
    """
    into = np.clip(phase / HANDOVER, 0.0, 1.0)
    out = np.clip((FOOT_OFF - phase) / HANDOVER, 0.0, 1.0)
    ramp = depth_m * (1.0 - np.minimum(into, out))
    return np.where(phase < FOOT_OFF, ramp, np.inf)


MIN_CLEARANCE_M = 0.005
"""Lowest sole point of a swinging foot above the floor in mid swing.  Healthy adults
keep 1–2 cm under the shoe's toe (Winter DA, *Phys Ther* 72:45, 1992); the twin's sole
landmarks sit under the bare foot, so 5 mm is asked of them (assumed)."""

MAX_EXTRA_KNEE_DEG = 12.0
"""The most knee flexion the clearance control may add in one swing."""


def _clearance_m(phase: np.ndarray) -> np.ndarray:
    """Required height of the swinging foot's lowest point: a plateau of
    :data:`MIN_CLEARANCE_M` through mid swing, ramping from 0 after toe off and back
    to 0 at heel strike; ``-inf`` (no constraint) in stance."""
    u = (phase - FOOT_OFF) / (1.0 - FOOT_OFF)
    w = np.clip(np.minimum(u / 0.2, (1.0 - u) / 0.2), 0.0, 1.0)
    return np.where(phase >= FOOT_OFF, MIN_CLEARANCE_M * np.sin(np.pi / 2 * w) ** 2, -np.inf)


def _swing_bump(phase: np.ndarray) -> np.ndarray:
    """sin² bump over swing: the shape of the extra knee flexion that lifts a foot."""
    u = np.clip((phase - FOOT_OFF) / (1.0 - FOOT_OFF), 0.0, 1.0)
    return np.where(phase >= FOOT_OFF, np.sin(np.pi * u) ** 2, 0.0)


def _pelvis_height(rel: dict[str, np.ndarray], phase: dict[str, np.ndarray]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    contacts = np.stack([rel["heel_l"], rel["toe_l"], rel["heel_r"], rel["toe_r"]], axis=1)
    # pelvis height each foot needs to touch the floor, less a ramp that lets a foot
    # take over (and hand over) the body's weight smoothly at heel strike and toe off
    need = -contacts[..., 2]                                           # (n, 4)
    ramp = np.stack([_handover_m(phase[s]) for s in "llrr"], axis=1)
    support = np.argmax(need - ramp, axis=1)
    z = (need - ramp)[np.arange(len(support)), support]
    return z, support, contacts


def _relative_points(body: Body, curves: dict[str, np.ndarray], phase: dict[str, np.ndarray],
                     heading_rad: float) -> dict[str, np.ndarray]:
    """Every point relative to the pelvis centre (lab orientation), ``(frames, 3)`` each."""
    n = len(phase["r"])
    R_p = rotations("z", np.full(n, heading_rad)) \
        @ rotations("z", -np.radians(curves["pelvis_rotation"])) \
        @ rotations("x", np.radians(curves["pelvis_obliquity"])) \
        @ rotations("y", np.radians(curves["pelvis_tilt"]))
    w = body.lengths_m["hip_width"]
    H = body.height_m
    ia = body.subject.parameters["inter_asis_m"]
    rel: dict[str, np.ndarray] = {"mid_hip": np.zeros((n, 3))}
    for s, y in (("l", w / 2), ("r", -w / 2)):
        hip = _apply(R_p, np.array([0.0, y, 0.0]))
        rel.update(_leg(body, s, R_p, hip, curves, heading_rad, phase[s]))
        sy = 1.0 if s == "l" else -1.0
        rel[f"asis_{s}"] = _apply(R_p, np.array([0.055 * H / 1.75, sy * ia / 2, 0.075 * H / 1.75]))
        rel[f"psis_{s}"] = _apply(R_p, np.array([-0.105 * H / 1.75, sy * 0.045 * H / 1.75,
                                                 0.095 * H / 1.75]))
    rel["sacrum"] = (rel["psis_l"] + rel["psis_r"]) / 2
    rel.update(_upper_body(body, R_p, curves, heading_rad))
    return rel


def _lowest(rel: dict[str, np.ndarray], side: str) -> np.ndarray:
    return np.minimum(rel[f"heel_{side}"][:, 2], rel[f"toe_{side}"][:, 2])


def skeleton_positions(body: Body, curves: dict[str, np.ndarray], phase: dict[str, np.ndarray],
                       cycle: dict[str, np.ndarray] | None = None, *, heading_rad: float = 0.0,
                       start_xy: tuple[float, float] = (0.0, 0.0)
                       ) -> tuple[dict[str, np.ndarray], np.ndarray, dict[str, np.ndarray]]:
    """Every joint centre and marker of a walk, in the lab frame.

    A swinging foot that would pass lower than the clearance profile
    (:func:`_clearance_m`) gets extra knee flexion, a sin² bump over that stride's
    swing scaled to just clear it — the way walkers keep their toes off the floor.

    Parameters
    ----------
    body
        The subject.
    curves
        Joint angles in degrees from :func:`gaitscope.sim.patterns.joint_curves`,
        each ``(frames,)``.
    phase, cycle
        Gait phase and stride index per side (``"l"``, ``"r"``), ``(frames,)``; the
        phase decides which feet may support the body.
    heading_rad
        Walking direction in the floor plane (0 = along +x).
    start_xy
        Where the pelvis starts on the floor.

    Returns
    -------
    points, support, curves
        ``{name: (frames, 3)}`` in metres; the index (0–3: heel_l, toe_l, heel_r, toe_r)
        of the contact point carrying the body at each frame; and the joint angles
        actually used (knee flexion includes the clearance correction).
    """
    curves = dict(curves)
    original = {s: curves[f"knee_flexion_{s}"] for s in "lr"}
    if cycle is None:
        cycle = {s: np.zeros(len(phase[s]), dtype=int) for s in "lr"}
    rel = _relative_points(body, curves, phase, heading_rad)
    for _ in range(3):
        z, support, contacts = _pelvis_height(rel, phase)
        changed = False
        for s in "lr":
            deficit = _clearance_m(phase[s]) - (z + _lowest(rel, s))
            if not (deficit > 1e-4).any():
                continue
            probe = dict(curves)
            probe[f"knee_flexion_{s}"] = curves[f"knee_flexion_{s}"] + 1.0
            lifted = _relative_points(body, probe, phase, heading_rad)
            per_deg = _lowest(lifted, s) - _lowest(rel, s)  # height gained per degree
            bump = _swing_bump(phase[s])
            ok = (deficit > 1e-4) & (per_deg > 1e-5) & (bump > 0.5)
            need = np.zeros_like(bump)
            need[ok] = deficit[ok] / per_deg[ok] / bump[ok]
            extra = np.zeros_like(bump)
            for k in np.unique(cycle[s][ok]):
                this = cycle[s] == k
                extra[this] = float(need[this].max()) * 1.1
            total = curves[f"knee_flexion_{s}"] + extra * bump - original[s]
            curves[f"knee_flexion_{s}"] = original[s] + np.minimum(total,
                                                                   MAX_EXTRA_KNEE_DEG * bump)
            changed = True
        if not changed:
            break
        rel = _relative_points(body, curves, phase, heading_rad)
    z, support, contacts = _pelvis_height(rel, phase)
    idx = np.arange(len(z))
    step = contacts[idx[1:], support[:-1], :2] - contacts[idx[:-1], support[:-1], :2]
    xy = np.asarray(start_xy, float) - np.concatenate([np.zeros((1, 2)),
                                                       np.cumsum(step, axis=0)])
    pelvis = np.column_stack([xy, z])
    return {k: v + pelvis for k, v in rel.items()}, support, curves
