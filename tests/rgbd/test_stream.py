"""Streaming RGB-D processor: depth filter → lift → Kalman, frame by frame."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.io.depth import encode_depth_rgb8
from gaitscope.rgbd.depth import DepthFilter, filter_depth
from gaitscope.rgbd.lift import DepthLifter
from gaitscope.rgbd.stream import RGBDStream, results_to_motion
from gaitscope.rgbd.tracking import JointTracker


@pytest.fixture(scope="module")
def twin():
    from gaitscope.sim.detector import detect_keypoints
    from gaitscope.sim.scenes import rgbd_robot

    seq = rgbd_robot(seed=3, moving=True, n_frames=24, image_size=(320, 240)).sensors["rgbd"]
    cam = seq.camera.camera((np.eye(3), np.zeros(3)))
    kp, _ = detect_keypoints(seq.joints, cam, model="coco17", rng=np.random.default_rng(3))
    return seq, cam, kp


def _frames(seq, kp, depth=None):
    d = seq.depth_m if depth is None else depth
    return [(seq.color[i], d[i], (kp.xy[0, i], kp.confidence[0, i])) for i in range(len(seq))]


def test_stream_without_roi_and_kalman_equals_the_batch_stages(twin):
    seq, cam, kp = twin
    stream = RGBDStream(cam, names=kp.names, kalman=False, roi_margin_px=None)
    results = list(stream.run(_frames(seq, kp)))
    batch = DepthLifter().lift(kp, filter_depth(seq.depth_m), cam)
    got = results_to_motion(results, seq.rate_hz, raw=True)
    np.testing.assert_allclose(got.positions, batch.motion_.positions, atol=1e-9,
                               equal_nan=True)
    assert got.frame == "camera" and got.names == kp.names
    np.testing.assert_array_equal(np.stack([r.confidence for r in results]),
                                  batch.confidence_)


def test_stream_with_kalman_equals_the_online_tracker(twin):
    seq, cam, kp = twin
    stream = RGBDStream(cam, names=kp.names, roi_margin_px=None)
    results = list(stream.run(_frames(seq, kp)))
    batch = DepthLifter().lift(kp, filter_depth(seq.depth_m), cam)
    tr = JointTracker().reset(kp.n_points, seq.rate_hz)
    expected = np.stack([tr.update(batch.motion_.positions[i], batch.confidence_[i])
                         for i in range(len(seq))])
    np.testing.assert_allclose(results_to_motion(results, seq.rate_hz).positions, expected,
                               atol=1e-9, equal_nan=True)
    assert [r.index for r in results] == list(range(len(seq)))
    assert results[3].t_s == pytest.approx(3 / seq.rate_hz)


def test_roi_filtering_changes_the_lifted_joints_little(twin):
    seq, cam, kp = twin
    full = results_to_motion(RGBDStream(cam, names=kp.names, kalman=False,
                                        roi_margin_px=None).run(_frames(seq, kp)),
                             seq.rate_hz, raw=True).positions
    roi = results_to_motion(RGBDStream(cam, names=kp.names, kalman=False).run(
        _frames(seq, kp)), seq.rate_hz, raw=True).positions
    d = np.linalg.norm(full - roi, axis=-1)
    assert np.array_equal(np.isnan(d), np.isnan(full).any(axis=-1))
    # the ROI holds every window; only the temporal buffer's older frames can differ
    # measured: 95th percentile 0, largest 4.7 mm
    assert np.nanpercentile(d, 95) < 0.001 and np.nanmax(d) < 0.01


def test_uint16_and_streamed_8bit_depth_give_the_same_joints(twin):
    seq, cam, kp = twin
    mm = np.rint(np.nan_to_num(seq.depth_m, nan=0.0) * 1000).astype(np.uint16)
    as_m = np.where(mm > 0, mm / 1000.0, np.nan)
    ref = [r.joints for r in RGBDStream(cam, names=kp.names).run(_frames(seq, kp, as_m))]
    u16 = [r.joints for r in RGBDStream(cam, names=kp.names).run(_frames(seq, kp, mm))]
    rgb8 = [r.joints for r in RGBDStream(cam, names=kp.names).run(
        _frames(seq, kp, np.stack([encode_depth_rgb8(x) for x in mm])))]
    np.testing.assert_allclose(u16, ref, atol=1e-6, equal_nan=True)
    np.testing.assert_allclose(rgb8, ref, atol=1e-6, equal_nan=True)


def test_stream_hands_back_the_decoded_depth_frame(twin):
    seq, cam, kp = twin
    mm = np.rint(np.nan_to_num(seq.depth_m[0], nan=0.0) * 1000).astype(np.uint16)
    as_m = np.where(mm > 0, mm / 1000.0, np.nan)
    stream = RGBDStream(cam, names=kp.names).reset()
    assert stream.depth_frame_m_ is None
    for depth in (mm, encode_depth_rgb8(mm)):
        stream.process(None, depth, (kp.xy[0, 0], kp.confidence[0, 0]))
        # the raw frame in metres (1 mm units, NaN at 0), not the filtered one
        np.testing.assert_allclose(stream.depth_frame_m_, as_m, atol=1e-6, equal_nan=True)
    stream.process(None, seq.depth_m[1], (kp.xy[0, 1], kp.confidence[0, 1]))
    assert stream.depth_frame_m_ is seq.depth_m[1] or np.shares_memory(stream.depth_frame_m_,
                                                                          seq.depth_m[1])


def test_accuracy_latency_and_keypoints2d_frames(twin):
    seq, cam, kp = twin
    stream = RGBDStream(cam, depth_filter=DepthFilter(window_frames=3))
    one = [replace(kp, xy=kp.xy[:, i:i + 1], confidence=kp.confidence[:, i:i + 1])
           for i in range(len(seq))]
    results = list(stream.run((seq.color[i], seq.depth_m[i], one[i], seq.body_mask[i])
                              for i in range(len(seq))))
    assert results[0].names == kp.names
    lat = np.array([r.latency_ms for r in results])
    assert np.all(np.isfinite(lat) & (lat > 0))
    truth = seq.joints.select(kp.names).positions
    e = np.linalg.norm(results_to_motion(results, seq.rate_hz).positions - truth, axis=-1)
    # measured (seed 3, 24 frames, with the body mask): median 44 mm, p95 128 mm
    assert np.nanmedian(e) < 0.06


def test_bad_frames(twin):
    seq, cam, kp = twin
    stream = RGBDStream(cam)
    with pytest.raises(InvalidInput):       # no names for (xy, confidence)
        stream.process(None, seq.depth_m[0], (kp.xy[0, 0], kp.confidence[0, 0]))
    stream = RGBDStream(cam, names=kp.names)
    with pytest.raises(InvalidInput):
        stream.process(None, seq.depth_m[0], (kp.xy[0, 0, :3], kp.confidence[0, 0, :3]))
    with pytest.raises(InvalidInput):
        stream.process(None, np.zeros((240, 320), np.int32),
                       (kp.xy[0, 0], kp.confidence[0, 0]))
    with pytest.raises(InvalidInput):
        list(stream.run([(None, seq.depth_m[0])]))
