"""RGBDCapture: the stream with the camera's pose between lifting and the Kalman filter."""

import numpy as np

from gaitscope.rgbd.capture import RGBDCapture, floor_frame
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.scenes import rgbd_robot


def exact_keypoints(seq):
    """The twin's exact BODY_25 keypoints of an RGB-D sequence, and its colour camera."""
    cam = seq.camera.camera((np.eye(3), np.zeros(3)))
    kp, _ = detect_keypoints(seq.joints, cam, model="body25", rng=np.random.default_rng(0),
                             noise_frac=0.0, dropout_fraction=0.0, swap_fraction=0.0)
    return kp, cam


def test_floor_frame_takes_the_plane_to_z0():
    n = np.array([0.1, -0.9, 0.2])
    n /= np.linalg.norm(n)
    d = 0.7
    R, t = floor_frame(n, d)
    on_plane = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, -0.2, 0.5]])
    on_plane -= (on_plane @ n + d)[:, None] * n                 # project onto n·x + d = 0
    np.testing.assert_allclose((on_plane @ R.T + t)[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(R @ n, [0, 0, 1], atol=1e-12)


def test_capture_decodes_each_depth_frame_once(monkeypatch):
    from gaitscope.io.depth import decode_depth_rgb8, encode_depth_rgb8
    from gaitscope.rgbd import stream

    seq = rgbd_robot(seed=0, moving=False, n_frames=3, image_size=(320, 240)).sensors["rgbd"]
    kp, cam = exact_keypoints(seq)
    mm = np.rint(np.nan_to_num(seq.depth_m, nan=0.0) * 1000).astype(np.uint16)
    calls = []

    def counted(img, **kw):
        calls.append(1)
        return decode_depth_rgb8(img, **kw)

    monkeypatch.setattr(stream, "decode_depth_rgb8", counted)
    cap = RGBDCapture(cam, kp.names).reset()
    ref = RGBDCapture(cam, kp.names).reset()
    for i in range(len(seq)):
        f = cap.process(seq.color[i], encode_depth_rgb8(mm[i]), (kp.xy[0, i], kp.confidence[0, i]))
        g = ref.process(seq.color[i], mm[i], (kp.xy[0, i], kp.confidence[0, i]))
        np.testing.assert_allclose(f.raw_m, g.raw_m, atol=1e-9, equal_nan=True)
        np.testing.assert_allclose(f.camera_R, g.camera_R, atol=1e-12)
    assert len(calls) == len(seq)                       # one decode per frame
