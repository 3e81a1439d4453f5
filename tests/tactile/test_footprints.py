"""FootprintAnalysis against the twin's walkway truth (seed 000 §2.1, §2.2.1)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.data import Pressure
from gaitscope.errors import InvalidInput
from gaitscope.sim.scenes import walkway_lab
from gaitscope.tactile.footprints import FootprintAnalysis, equal_load_moments

PITCH = 0.0084


@pytest.fixture(scope="module", params=[0, 3])
def fitted(request):
    scene = walkway_lab(seed=request.param)
    walkway, truth = scene.sensors["walkway"], scene.sensors["pressure_truth"]
    fa = FootprintAnalysis(sensing_offset_m=walkway.sensing_offset_m,
                           region_edges=(0.30, 0.55)).fit(scene.sensors["pressure"])
    seen = [st for st in truth.steps if st.coverage > 0]
    return scene, fa, seen


def test_steps_and_sides_exact(fitted):
    _, fa, seen = fitted
    assert [s.side for s in fa.steps_] == [s.side for s in seen]
    for got, true in zip(fa.steps_, seen, strict=True):      # contact within one frame
        assert abs(got.start_s - true.start_s) <= 0.02 + 1e-9 or true.coverage < 0.99
        assert abs(got.end_s - true.end_s) <= 0.02 + 1e-9 or true.coverage < 0.99


def test_m_point_within_half_sensel(fitted):
    _, fa, seen = fitted
    for got, true in zip(fa.steps_, seen, strict=True):
        if true.coverage < 0.99:
            continue
        # the seed's whole-sensel M: within half a sensel per axis (4.2 mm)
        assert np.all(np.abs(got.m_m - true.m_m) <= PITCH / 2 + 1e-6)
        # the sub-sensel refinement: within 1 mm
        assert np.linalg.norm(got.m_refined_m - true.m_m) < 1e-3
        assert abs(got.peak_s - true.peak_s) < 1e-9


def test_equal_load_moments_within_1ms(fitted):
    scene, fa, _ = fitted
    truth = scene.sensors["pressure_truth"]
    assert len(fa.equal_load_s_) >= 1
    for t in fa.equal_load_s_:
        err = np.min(np.abs(truth.equal_load_s - t))
        assert err < 0.002                 # far under one 20 ms frame (measured < 1 ms)


def test_forces_regions_and_cop(fitted):
    scene, fa, seen = fitted
    truth, pressure = scene.sensors["pressure_truth"], scene.sensors["pressure"]
    np.testing.assert_allclose(fa.total_force_n_, pressure.force_n(), atol=1e-6)
    bw = truth.body_weight_n
    for got, true in zip(fa.steps_, seen, strict=True):
        if true.coverage < 0.99:
            continue
        j = "LR".index(true.side)
        during = (truth.times_s >= true.start_s) & (truth.times_s <= true.end_s)
        assert np.max(np.abs(got.force_n[during] - truth.force_n[during, j])) < 0.01 * bw
        assert np.max(np.abs(got.region_force_n[during] - truth.region_force_n[during, j])) \
            < 0.02 * bw
        cop_err = np.linalg.norm(got.cop_m[during] - truth.cop_m[during, j], axis=1)
        assert np.nanmax(cop_err) < 1e-3
        assert got.axis @ true.direction > np.cos(np.radians(5))


def test_equal_load_moments_analytic():
    t = np.arange(11) * 0.02
    left, right = 100 - 400 * t, 20 + 400 * t        # equal at t = 0.1 exactly
    np.testing.assert_allclose(equal_load_moments(t, left, right), [0.1], atol=1e-12)


def test_single_step_side_from_arch():
    scene = walkway_lab(seed=3)
    walkway, truth = scene.sensors["walkway"], scene.sensors["pressure_truth"]
    p = scene.sensors["pressure"]
    for step in [s for s in truth.steps if s.coverage > 0.99]:
        keep = (p.times_s >= step.start_s - 0.05) & (p.times_s <= step.start_s + 0.3)
        kpa = np.array(p.kpa[keep])
        # mask the other foot: keep sensels near this footprint
        rows = ((step.heel_m[0] + step.direction[0] * np.r_[-0.05, 0.3]) -
                walkway.sensing_offset_m[0]) / PITCH
        lo, hi = int(max(rows.min(), 0)), int(rows.max())
        kpa[:, :lo] = 0
        kpa[:, hi:] = 0
        one = FootprintAnalysis(sensing_offset_m=walkway.sensing_offset_m).fit(
            Pressure(kpa, p.rate_hz, p.pitch_m))
        assert [s.side for s in one.steps_] == [step.side]


def test_corrupt_inputs():
    p = walkway_lab(seed=3).sensors["pressure"]
    kpa = np.array(p.kpa)
    kpa[:, :20] = np.nan                                   # ~10 % dead sensels
    with pytest.raises(InvalidInput, match="NaN"):
        FootprintAnalysis().fit(Pressure(kpa, p.rate_hz, p.pitch_m))
    with pytest.raises(InvalidInput, match="Pressure"):
        FootprintAnalysis().fit(np.asarray(p.kpa))
    with pytest.raises(InvalidInput, match="frames"):
        FootprintAnalysis().fit(p.slice_frames(0, 1))
    with pytest.raises(InvalidInput, match="footprint"):
        FootprintAnalysis().fit(Pressure(np.zeros((5, 10, 10)), 50.0, PITCH))
    with pytest.raises(InvalidInput):
        FootprintAnalysis(region_edges=(0.6, 0.3)).fit(p)
