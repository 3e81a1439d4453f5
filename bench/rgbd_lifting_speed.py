"""Speed of seed 001's per-frame RGB-D chain on one core, 640×480 (goal ≥ 300 fps).

Stages: depth filtering (hole filling + bilateral + gated 5-frame moving average, on
the whole frame and on the keypoints' bounding box as :class:`RGBDStream` does),
lifting of 17 COCO keypoints (robust window sample + back-projection) and the
per-joint Kalman filter.  The twin (:func:`gaitscope.sim.scenes.rgbd_robot`) provides
the frames; the peer of each stage is the whole chain measured in the same run.

Run: ``python bench/rgbd_lifting_speed.py`` (pins itself to CPU 0).
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from gaitscope.rgbd.depth import DepthFilter  # noqa: E402
from gaitscope.rgbd.lift import DepthLifter  # noqa: E402
from gaitscope.rgbd.stream import RGBDStream  # noqa: E402
from gaitscope.rgbd.tracking import JointTracker  # noqa: E402
from gaitscope.sim.detector import detect_keypoints  # noqa: E402
from gaitscope.sim.scenes import rgbd_robot  # noqa: E402


def _per_frame_ms(fn, n: int, repeats: int = 5) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(n):
            fn(i)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e3


def main(n_frames: int = 20) -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})
    cv2.setNumThreads(1)
    seq = rgbd_robot(seed=0, moving=True, n_frames=n_frames).sensors["rgbd"]
    cam = seq.camera.camera((np.eye(3), np.zeros(3)))
    kp, _ = detect_keypoints(seq.joints, cam, model="coco17", rng=np.random.default_rng(0))
    xy, conf = kp.xy[0], kp.confidence[0]
    depth = seq.depth_m
    n = len(seq)

    filt = DepthFilter().reset()
    t_full = _per_frame_ms(lambda i: filt.apply(depth[i]), n)
    rois = []
    for i in range(n):
        ok = np.isfinite(xy[i]).all(axis=1)
        lo, hi = xy[i][ok].min(axis=0) - 24, xy[i][ok].max(axis=0) + 25
        rois.append((max(lo[0], 0), max(lo[1], 0), min(hi[0], 640), min(hi[1], 480)))
    filt = DepthFilter().reset()
    t_roi = _per_frame_ms(lambda i: filt.apply(depth[i], roi=rois[i]), n)
    area = np.mean([(r[2] - r[0]) * (r[3] - r[1]) for r in rois]) / (640 * 480)
    filtered = [DepthFilter().reset().apply(depth[i]) for i in range(n)]
    lifter = DepthLifter()
    off = lifter.offsets(kp.names)
    t_lift = _per_frame_ms(lambda i: lifter.lift_frame(xy[i], conf[i], filtered[i], cam,
                                                       offsets_m=off), n)
    lifted = [lifter.lift_frame(xy[i], conf[i], filtered[i], cam, offsets_m=off)
              for i in range(n)]
    tracker = JointTracker().reset(kp.n_points, 30.0)
    t_kf = _per_frame_ms(lambda i: tracker.update(lifted[i][0], lifted[i][1]), n)

    stream = RGBDStream(cam, names=kp.names)
    frames = [(seq.color[i], depth[i], (xy[i], conf[i])) for i in range(n)]
    lat = []
    for _ in range(5):
        lat += [r.latency_ms for r in stream.run(frames)]
    stream_full = RGBDStream(cam, names=kp.names, roi_margin_px=None)
    lat_full = []
    for _ in range(3):
        lat_full += [r.latency_ms for r in stream_full.run(frames)]

    print(f"one core, {depth.shape[2]}×{depth.shape[1]}, {n} frames, {kp.n_points} keypoints")
    print(f"  depth filter, whole frame : {t_full:6.3f} ms  {1e3 / t_full:7.0f} fps")
    print(f"  depth filter, keypoint ROI: {t_roi:6.3f} ms  {1e3 / t_roi:7.0f} fps"
          f"  (ROI = {area:.0%} of the frame)")
    print(f"  lifting                   : {t_lift:6.3f} ms  {1e3 / t_lift:7.0f} fps")
    print(f"  Kalman filter             : {t_kf:6.3f} ms  {1e3 / t_kf:7.0f} fps")
    total = t_roi + t_lift + t_kf
    print(f"  sum of stages (ROI)       : {total:6.3f} ms  {1e3 / total:7.0f} fps")
    med, med_full = np.median(lat), np.median(lat_full)
    print(f"  RGBDStream.process (ROI)  : median {med:6.3f} ms  {1e3 / med:7.0f} fps, "
          f"p95 {np.percentile(lat, 95):.3f} ms")
    print(f"  RGBDStream.process (full) : median {med_full:6.3f} ms  {1e3 / med_full:7.0f} fps"
          f"  (ROI speed-up ×{med_full / med:.1f})")
    print(f"  goal 300 fps: {'met' if 1e3 / med >= 300 else 'not met'} by the ROI stream")


if __name__ == "__main__":
    main()
