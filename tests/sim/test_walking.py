"""The twin's walkers: realism against published normal data, and exact truths."""

import numpy as np
import pytest

from gaitscope.sim import PATTERNS, make_body, random_body, random_style, simulate_walk
from gaitscope.sim.normative import normative_mean, normative_sd

# angle name in the twin's truth → normative component
COMPONENT = {"hip_flexion": "hip_flexion", "hip_adduction": "hip_adduction",
             "hip_rotation": "hip_rotation", "knee_flexion": "knee_flexion",
             "knee_adduction": "knee_adduction", "knee_rotation": "knee_rotation",
             "ankle_dorsiflexion": "ankle_dorsiflexion", "foot_progression": "foot_progression",
             "pelvis_tilt": "pelvis_tilt", "pelvis_obliquity": "pelvis_obliquity",
             "pelvis_rotation": "pelvis_rotation"}


def cycles(trial, name, side):
    """The angle ``name`` over each full stride (heel strike to heel strike), 101 samples."""
    hs = trial.events.times(side=side.upper(), kind="heel_strike")
    a = trial.angles
    out = []
    for t0, t1 in zip(hs[:-1], hs[1:], strict=True):
        t = t0 + np.linspace(0, 1, 101) * (t1 - t0)
        out.append(np.interp(t, a.times_s, a[name]))
    return np.array(out)


def stance_fraction(trial, side):
    hs = trial.events.times(side=side, kind="heel_strike")
    to = trial.events.times(side=side, kind="toe_off")
    return np.mean([(to[to > a][0] - a) / (b - a) for a, b in zip(hs[:-1], hs[1:], strict=True)
                    if (to > a).any()])


@pytest.fixture(scope="module")
def normal_walkers():
    rng = np.random.default_rng(7)
    out = []
    for i in range(6):
        body = random_body(rng, subject_id=f"N{i}")
        style = random_style(rng, "normal")
        out.append(simulate_walk(body, "normal", style, duration_s=7.0, rate_hz=100.0, rng=rng,
                                 start_phase=float(rng.uniform())))
    return out


def test_normal_angles_stay_within_two_sd_of_schwartz_2008(normal_walkers):
    pct = np.linspace(0, 1, 101)
    for trial in normal_walkers:
        v_nd = trial.meta["style"]["speed_nd"]
        for name, comp in COMPONENT.items():
            for side in "lr":
                curves = cycles(trial, f"{name}_{side}", side)
                mean = normative_mean(comp, pct, v_nd)
                sd = normative_sd(comp, pct, v_nd)
                inside = np.abs(curves - mean) <= 2 * sd
                assert inside.mean() >= 0.90, (trial.subject.id, name, side, inside.mean())


def test_normal_spatiotemporal_parameters_in_published_ranges(normal_walkers):
    # Perry & Burnfield 2010; Hollman et al. 2011 (Gait Posture 34:111): adults walk
    # 1.0–1.6 m/s, 95–125 steps/min, steps 0.55–0.85 m, stance 57–63 % of the cycle,
    # steps 5–15 cm wide.
    for trial in normal_walkers:
        m, ev = trial.motion, trial.events
        assert 1.0 <= trial.meta["speed_m_s"] <= 1.6
        hs = ev.select(kind="heel_strike")
        cadence = 60.0 / np.diff(hs.time_s).mean()
        assert 95 <= cadence <= 125
        heel = {s: np.array([m[f"heel_{s.lower()}"][m.frame_at(t)] for t in ev.times(
            side=s, kind="heel_strike")]) for s in "LR"}
        steps = np.linalg.norm(np.diff(np.array([m[f"heel_{s.lower()}"][m.frame_at(t), :2]
                                                 for t, s in zip(hs.time_s, hs.side,
                                                                 strict=True)]), axis=0), axis=1)
        assert 0.55 <= steps.mean() <= 0.85
        width = abs(heel["L"][:, 1].mean() - heel["R"][:, 1].mean())
        assert 0.05 <= width <= 0.15
        for side in "LR":
            assert 0.57 <= stance_fraction(trial, side) <= 0.63


@pytest.mark.parametrize("pattern,name,window,min_shift", [
    ("in_toeing", "foot_progression", (0.05, 0.55), 8.0),
    ("out_toeing", "foot_progression", (0.05, 0.55), -8.0),
    ("in_toeing", "hip_rotation", (0.0, 1.0), 4.0),
    ("drop_foot", "ankle_dorsiflexion", (0.70, 0.95), -6.0),
    ("drop_foot", "knee_flexion", (0.65, 0.85), 6.0),
    ("supination", "ankle_inversion", (0.0, 1.0), 1.8),
    ("pronation", "ankle_inversion", (0.0, 1.0), -1.8),
])
def test_each_pattern_shifts_the_joint_it_should(pattern, name, window, min_shift):
    body = make_body()
    rng = np.random.default_rng(3)
    style = random_style(rng, pattern)
    style = type(style)(severity=0.6, affected_side="R")  # the mildest severity, mean style
    normal = simulate_walk(body, "normal", duration_s=5.0)
    sick = simulate_walk(body, pattern, style, duration_s=5.0)
    lo, hi = (int(w * 100) for w in window)
    shift = cycles(sick, f"{name}_r", "r")[:, lo:hi].mean() - \
        cycles(normal, f"{name}_r", "r")[:, lo:hi].mean()
    assert shift >= min_shift if min_shift > 0 else shift <= min_shift
    # the other side is untouched by a one-sided drop foot
    if pattern == "drop_foot":
        other = cycles(sick, f"{name}_l", "l").mean() - cycles(normal, f"{name}_l", "l").mean()
        assert abs(other) < 1.0


