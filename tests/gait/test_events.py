"""Gait events against the twin's truth and the events stored in real Vicon files."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.gait.events import (
    ContactEvents,
    OConnorEvents,
    ZeniEvents,
    match_events,
    progression_xy,
)
from gaitscope.io.c3d import read_c3d
from gaitscope.sim import cohort, simulate_walk, walk
from gaitscope.sim.patterns import PATTERNS
from gaitscope.sim.walkway import Walkway, render_pressure
from gaitscope.skeleton import pig_label
from tests.conftest import shared_file


@pytest.fixture(scope="module")
def twins():
    return {"normal": walk(duration_s=6.0),
            "drop_foot": walk(duration_s=6.0, pattern="drop_foot"),
            "diagonal": simulate_walk(heading_rad=np.radians(35.0), duration_s=6.0,
                                      start_xy=(1.0, -2.0))}


def paper_zeni() -> ZeniEvents:
    """Zeni 2008 as published (no refinement)."""
    return ZeniEvents(refine_heel_strike=False, refine_toe_off=False)


def _match(trial, events, **kw):
    m = trial.motion
    return match_events(events, trial.events, start_s=m.t0_s, end_s=m.t0_s + m.duration_s, **kw)


# Largest |error| on the twin (ms), measured: refined Zeni HS ≤ 11.0, TO ≤ 8.6;
# O'Connor HS ≤ 6.3, TO ≤ 37.9; the paper's Zeni HS 30 ms early, TO 31 ms late.
TWIN_MAX_MS = {
    "zeni": (ZeniEvents, {"heel_strike": 13.0, "toe_off": 10.0}),
    "zeni_paper": (paper_zeni, {"heel_strike": 33.0, "toe_off": 34.0}),
    "oconnor": (OConnorEvents, {"heel_strike": 8.0, "toe_off": 40.0}),
}


@pytest.mark.parametrize("pattern", ["normal", "drop_foot", "diagonal"])
@pytest.mark.parametrize("method", sorted(TWIN_MAX_MS))
def test_twin_events_within_tolerance_none_missed_or_false(twins, pattern, method):
    cls, max_ms = TWIN_MAX_MS[method]
    trial = twins[pattern]
    r = _match(trial, cls().detect(trial).events_, tolerance_s=0.1)
    for kind, tol in max_ms.items():
        assert len(r.errors_s[kind]) == 10
        assert np.abs(r.errors_s[kind]).max() * 1e3 <= tol
        assert r.missed[kind] == 0 and r.false[kind] == 0


def test_zeni_on_cohort_all_patterns_30_hz():
    # seed 001's cohort design: 3 subjects × 6 patterns, 30 Hz, diagonal walks with
    # stride and angle variability.  Measured: HS median 3.5 / max 10.9 ms, TO median
    # 7.2 / max 17.9 ms over 115 + 117 events, none missed or false.
    errs = {"heel_strike": [], "toe_off": []}
    for ct in cohort(n_subjects=3, repeats=1, seed=1):
        r = _match(ct.trial, ZeniEvents().detect(ct.trial).events_, tolerance_s=0.1)
        assert sum(r.missed.values()) == 0 and sum(r.false.values()) == 0, ct.pattern
        for k in errs:
            errs[k] += list(r.errors_s[k])
    assert np.median(np.abs(errs["heel_strike"])) * 1e3 <= 4.5
    assert np.abs(errs["heel_strike"]).max() * 1e3 <= 13.0
    assert np.median(np.abs(errs["toe_off"])) * 1e3 <= 8.5
    assert np.abs(errs["toe_off"]).max() * 1e3 <= 20.0


def test_zeni_paper_heel_strike_is_early_on_twin(twins):
    # Zeni 2008 (no refinement) finds heel strike at the heel's most anterior point,
    # before contact: measured 29.9–30.6 ms early on the twin.
    r = _match(twins["normal"], paper_zeni().detect(twins["normal"]).events_)
    assert -35.0 < r.errors_s["heel_strike"].mean() * 1e3 < -25.0


def test_pig_names_and_noise(twins):
    trial = twins["normal"]
    m = trial.motion
    pig = m.rename({n: pig_label(n) for n in m.names})
    assert "LHEE" in pig.names and "SACR" in pig.names
    rng = np.random.default_rng(0)
    noisy = replace(pig, positions=pig.positions + rng.normal(0, 0.001, pig.positions.shape))
    r = _match(trial, ZeniEvents().detect(noisy).events_, tolerance_s=0.1)
    assert sum(r.missed.values()) == 0 and sum(r.false.values()) == 0
    assert np.abs(r.errors_s["heel_strike"]).max() * 1e3 <= 20.0


def test_progression_follows_heading(twins):
    trial = twins["diagonal"]
    u = progression_xy(trial.motion["sacrum"], trial.motion.rate_hz)
    heading_deg = np.degrees(np.arctan2(u[100:-100, 1], u[100:-100, 0]))
    # a 1 s window over a 1.12 s stride leaves ±1.3° of sway (measured)
    assert np.abs(heading_deg - 35.0).max() < 2.0


def test_missing_markers_raise():
    m = walk(duration_s=2.0).motion.select(["heel_l", "toe_l", "sacrum"])
    with pytest.raises(InvalidInput, match="heel_r"):
        ZeniEvents().detect(m)
    with pytest.raises(InvalidInput, match="toe_speed_fraction"):
        ZeniEvents(toe_speed_fraction=0.0).detect(walk(duration_s=2.0))


# --- contact -------------------------------------------------------------------------
def test_contact_from_forces_and_pressure(twins):
    trial = twins["normal"]
    pressure, truth = render_pressure(trial, Walkway(centre_m=(3.5, 0.0)), rate_hz=100.0)
    forces = {s: truth.force_n[:, i] for i, s in enumerate(truth.sides)}
    ev = ContactEvents(threshold_n=20.0).detect(forces, rate_hz=pressure.rate_hz,
                                                 t0_s=pressure.t0_s).events_
    r = _match(trial, ev, tolerance_s=0.05)
    # 20 N on the twin's force ramps: measured ≤ 11 ms late (HS) / early (TO).
    for kind in ("heel_strike", "toe_off"):
        assert np.abs(r.errors_s[kind]).max() * 1e3 <= 12.0
        assert r.missed[kind] == 0 and r.false[kind] == 0
    for data in (trial.replace(pressure=pressure), pressure):  # with and without markers
        ev = ContactEvents().detect(data).events_
        complete = [s for s in truth.steps if s.coverage > 0.99]
        assert len(ev.times(kind="heel_strike")) == len(complete)
        for step in complete:
            hs = ev.times(side=step.side, kind="heel_strike")
            to = ev.times(side=step.side, kind="toe_off")
            # footprint frames at 100 Hz, events at mid-frame: within one frame
            assert np.abs(hs - step.start_s).min() <= 0.011
            assert np.abs(to - step.end_s).min() <= 0.011


def test_contact_needs_rate_for_forces():
    with pytest.raises(InvalidInput, match="rate_hz"):
        ContactEvents().detect({"L": np.zeros(10)})


# --- real Vicon files ----------------------------------------------------------------
STRAIGHT = ("btk/PiG_Motion-FlatFoot-Hole.c3d", "btk/PiG_Motion-FlatFoot-One.c3d",
            "biomechzoo/HC002D06.c3d", "gaitalytics/test_small.c3d")


def _pooled(make, files):
    errs = {"heel_strike": [], "toe_off": []}
    missed = false = 0
    for rel in files:
        trial = read_c3d(shared_file("c3d", *rel.split("/")))
        r = _match(trial, make().detect(trial).events_)
        for k in errs:
            errs[k] += list(r.errors_s[k])
        missed += sum(r.missed.values())
        false += sum(r.false.values())
    return {k: np.median(np.abs(v)) * 1e3 for k, v in errs.items()}, missed, false


# Pooled median |error| (ms) over the 4 straight walks, events ≥ 200 ms from the
# ends (34 events), measured: paper Zeni HS 40.8 / TO 17.0; refined Zeni 8.0 / 19.9;
# O'Connor 13.3 / 12.0 (one HS missed).  Bounds sit slightly above.
@pytest.mark.parametrize(("make", "hs_ms", "to_ms", "max_missed", "max_false"), [
    # the one "false" event is a real left toe off at 1.63 s in PiG_Motion-FlatFoot-Hole
    # that Vicon left unlabelled (its swing to the 2.14 s strike is 0.51 s).
    (paper_zeni, 43.0, 19.0, 0, 1),
    (ZeniEvents, 9.0, 21.0, 0, 0),
    (OConnorEvents, 15.0, 14.0, 1, 1),
])
def test_vicon_straight_walks(make, hs_ms, to_ms, max_missed, max_false):
    med, missed, false = _pooled(make, STRAIGHT)
    assert med["heel_strike"] <= hs_ms
    assert med["toe_off"] <= to_ms
    assert missed <= max_missed and false <= max_false


# Refined Zeni per walk, median |error| (ms) against Vicon's events, measured
# (heel strike, toe off): Vicon's foot off on FlatFoot-One and test_small comes when
# the toe marker is already 15–40 mm up (see ZeniEvents, toe_speed_fraction), so the
# toe-off bounds there record today's figure, not the goal.
PER_WALK_MS = {
    "btk/PiG_Motion-FlatFoot-Hole.c3d": (7.4, 6.6),
    "btk/PiG_Motion-FlatFoot-One.c3d": (5.5, 37.4),
    "biomechzoo/HC002D06.c3d": (4.6, 2.4),
    "gaitalytics/test_small.c3d": (11.6, 45.6),
    "biomechzoo/HC002D25.c3d": (10.6, 5.1),     # the turning walk
}


@pytest.mark.parametrize("rel", sorted(PER_WALK_MS))
def test_vicon_each_walk_none_missed_or_false(rel):
    med, missed, false = _pooled(ZeniEvents, (rel,))
    hs_ms, to_ms = PER_WALK_MS[rel]
    assert med["heel_strike"] <= hs_ms + 1.0 and med["toe_off"] <= to_ms + 1.0
    assert missed == 0 and false == 0


# --- the six gait patterns, 100 and 60 Hz ---------------------------------------------
@pytest.mark.parametrize("rate_hz", [100.0, 60.0])
@pytest.mark.parametrize("pattern", PATTERNS)
def test_twin_patterns_and_rates(pattern, rate_hz):
    # measured: HS 6–12 ms late (max 11.0 at 100 Hz, 15.1 at 60 Hz: the twin's heel
    # point lies on the sole, so its lowest point comes late), TO max 8.6 ms.
    trial = walk(duration_s=6.0, pattern=pattern, rate_hz=rate_hz)
    r = _match(trial, ZeniEvents().detect(trial).events_, tolerance_s=0.1)
    assert r.missed == {"heel_strike": 0, "toe_off": 0} and sum(r.false.values()) == 0
    assert len(r.errors_s["heel_strike"]) == len(r.errors_s["toe_off"]) == 10
    assert np.abs(r.errors_s["heel_strike"]).max() * 1e3 <= (12.5 if rate_hz == 100 else 16.5)
    assert np.abs(r.errors_s["toe_off"]).max() * 1e3 <= 10.0


# --- video markers and a treadmill ----------------------------------------------------
def _alternating_strikes(ev):
    t = np.concatenate([ev.times(side=s, kind="heel_strike") for s in "LR"])
    side = np.concatenate([[s] * len(ev.times(side=s, kind="heel_strike")) for s in "LR"])
    order = np.argsort(t)
    return t[order], side[order]


def test_opencap_walk_has_no_false_heel_strike():
    from gaitscope import io
    from gaitscope.data import Trial
    from gaitscope.kinematics.frames import z_up
    from gaitscope.skeleton import pose_model_labels_to_canonical

    raw = Trial(io.read(shared_file("opencap", "walk.trc"))).motion
    m = z_up(raw.rename(dict(zip(raw.names, pose_model_labels_to_canonical(raw.names),
                                 strict=True))))
    t, side = _alternating_strikes(ZeniEvents().detect(m).events_)
    # measured: R 0.69, L 1.19, R 1.75, L 2.30, R 2.83, L 3.39 s (the paper's method
    # and the earlier refinement added strikes at 0.54, 0.69 and 1.14 s)
    assert len(t) == 6 and all(a != b for a, b in zip(side[:-1], side[1:], strict=True))
    cadence = 60.0 / np.diff(t)
    assert np.all((cadence > 100.0) & (cadence < 125.0))       # measured 107–120


def test_treadmill_walk_events_at_the_heels_lowest():
    from gaitscope import io
    from gaitscope.data import Trial

    raw = Trial(io.read(shared_file("opensim", "subject01_walk1.trc"))).motion
    names = {"R.Heel": "heel_r", "L.Heel": "heel_l", "R.Toe.Tip": "toe_r",
             "L.Toe.Tip": "toe_l", "V.Sacral": "sacrum"}
    p = np.asarray(raw.positions)                               # OpenSim: y up
    m = replace(raw.rename({n: names.get(n, n) for n in raw.names}),
                positions=np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1))
    assert np.ptp(m["sacrum"][:, 0]) < 0.1                      # the pelvis stays put
    ev = ZeniEvents().detect(m).events_
    t, side = _alternating_strikes(ev)
    # measured: R 0.65, L 1.27, R 1.88 s; heel at 0–6 % of its height range at each
    # strike and 66–72 % at each toe off.  The walking direction is the feet's in every
    # frame (the pelvis does not progress); the left strikes before 0 s and at 2.43 s,
    # 0.07 s before the end, have no falling flank to confirm them and are not given
    # (a pelvis-velocity direction at the ends had made peaks there)
    assert len(t) == 3 and all(a != b for a, b in zip(side[:-1], side[1:], strict=True))
    np.testing.assert_allclose(t, [0.65, 1.27, 1.88], atol=0.03)
    assert np.all((np.diff(t) > 0.45) & (np.diff(t) < 0.7))
    frames = m.t0_s + np.arange(len(p)) / m.rate_hz
    for s in "LR":
        z = m[f"heel_{s.lower()}"][:, 2]
        z = (z - np.nanmin(z)) / np.ptp(z)
        assert np.all(np.interp(ev.times(side=s, kind="heel_strike"), frames, z) < 0.1)
        assert np.all(np.interp(ev.times(side=s, kind="toe_off"), frames, z) > 0.5)
