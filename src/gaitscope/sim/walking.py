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
  (rotation of the foot about the shank: tibial torsion plus ankle and subtalar
  rotation) holds the planted foot's progression angle at its mid-stance target, and
  the subtalar
  axis points 42° up and 23° medial of the foot's long axis (Inman VT, *The Joints of
  the Ankle*, 1976);
- trunk counter-rotates half of the pelvis rotation; arms swing with the opposite
  leg (shoulder flexion 0.6 × the contralateral hip flexion about its mean).

The pelvis height, the closure of the chain in double support (both feet on the floor
and still) and the swing-clearance control are described in
:func:`skeleton_positions`.
"""

from __future__ import annotations

import numpy as np

from gaitscope.filters import true_runs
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
    # A planted foot does not turn: through stance ψ (tibial torsion + ankle and
    # subtalar rotation) holds the foot's progression angle at its mean over mid stance,
    # absorbing the pelvis, hip and knee rotations above it; in swing ψ moves smoothly
    # from one stance's value to the next.
    stance = phase < FOOT_OFF
    mid = (phase >= 0.1) & (phase <= 0.5)
    goal = float(np.mean(target[mid])) if mid.any() else float(np.mean(target))
    psi = np.zeros_like(target)
    for _ in range(3):
        R_f = R_s @ rotations("z", sigma * psi) @ dorsi
        psi = psi + (goal - _foot_progression(R_f, heading, sigma))
    if stance.any() and not stance.all():
        frames = np.arange(len(psi))
        psi = np.where(stance, psi, np.interp(frames, frames[stance], psi[stance]))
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


MIN_CLEARANCE_M = 0.008
"""Lowest sole point of a swinging foot above the floor in mid swing.  Healthy adults
keep 1–2 cm under the shoe's toe (Winter DA, *Phys Ther* 72:45, 1992); the twin's sole
landmarks sit under the bare foot, so 8 mm is asked of them (assumed)."""

MAX_CORRECTION_DEG = {"knee_flexion": 15.0}
"""The most the closure may add to a knee, degrees."""

CLEARANCE_ITERATIONS = 6



def _clearance_m(phase: np.ndarray) -> np.ndarray:
    """Required height of a swinging foot's lowest point: :data:`MIN_CLEARANCE_M`
    through mid swing, ramping from 0 after toe off and back to 0 at heel strike."""
    u = (phase - FOOT_OFF) / (1.0 - FOOT_OFF)
    w = np.clip(np.minimum(u / 0.2, (1.0 - u) / 0.2), 0.0, 1.0)
    return np.where(phase >= FOOT_OFF, MIN_CLEARANCE_M * np.sin(np.pi / 2 * w) ** 2, 0.0)


def _swing_bump(phase: np.ndarray) -> np.ndarray:
    """sin² bump over swing: the shape of the extra knee flexion that lifts a foot."""
    u = np.clip((phase - FOOT_OFF) / (1.0 - FOOT_OFF), 0.0, 1.0)
    return np.where(phase >= FOOT_OFF, np.sin(np.pi * u) ** 2, 0.0)


_KNEE_BUMPS = ((0.66, 0.08), (0.8, 0.2))
"""Where the closure may add knee flexion: (centre, half-width) in cycle fractions —
loading response, pre-swing and mid swing, the phases where walkers flex the knee
to absorb the load and to clear the foot."""


def _bump(x: np.ndarray, centre: float, half: float) -> tuple[np.ndarray, np.ndarray]:
    """cos² bumps of half-width ``half`` centred on ``k + centre`` of the continuous
    cycle coordinate ``x``; returns the bump value and which occurrence ``k`` it is."""
    k = np.round(x - centre)
    d = x - centre - k
    return np.where(np.abs(d) < half, np.cos(np.pi / 2 * d / half) ** 2, 0.0), k


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _needs(rel: dict[str, np.ndarray]) -> np.ndarray:
    """Pelvis height each foot needs to just touch the floor, ``(frames, 2)`` (l, r)."""
    return np.stack([-np.minimum(rel[f"heel_{s}"][:, 2], rel[f"toe_{s}"][:, 2]) for s in "lr"],
                    axis=1)


def _support_weights(phase: dict[str, np.ndarray]) -> np.ndarray:
    """Share of the body each foot carries, ``(frames, 2)`` (l, r), summing to 1.

    A foot carries the body alone in its single support; through double support the
    load moves smoothly (smoothstep) from the trailing to the leading foot.
    """
    ds = FOOT_OFF - 0.5  # double support lasts from heel strike to this phase
    w = []
    for s in "lr":
        ph = phase[s]
        rise = _smoothstep(ph / ds)                               # after heel strike
        fall = 1.0 - _smoothstep((ph - 0.5) / ds)                 # before toe off
        w.append(np.where(ph < 0.5, rise, np.where(ph < FOOT_OFF, fall, 0.0)))
    w = np.stack(w, axis=1)
    total = w.sum(axis=1, keepdims=True)
    return np.where(total > 0, w / np.where(total > 0, total, 1.0), 0.5)


def _relative_points(body: Body, curves: dict[str, np.ndarray], phase: dict[str, np.ndarray],
                     heading_rad: float, *, legs_only: bool = False) -> dict[str, np.ndarray]:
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
        if legs_only:
            continue
        sy = 1.0 if s == "l" else -1.0
        # ASIS and PSIS level in the pelvis frame: Plug-in Gait's pelvic tilt (the
        # ASIS–PSIS line) is then the twin's pelvic tilt
        rel[f"asis_{s}"] = _apply(R_p, np.array([0.055 * H / 1.75, sy * ia / 2, 0.085 * H / 1.75]))
        rel[f"psis_{s}"] = _apply(R_p, np.array([-0.105 * H / 1.75, sy * 0.045 * H / 1.75,
                                                 0.085 * H / 1.75]))
    if legs_only:
        return rel
    rel["sacrum"] = (rel["psis_l"] + rel["psis_r"]) / 2
    rel.update(_upper_body(body, R_p, curves, heading_rad))
    return rel


def _sensitivity(body: Body, curves: dict[str, np.ndarray], phase: dict[str, np.ndarray],
                 heading_rad: float, joint: str, base: np.ndarray) -> np.ndarray:
    """Change of each foot's floor-touching height per degree of ``joint``, ``(n, 2)``."""
    probe = dict(curves)
    for s in "lr":
        probe[f"{joint}_{s}"] = curves[f"{joint}_{s}"] + 1.0
    return _needs(_relative_points(body, probe, phase, heading_rad, legs_only=True)) - base


