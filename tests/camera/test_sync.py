"""Camera synchronisation against the twin's true clocks (seed 002 §5.1.4)."""

import numpy as np
import pytest

from gaitscope.camera.sync import DropSync, refine_offsets, resample_to_common
from gaitscope.data import Keypoints2D
from gaitscope.data.timeseries import resample_linear
from gaitscope.errors import InvalidInput
from gaitscope.sim import walk
from gaitscope.sim.cameras import dropped_object, render_trial, stereo_rig

RATE_HZ = 50.0


@pytest.fixture(scope="module")
def lab():
    """Seed 002's camera pair, the drop and a walk filmed with the same unknown offsets."""
    rng = np.random.default_rng(7)
    rig = stereo_rig(rng=rng)
    drop = dropped_object(rig, release_s=0.8, duration_s=2.0, rate_hz=RATE_HZ,
                          noise_px=0.3, rng=rng)
    trial = walk(duration_s=4.0, rate_hz=100.0)
    view = render_trial(trial, rig, rate_hz=RATE_HZ, start_offsets_s=drop.offsets_s,
                        noise_px=0.3, rng=rng)
    return rig, drop, trial, view


def _true_relative(offsets_s):
    return np.asarray(offsets_s) - offsets_s[0]


@pytest.mark.parametrize("seed", range(6))
def test_drop_offsets_within_2_ms(seed):
    rng = np.random.default_rng(seed)
    rig = stereo_rig(n_cameras=3 if seed % 2 else 2, rng=rng)
    drop = dropped_object(rig, release_s=0.8, duration_s=2.0, rate_hz=RATE_HZ,
                          max_offset_s=0.5, noise_px=0.3, rng=rng)
    sync = DropSync().fit(drop.keypoints, RATE_HZ)
    err_s = sync.offsets_s_ - _true_relative(drop.offsets_s)
    assert np.abs(err_s).max() < 2e-3
    # the events themselves, on each camera's own clock
    assert np.abs(sync.release_s_ - (drop.release_s - drop.offsets_s)).max() < 4e-3
    assert np.abs(sync.impact_s_ - (drop.impact_s - drop.offsets_s)).max() < 1.5e-3
    assert sync.residual_px_.max() < 0.45                       # 0.3 px noise


def test_drop_without_rebound_uses_release_alone():
    rng = np.random.default_rng(11)
    rig = stereo_rig(rng=rng)
    drop = dropped_object(rig, release_s=0.8, duration_s=2.0, restitution=0.0, rng=rng)
    sync = DropSync().fit(drop.keypoints, RATE_HZ)
    assert np.isnan(sync.impact_s_).all()
    assert abs(sync.offsets_s_[1] - np.diff(drop.offsets_s)[0]) < 4e-3


def test_speed_cross_correlation_refines_to_2_ms(lab):
    _, drop, _, view = lab
    true = _true_relative(view.offsets_s)
    coarse = DropSync().fit(drop.keypoints, RATE_HZ).offsets_s_
    refined = refine_offsets(view.keypoints, RATE_HZ, coarse)
    assert np.abs(refined - true).max() < 2e-3
    # from a start one and a half frames off, still to 2 ms
    start = true + np.array([0.0, 0.03])
    assert np.abs(refine_offsets(view.keypoints, RATE_HZ, start) - true).max() < 2e-3
    # camera 0 keeps its given value
    assert refine_offsets(view.keypoints, RATE_HZ, start + 0.1)[0] == pytest.approx(0.1)


def test_resampled_tracks_match_truth_projections(lab):
    rig, _, trial, view = lab
    true = _true_relative(view.offsets_s)
    common = resample_to_common(view.keypoints, true, RATE_HZ)
    motion = trial.motion
    # camera 0's clock: local time τ is scene time t0 + offsets_s[0] + τ
    scene_s = motion.t0_s + view.offsets_s[0] + common.times_s
    pos = resample_linear(motion.positions, motion.times_s, scene_s)
    err = np.linalg.norm(common.xy - rig.project(pos), axis=-1)
    ok = np.isfinite(err)
    assert ok[1].sum() > 1500
    assert np.median(err[0][ok[0]]) < 0.5                 # own samples: the noise only
    assert np.median(err[1][ok[1]]) < 0.5                 # 0.3 px noise + interpolation
    assert np.percentile(err[1][ok[1]], 99) < 1.5         # fast swing-foot curvature
    # camera 0's frames are kept exactly when the rate is unchanged
    k = int(round((common.t0_s - view.keypoints.t0_s) * RATE_HZ))
    both = np.arange(max(0, k), min(view.keypoints.n_frames, common.n_frames + k))
    np.testing.assert_array_equal(common.xy[0, both - k], view.keypoints.xy[0, both])