def test_supination_is_visible_in_the_foot_landmarks():
    body = make_body()
    style = type(random_style(np.random.default_rng(0), "supination"))(severity=1.0)
    normal = simulate_walk(body, "normal", duration_s=3.0)
    sup = simulate_walk(body, "supination", style, duration_s=3.0)
    # inversion rotates the foot about the oblique subtalar axis: the ball moves medially
    rel = lambda t: t.motion["toe_r"] - t.motion["ankle_r"]  # noqa: E731
    assert (rel(sup)[:, 1] - rel(normal)[:, 1]).mean() > 0.0015


def test_bones_are_rigid_and_stance_feet_do_not_slide():
    rng = np.random.default_rng(11)
    trial = simulate_walk(random_body(rng), "drop_foot", random_style(rng, "drop_foot"),
                          duration_s=6.0, rate_hz=200.0, rng=rng, heading_rad=0.6)
    m = trial.motion
    for a, b in (("hip_r", "knee_r"), ("knee_l", "ankle_l"), ("shoulder_r", "elbow_r"),
                 ("elbow_l", "wrist_l"), ("heel_r", "toe_r"), ("hip_l", "hip_r")):
        length = np.linalg.norm(m[b] - m[a], axis=1)
        assert np.ptp(length) < 1e-9
    ev = trial.events
    for side in "LR":
        hs, to = ev.times(side=side, kind="heel_strike"), ev.times(side=side, kind="toe_off")
        for t0 in hs:
            later = to[to > t0]
            if not len(later):
                continue
            stance = slice(m.frame_at(t0), m.frame_at(later[0]) + 1)
            for p in ("heel", "toe"):
                xyz = m[f"{p}_{side.lower()}"][stance]
                on = xyz[:, 2] < 0.002
                if on.sum() > 1:  # while on the floor in stance, the point stays put
                    assert np.ptp(xyz[on, :2], axis=0).max() <= 0.01
    # the chain is closed in double support by least squares (sim.walking): feet stay
    # within a few millimetres of the floor, never a centimetre below it
    for p in ("heel_l", "toe_l", "heel_r", "toe_r"):
        assert m[p][:, 2].min() > -0.01


def test_events_agree_with_foot_velocity(normal_walkers):
    # O'Connor et al. 2007: the foot decelerates into heel strike and accelerates out of
    # toe off; at contact the foot is nearly still compared with its swing speed.
    trial = normal_walkers[0]
    m = trial.motion
    for s in "lr":
        v = np.linalg.norm(np.gradient(m[f"heel_{s}"], axis=0), axis=1) * m.rate_hz
        vt = np.linalg.norm(np.gradient(m[f"toe_{s}"], axis=0), axis=1) * m.rate_hz
        for t in trial.events.times(side=s.upper(), kind="heel_strike"):
            i = m.frame_at(t)
            assert v[i] < 0.3 * v.max() and v[max(i - 8, 0)] > v[i]
        for t in trial.events.times(side=s.upper(), kind="toe_off"):
            i = m.frame_at(t)
            if i + 8 < m.n_frames:
                assert vt[i + 8] > vt[i]


def test_walking_direction_follows_heading():
    trial = simulate_walk(duration_s=4.0, heading_rad=np.arctan2(2, 3), start_xy=(1.0, -1.0))
    pelvis = trial.motion["mid_hip"]
    d = pelvis[-1, :2] - pelvis[0, :2]
    assert np.degrees(np.arctan2(d[1], d[0])) == pytest.approx(np.degrees(np.arctan2(2, 3)),
                                                               abs=1.5)
    np.testing.assert_allclose(pelvis[0, :2], (1.0, -1.0), atol=1e-12)


def test_same_seed_gives_identical_output():
    def run(seed):
        rng = np.random.default_rng(seed)
        return simulate_walk(random_body(rng), "pronation", random_style(rng, "pronation"),
                             duration_s=2.0, rng=rng)
    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a.motion.positions, b.motion.positions)
    assert np.array_equal(a.events.time_s, b.events.time_s)
    assert not np.array_equal(a.motion.positions, c.motion.positions)


def test_every_pattern_simulates_with_full_body_names():
    for pattern in PATTERNS:
        t = simulate_walk(pattern=pattern, duration_s=1.0)
        for name in ("nose", "eye_l", "ear_r", "neck", "mid_shoulder", "shoulder_l", "elbow_r",
                     "wrist_l", "mid_hip", "hip_r", "knee_l", "ankle_r", "heel_l", "toe_r",
                     "asis_l", "psis_r", "sacrum", "knee_lat_r", "ankle_lat_l"):
            assert name in t.motion
        assert t.label == pattern


def test_static_trial_stands_flat_and_calibrates_plug_in_gait():
    from gaitscope.kinematics.pig import PlugInGait
    from gaitscope.sim import static_trial, walk

    static = static_trial()
    m = static.motion
    for p in ("heel_l", "toe_l", "heel_r", "toe_r"):
        np.testing.assert_allclose(m[p][:, 2], 0.0, atol=1e-9)   # feet flat on the floor
    assert np.ptp(m.positions, axis=0).max() < 1e-12              # standing still
    trial = walk()
    angles = PlugInGait(flat_foot=True, marker_diameter_m=0.0).calibrate(static).angles(trial)
    # with the static offsets the PiG ankle matches the truth (measured offset 0.01°)
    d = angles["ankle_dorsiflexion_l"] - trial.angles["ankle_dorsiflexion_l"]
    assert abs(np.nanmean(d)) < 0.5 and np.sqrt(np.nanmean(d ** 2)) < 0.6