_CLOSURE_JOINTS = ("hip_flexion", "knee_flexion", "ankle_dorsiflexion", "hip_adduction")
_RAMP_S = 0.12  # corrections fade in before heel strike and out after toe off over this
_DAMPING_M2 = 1e-5  # (3 mm per degree)²: damping of the closure's least squares
_MAX_STEP_DEG = 3.0  # largest change of one joint angle per closure iteration


def _ramps(mask: np.ndarray, values: np.ndarray, width: int) -> np.ndarray:
    """``values`` inside ``mask``; outside, each run's edge value fading (cos²) to 0 over
    ``width`` frames — so a correction needed in double support starts in terminal swing
    and ends in early swing or mid stance, without a jump."""
    out = np.where(mask, values, 0.0)
    if width < 1 or not mask.any():
        return out
    starts, stops = true_runs(mask)                  # [start, stop) of each run
    fade = np.cos(np.pi / 2 * np.arange(1, width + 1) / (width + 1)) ** 2
    n = len(mask)
    for a, b in zip(starts, stops, strict=True):
        for i, f in enumerate(fade):                 # before the run, after the run
            if a - 1 - i >= 0 and not mask[a - 1 - i]:
                out[a - 1 - i] += values[a] * f
            if b + i < n and not mask[b + i]:
                out[b + i] += values[b - 1] * f
    return out


def _contact_state(rel: dict[str, np.ndarray], heading_rad: float,
                   leading: dict[str, np.ndarray]) -> np.ndarray:
    """Per side: floor-touching pelvis height and the forward and leftward position of
    the foot's contact point in double support — the heel of the leading foot, the
    ball of the trailing one — relative to the pelvis, ``(frames, 2 sides, 3)``."""
    fwd = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    left = np.array([-np.sin(heading_rad), np.cos(heading_rad)])
    out = []
    for s in "lr":
        heel, toe = rel[f"heel_{s}"], rel[f"toe_{s}"]
        point = np.where(leading[s][:, None], heel, toe)
        need = -np.minimum(heel[:, 2], toe[:, 2])
        out.append(np.stack([need, point[:, :2] @ fwd, point[:, :2] @ left], axis=1))
    return np.stack(out, axis=1)