def test_resample_to_other_rate_and_nan_not_bridged():
    t = np.arange(11) / 10.0
    xy = np.zeros((2, 11, 1, 2))
    xy[:, :, 0, 0] = 100 * t                             # 100 px/s along x
    xy[1, 5] = np.nan
    kp = Keypoints2D(xy, np.ones((2, 11, 1)), ("p",), 10.0, ("a", "b"))
    out = resample_to_common(kp, [0.0, 0.25], 10.0, target_rate_hz=40.0)
    assert out.rate_hz == 40.0 and out.t0_s == 0.0
    tb = out.times_s - 0.25                               # camera b's own clock
    expect = np.where((tb >= 0) & (tb <= 1.0), 100 * tb, np.nan)
    gap = (tb > 0.4) & (tb < 0.6)
    expect[gap] = np.nan
    np.testing.assert_allclose(out.xy[1, :, 0, 0], expect, atol=1e-9)
    assert np.isnan(out.confidence[1, gap, 0]).all()


def test_bad_inputs_name_the_camera(lab):
    _, drop, _, view = lab
    with pytest.raises(InvalidInput, match="cam1.*rate"):
        DropSync().fit(drop.keypoints, [RATE_HZ, 30.0])
    with pytest.raises(InvalidInput, match="cam0.*rate"):
        refine_offsets(view.keypoints, 25.0, [0.0, 0.0])
    empty = drop.keypoints.xy.copy()
    empty[1] = np.nan
    kp = Keypoints2D(empty, np.ones(empty.shape[:3]), ("ball",), RATE_HZ, ("cam0", "cam1"))
    with pytest.raises(InvalidInput, match="cam1.*valid frames"):
        DropSync().fit(kp, RATE_HZ)
    still = np.broadcast_to(drop.keypoints.xy[:, :1], drop.keypoints.xy.shape)
    kp = Keypoints2D(still, np.ones(still.shape[:3]), ("ball",), RATE_HZ, ("cam0", "cam1"))
    with pytest.raises(InvalidInput, match="cam0.*never falls"):
        DropSync().fit(kp, RATE_HZ)
    gone = view.keypoints.xy.copy()
    gone[1] = np.nan
    kp = Keypoints2D(gone, np.ones(gone.shape[:3]), view.keypoints.names, RATE_HZ,
                     ("cam0", "cam1"))
    with pytest.raises(InvalidInput, match="cam1"):
        refine_offsets(kp, RATE_HZ, [0.0, 0.0])
    with pytest.raises(InvalidInput, match="offsets_s"):
        resample_to_common(view.keypoints, [0.0], RATE_HZ)
    with pytest.raises(InvalidInput, match="cam1.*offsets_s"):
        resample_to_common(view.keypoints, [0.0, np.nan], RATE_HZ)


def test_cubic_resampling_is_exact_for_cubics_and_beats_linear():
    # a not-a-knot spline reproduces a cubic exactly; linear interpolation errs by up
    # to h² max|f''| / 8 between samples
    rate = 50.0
    t = np.arange(40) / rate

    def f(s):
        return 300 * s ** 3 - 80 * s ** 2 + 20 * s + 5

    xy = np.zeros((2, 40, 1, 2))
    xy[0, :, 0, 0] = f(t)
    xy[1, :, 0, 0] = f(t + 0.37 / rate)              # camera 1 starts 0.37 frame later
    xy[1, 17:19, 0, :] = np.nan                       # a gap: not bridged
    kp = Keypoints2D(xy, np.ones((2, 40, 1)), ("p",), rate, ("a", "b"))
    common = resample_to_common(kp, [0.0, 0.37 / rate], rate)
    lin = resample_to_common(kp, [0.0, 0.37 / rate], rate, method="linear")
    s = common.t0_s + np.arange(common.n_frames) / rate
    err = np.abs(common.xy[1, :, 0, 0] - f(s))
    ok = np.isfinite(err)
    assert ok.sum() > 30 and err[ok].max() < 1e-9
    assert np.isnan(common.xy[1, np.abs(s - 17.5 / rate) < 0.6 / rate, 0, 0]).all()
    lin_err = np.nanmax(np.abs(lin.xy[1, :, 0, 0] - f(s)))
    assert lin_err > 1e-3
    with pytest.raises(InvalidInput, match="cubic"):
        resample_to_common(kp, [0.0, 0.0], rate, method="spline")
