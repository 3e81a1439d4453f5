"""Normative bands, their loaders and the Gait Profile Score (Baker et al. 2009)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.gait.cycles import segment_cycles
from gaitscope.gait.normative import (
    GPS_VARIABLES,
    NormativeBand,
    default_normative,
    gait_profile_score,
    load_gcd,
    load_schwartz2008,
    load_timedist,
)
from gaitscope.sim import walk
from tests.conftest import shared_file


@pytest.fixture(scope="module")
def band():
    return default_normative()


def test_gps_of_the_normative_mean_is_zero(band):
    gps, gvs = gait_profile_score({v: band.curve(v)[0] for v in GPS_VARIABLES}, band)
    assert gps == 0.0
    assert set(gvs) == set(GPS_VARIABLES) and all(g == 0.0 for g in gvs.values())


@pytest.mark.parametrize("c", [0.5, -3.0, 7.25])
def test_gvs_of_an_offset_curve_is_the_offset(band, c):
    # 101-point curves (every 1 %) with a side suffix; resampled to Baker's 51 points
    curves = {f"{v}_l": band.curve(v, 101)[0] + c for v in GPS_VARIABLES}
    gps, gvs = gait_profile_score(curves, band)
    assert all(g == pytest.approx(abs(c), abs=1e-12) for g in gvs.values())
    assert gps == pytest.approx(abs(c), abs=1e-12)


def test_gps_is_rms_of_gvs(band):
    # GVS 3 on one variable, 0 on the other eight: GPS = sqrt(9 / 9) = 1
    curves = {v: band.curve(v)[0] for v in GPS_VARIABLES}
    curves["knee_flexion"] = curves["knee_flexion"] + 3.0
    gps, gvs = gait_profile_score(curves, band)
    assert gvs["knee_flexion"] == pytest.approx(3.0)
    assert gps == pytest.approx(1.0)
    # several cycles: the mean of the per-cycle GVSs (offsets 1 and 3 → 2)
    ref = band.curve("knee_flexion")[0]
    _, gvs = gait_profile_score({"knee_flexion": np.stack([ref + 1, ref - 3])}, band)
    assert gvs["knee_flexion"] == pytest.approx(2.0)


def test_twin_normal_walk_scores_low(band):
    # the twin walks the normative mean: its GPS comes from the double-support closure
    # (hip/knee ≤ 0.5°) and from the planted foot, whose progression angle is held
    # through stance instead of following the curve (GVS 3.5°): measured 1.17° per side
    trial = walk(duration_s=6.0)
    for s in "lr":
        cycles, _, _ = segment_cycles(trial.angles, trial.events, s.upper())
        curves = {f"{v}_{s}": cycles[:, :, trial.angles.index(f"{v}_{s}")]
                  for v in GPS_VARIABLES}
        gps, _ = gait_profile_score(curves, band)
        assert 0.0 < gps < 1.4


def test_unknown_variable_raises(band):
    with pytest.raises(InvalidInput, match="elbow"):
        gait_profile_score({"elbow_flexion": np.zeros(51)}, band)


def test_load_schwartz2008(band):
    path = shared_file("normative", "Schwartz2008.json")
    free = load_schwartz2008(path)
    assert isinstance(free, NormativeBand) and free.pct.shape == (51,)
    assert set(GPS_VARIABLES) <= set(free.mean)
    # first row of Free/PelvisAngles/X is [0, 7.2062, 17.1656] (mean − SD, mean + SD)
    assert free.mean["pelvis_tilt"][0] == pytest.approx(0.5 * (7.2062 + 17.1656))
    assert free.sd["pelvis_tilt"][0] == pytest.approx(0.5 * (17.1656 - 7.2062))
    # the twin's Fourier copy is within 0.6° (+ interpolation) of the published curves
    for v in GPS_VARIABLES:
        assert np.abs(free.mean[v] - band.curve(v)[0]).max() < 1.0
    assert load_schwartz2008(path, "VeryFast").mean["knee_flexion"].shape == (51,)
    with pytest.raises(InvalidInput, match="speed"):
        load_schwartz2008(path, "Sprint")


def test_load_gcd():
    band = load_gcd(shared_file("normative", "normal.gcd"))
    assert band.pct.shape == (51,)
    assert set(GPS_VARIABLES) <= set(band.mean)
    # file values: PelvicTilt row 1 "10.891 0.108", StrideLength "1388.074 4.112"
    assert band.mean["pelvis_tilt"][0] == pytest.approx(10.891)
    assert band.sd["pelvis_tilt"][0] == pytest.approx(0.108)
    assert band.scalars["StrideLength"] == pytest.approx((1388.074, 4.112))
    gps, _ = gait_profile_score({v: band.curve(v)[0] for v in GPS_VARIABLES}, band)
    assert gps == 0.0


def test_load_timedist():
    values = load_timedist(shared_file("normative", "timedist_normaldata.json"))
    assert len(values) == 12
    assert values["Cadence"] == pytest.approx(121.2121, abs=1e-3)


def test_bad_file_raises(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(InvalidInput):
        load_schwartz2008(bad)
    with pytest.raises(InvalidInput):
        load_timedist(tmp_path / "missing.json")
    gcd = tmp_path / "bad.gcd"
    gcd.write_text("!PelvicTilt 3\nabc def\n")
    with pytest.raises(InvalidInput, match="PelvicTilt"):
        load_gcd(gcd)