def _close_double_support(body: Body, curves: dict[str, np.ndarray],
                          phase: dict[str, np.ndarray], heading_rad: float, rate_hz: float,
                          iterations: int = 3) -> None:
    """Make both feet stand on the floor, and stand still, in double support (in place).

    With both feet down the chain pelvis–leg–floor–leg–pelvis is closed, but curves
    taken joint by joint need not close it: the two feet would put the pelvis at
    heights differing by a few mm to a few cm, and would drift apart along the walk.
    Three constraints per frame — equal floor-touching heights, and a constant forward
    and sideways offset between the two contact points through each double support —
    are met by the smallest change of eight angles (hip flexion and adduction, knee
    and ankle flexion of both legs): damped least squares ``δq = −Jᵀ (J Jᵀ + λ²)⁻¹ r``,
    typically 1–2° per joint.  The change is applied through
    double support and faded in and out around it (:func:`_ramps`).
    """
    ds = (phase["l"] < FOOT_OFF) & (phase["r"] < FOOT_OFF)
    if not ds.any():
        return
    width = max(1, int(round(_RAMP_S * rate_hz)))
    names = [f"{j}_{s}" for j in _CLOSURE_JOINTS for s in "lr"]
    runs = list(zip(*true_runs(ds), strict=True))
    leading = {s: phase[s] < 0.5 for s in "lr"}
    for _ in range(iterations):
        state = _contact_state(_relative_points(body, curves, phase, heading_rad,
                                                legs_only=True), heading_rad, leading)
        gap = state[:, 0, 0] - state[:, 1, 0]            # height: need_l − need_r
        dist = state[:, 0, 1:] - state[:, 1, 1:]         # forward, leftward: l − r
        drift = np.zeros_like(dist)
        for a, b in runs:
            drift[a:b] = dist[a:b] - dist[a]
        r = np.column_stack([gap, drift])                # (n, 3) residuals, metres
        if np.abs(r[ds]).max() < 5e-4:
            break
        cols = []
        for j in _CLOSURE_JOINTS:
            probe = dict(curves)
            for s in "lr":
                probe[f"{j}_{s}"] = curves[f"{j}_{s}"] + 1.0
            d = _contact_state(_relative_points(body, probe, phase, heading_rad,
                                                legs_only=True), heading_rad, leading) - state
            cols += [d[:, 0, :], -d[:, 1, :]]            # moving the left / right joint
        J = np.stack(cols, axis=2)                       # (n, 3, joints) per degree
        # damped least squares: well-behaved where the legs are near a singular pose
        JJt = J @ J.transpose(0, 2, 1) + _DAMPING_M2 * np.eye(3)
        lam = np.linalg.solve(JJt, r[..., None])         # (n, 3, 1)
        step = np.clip(-(J.transpose(0, 2, 1) @ lam)[..., 0], -_MAX_STEP_DEG, _MAX_STEP_DEG)
        # (n, joints) degrees, ordered as ``names``
        for k, name in enumerate(names):
            curves[name] = curves[name] + _ramps(ds, step[:, k], width)


