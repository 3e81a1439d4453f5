"""Motion, Angles, Keypoints2D, Pressure, Analog: validation and the maths they carry."""

import numpy as np
import pytest

from gaitscope import Analog, Angles, Keypoints2D, Motion, Pressure
from gaitscope.errors import InvalidInput


def _motion(frames=11, rate=10.0):
    t = np.arange(frames) / rate
    pos = np.zeros((frames, 2, 3))
    pos[:, 0, 0] = t            # point a moves at 1 m/s along x
    pos[:, 1, 2] = 2 * t ** 2   # point b accelerates along z
    return Motion(pos, ("a", "b"), rate_hz=rate)


def test_motion_lookup_times_and_immutability():
    m = _motion()
    assert m.n_frames == 11 and m.n_points == 2
    np.testing.assert_allclose(m.times_s, np.arange(11) / 10, atol=1e-15)
    assert m.duration_s == pytest.approx(1.0)
    np.testing.assert_allclose(m["a"][:, 0], m.times_s)
    with pytest.raises(ValueError):
        m.positions[0, 0, 0] = 5.0  # read-only view
    assert m.select(["b"]).names == ("b",)
    assert m.slice_frames(5).t0_s == pytest.approx(0.5)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(positions=np.zeros((5, 2, 2)), names=("a", "b"), rate_hz=100), "positions"),
        (dict(positions=np.zeros((5, 2, 3)), names=("a",), rate_hz=100), "positions"),
        (dict(positions=np.zeros((5, 2, 3)), names=("a", "a"), rate_hz=100), "names"),
        (dict(positions=np.zeros((5, 2, 3)), names=("a", "b"), rate_hz=0), "rate_hz"),
        (dict(positions=np.zeros((5, 2, 3)), names=("a", "b"), rate_hz=np.nan), "rate_hz"),
        (dict(positions=np.full((5, 2, 3), np.inf), names=("a", "b"), rate_hz=1), "positions"),
        (dict(positions="abc", names=("a", "b"), rate_hz=1), "positions"),
    ],
)
def test_motion_rejects_bad_construction(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        Motion(**kwargs)
    assert err.value.field == field and err.value.source == "Motion"


def test_motion_transform_matches_explicit_rotation():
    m = _motion()
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    t = np.array([1.0, -2.0, 0.5])
    out = m.transform(R, t, frame="world")
    expect = np.einsum("ij,fpj->fpi", R, m.positions) + t
    np.testing.assert_allclose(out.positions, expect, atol=1e-12)
    assert out.frame == "world"
    per_frame = m.transform(np.repeat(R[None], m.n_frames, 0), np.tile(t, (m.n_frames, 1)))
    np.testing.assert_allclose(per_frame.positions, expect, atol=1e-12)


def test_resample_is_exact_for_linear_motion_and_keeps_gaps():
    pos = _motion(frames=101, rate=100.0).positions.copy()
    pos[40:45, 0] = np.nan
    m = Motion(pos, ("a", "b"), rate_hz=100.0)
    r = m.resample(250.0)
    assert r.n_frames == 251
    # point a is linear in time: resampling is exact away from the gap
    ok = ~np.isnan(r["a"][:, 0])
    np.testing.assert_allclose(r["a"][ok, 0], r.times_s[ok], atol=1e-12)
    gap = (r.times_s > 0.395) & (r.times_s < 0.445)
    assert np.isnan(r["a"][gap]).all()
    # point b is quadratic: linear interpolation error ≤ a·h²/8 with a = 4 m/s², h = 0.01 s
    np.testing.assert_allclose(r["b"][:, 2], 2 * r.times_s ** 2, atol=4 * 0.01 ** 2 / 8 + 1e-12)


def test_missing_fraction_counts_nan_frames():
    pos = np.zeros((10, 2, 3))
    pos[:3, 1, 0] = np.nan
    m = Motion(pos, ("a", "b"), 50)
    np.testing.assert_allclose(m.missing_fraction(), [0.0, 0.3])


def test_angles_lookup_and_resample():
    t = np.arange(50) / 50.0
    a = Angles(np.column_stack([10 * t, -5 * t]), ("knee_flexion_r", "hip_flexion_r"), 50.0)
    np.testing.assert_allclose(a["knee_flexion_r"], 10 * t)
    np.testing.assert_allclose(a.radians()[:, 1], np.deg2rad(-5 * t))
    r = a.resample(100.0)
    np.testing.assert_allclose(r["knee_flexion_r"], 10 * r.times_s, atol=1e-12)
    with pytest.raises(InvalidInput, match="no angle named"):
        a["ankle"]


def test_keypoints_confidence_follows_missing_xy_and_threshold():
    xy = np.ones((2, 3, 4, 2))
    xy[0, 1, 2] = np.nan
    conf = np.full((2, 3, 4), 0.9)
    conf[1, 0, 0] = 0.1
    k = Keypoints2D(xy, conf, ("a", "b", "c", "d"), 30.0, ("cam0", "cam1"))
    assert np.isnan(k.confidence[0, 1, 2])
    th = k.thresholded(0.2)  # seed 001 Table II: ε = 0.2
    assert np.isnan(th.xy[1, 0, 0]).all() and np.isnan(th.confidence[1, 0, 0])
    assert np.isfinite(th.xy).sum() == xy.size - 2 * 2
    assert k.camera("cam1").n_cameras == 1
    with pytest.raises(InvalidInput, match=r"\[0, 1\]"):
        Keypoints2D(xy, conf * 2, ("a", "b", "c", "d"), 30.0, ("cam0", "cam1"))
    with pytest.raises(InvalidInput) as err:
        Keypoints2D(xy, conf, ("a", "b", "c", "d"), 30.0, ("cam0",))
    assert err.value.field == "xy"


def test_pressure_force_and_validation():
    kpa = np.zeros((4, 3, 5))
    kpa[:, 1, 2] = 100.0  # 100 kPa on one 5 mm × 10 mm sensel
    p = Pressure(kpa, rate_hz=100, pitch_m=(0.005, 0.010))
    np.testing.assert_allclose(p.force_n(), 100e3 * 0.005 * 0.010)
    assert p.shape == (3, 5) and Pressure(kpa, 100, 0.005).pitch_m == (0.005, 0.005)
    with pytest.raises(InvalidInput, match="≥ 0"):
        Pressure(-kpa - 1, 100, 0.005)
    with pytest.raises(InvalidInput) as err:
        Pressure(kpa, 100, (0.005, 0.0))
    assert err.value.field == "pitch_m"


def test_analog_checks_units():
    a = Analog(np.zeros((20, 2)), ("Fz1", "EMG1"), ("N", "V"), 1000.0)
    assert a["EMG1"].shape == (20,)
    with pytest.raises(InvalidInput, match="units"):
        Analog(np.zeros((20, 2)), ("Fz1", "EMG1"), ("N",), 1000.0)