def skeleton_positions(body: Body, curves: dict[str, np.ndarray], phase: dict[str, np.ndarray],
                       cycle: dict[str, np.ndarray] | None = None, *, heading_rad: float = 0.0,
                       start_xy: tuple[float, float] = (0.0, 0.0), rate_hz: float = 100.0
                       ) -> tuple[dict[str, np.ndarray], np.ndarray, dict[str, np.ndarray]]:
    """Every joint centre and marker of a walk, in the lab frame, feet on the floor.

    First the chain is closed in double support (:func:`_close_double_support`: the
    smallest change of the sagittal angles that puts both feet on the floor).  The
    pelvis height is then the load-weighted mean of the heights at which each stance
    foot just touches the floor (:func:`_support_weights`), continuous through every
    hand-over; a swinging foot that would pass under the clearance profile gets a
    bump of extra knee flexion in mid swing.  The pelvis moves horizontally so the
    contact point of the foot carrying most of the load stays still.

    Parameters
    ----------
    body
        The subject.
    curves
        Joint angles in degrees from :func:`gaitscope.sim.patterns.joint_curves`,
        each ``(frames,)``.
    phase, cycle
        Gait phase and stride index per side (``"l"``, ``"r"``), ``(frames,)``.
    heading_rad
        Walking direction in the floor plane (0 = along +x).
    start_xy
        Where the pelvis starts on the floor.
    rate_hz
        Frame rate (sets the smoothing width of the corrections).

    Returns
    -------
    points, support, curves
        ``{name: (frames, 3)}`` in metres; the index (0–3: heel_l, toe_l, heel_r, toe_r)
        of the contact point held still at each frame; and the joint angles actually
        used (with the closure's corrections — the truth).
    """
    if cycle is None:
        cycle = {s: np.zeros(len(phase[s]), dtype=int) for s in "lr"}
    curves = dict(curves)
    original = {k: curves[k].copy() for k in curves}
    weights = _support_weights(phase)
    stance = np.stack([phase[s] < FOOT_OFF for s in "lr"], axis=1)
    clearance = np.stack([_clearance_m(phase[s]) for s in "lr"], axis=1)
    _close_double_support(body, curves, phase, heading_rad, rate_hz)
    rel = _relative_points(body, curves, phase, heading_rad)
    for _ in range(CLEARANCE_ITERATIONS):
        need = _needs(rel)
        z = (weights * need).sum(axis=1)
        lowest = z[:, None] - need                      # height of each foot's lowest point
        sink = np.maximum(np.where(stance, 0.0, clearance) - lowest, 0.0)
        if sink.max() < 5e-4:
            break
        g_knee = -_sensitivity(body, curves, phase, heading_rad, "knee_flexion", need)
        for k, s in enumerate("lr"):
            name = f"knee_flexion_{s}"
            x = cycle[s] + phase[s]  # continuous cycle coordinate
            for centre, half in _KNEE_BUMPS:
                bump, which = _bump(x, centre, half)
                ok = (sink[:, k] > 1e-4) & (g_knee[:, k] > 1e-4) & (bump > 0.3)
                if not ok.any():
                    continue
                amp = np.zeros_like(bump)
                per = np.zeros_like(bump)
                per[ok] = sink[ok, k] / g_knee[ok, k] / bump[ok]
                for j in np.unique(which[ok]):
                    this = which == j
                    amp[this] = float(per[this].max()) * 1.1
                curves[name] = curves[name] + amp * bump
            curves[name] = original[name] + np.clip(curves[name] - original[name], 0.0,
                                                    MAX_CORRECTION_DEG["knee_flexion"])
        rel = _relative_points(body, curves, phase, heading_rad)
    need = _needs(rel)
    z = (weights * need).sum(axis=1)
    contacts = np.stack([rel["heel_l"], rel["toe_l"], rel["heel_r"], rel["toe_r"]], axis=1)
    carrier = np.argmax(weights, axis=1)                # 0 = left, 1 = right
    low = np.where(contacts[:, 0::2, 2] <= contacts[:, 1::2, 2], 0, 1)  # heel or ball
    support = 2 * carrier + low[np.arange(len(z)), carrier]
    idx = np.arange(len(z))
    step = contacts[idx[1:], support[:-1], :2] - contacts[idx[:-1], support[:-1], :2]
    xy = np.asarray(start_xy, float) - np.concatenate([np.zeros((1, 2)),
                                                       np.cumsum(step, axis=0)])
    pelvis = np.column_stack([xy, z])
    # the truth is what the feet do: the progression angle of each foot's long axis
    # (held through stance, free in swing) replaces the target curve
    for s, sigma in (("l", -1.0), ("r", 1.0)):
        d = rel[f"toe_{s}"][:, :2] - rel[f"heel_{s}"][:, :2]
        ang = np.arctan2(d[:, 1], d[:, 0]) - heading_rad
        curves[f"foot_progression_{s}"] = np.degrees(sigma * ((ang + np.pi) % (2 * np.pi) - np.pi))
    return {k: v + pelvis for k, v in rel.items()}, support, curves
