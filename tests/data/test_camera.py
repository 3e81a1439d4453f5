"""Camera model: projection against OpenCV and a hand computation; undistortion inverse."""

import cv2
import numpy as np
import pytest

from gaitscope import Camera, CameraRig
from gaitscope.errors import InvalidInput

K = np.array([[800.0, 0.5, 320.0], [0.0, 790.0, 240.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.2, 0.1, 0.001, -0.002, 0.01])


def _camera(name="c0", rvec=(0.1, -0.2, 0.05), t=(0.1, 0.0, 2.0)):
    return Camera.from_rvec(name, (640, 480), K, DIST, np.array(rvec), np.array(t))


def test_project_matches_opencv():
    K0 = K.copy()
    K0[0, 1] = 0.0  # OpenCV's projectPoints ignores skew
    cam = Camera.from_rvec("c0", (640, 480), K0, DIST, np.array([0.1, -0.2, 0.05]),
                           np.array([0.1, 0.0, 2.0]))
    pts = np.random.default_rng(0).uniform(-0.5, 0.5, size=(50, 3))
    ours = cam.project(pts)
    ref, _ = cv2.projectPoints(pts, cam.rvec, cam.t, K0, DIST)
    np.testing.assert_allclose(ours, ref.reshape(-1, 2), atol=1e-9)


def test_project_single_point_by_hand_and_behind_camera_is_nan():
    cam = Camera("c", (640, 480), K, DIST, np.eye(3), np.zeros(3))
    x, y = 0.1 / 2.0, -0.05 / 2.0
    r2 = x * x + y * y
    k1, k2, p1, p2, k3 = DIST
    rad = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    u, v = 800 * xd + 0.5 * yd + 320, 790 * yd + 240
    np.testing.assert_allclose(cam.project(np.array([0.1, -0.05, 2.0])), [u, v], atol=1e-9)
    assert np.isnan(cam.project(np.array([0.0, 0.0, -1.0]))).all()
    assert np.isnan(cam.project(np.array([np.nan, 0.0, 1.0]))).all()


def test_undistort_inverts_project():
    cam = _camera()
    pts = np.random.default_rng(1).uniform(-0.4, 0.4, size=(30, 3))
    uv = cam.project(pts)
    pc = cam.to_camera(pts)
    np.testing.assert_allclose(cam.undistort_points(uv), pc[:, :2] / pc[:, 2:], atol=1e-9)
    ideal = cam.undistort_points(uv, normalised=False)
    P_uv = (cam.P @ np.c_[pts, np.ones(len(pts))].T).T
    np.testing.assert_allclose(ideal, P_uv[:, :2] / P_uv[:, 2:], atol=1e-6)
    uv[3] = np.nan
    assert np.isnan(cam.undistort_points(uv)[3]).all()


def test_center_and_rig():
    cam = _camera()
    np.testing.assert_allclose(cam.to_camera(cam.center), 0, atol=1e-12)
    rig = CameraRig((cam, _camera("c1", t=(-0.4, 0, 2))))
    assert rig.names == ("c0", "c1") and rig["c1"].name == "c1"
    assert rig.project(np.zeros((4, 3))).shape == (2, 4, 2)
    with pytest.raises(InvalidInput, match="unique"):
        CameraRig((cam, cam))


@pytest.mark.parametrize("field,kwargs", [
    ("K", dict(K=np.eye(3) * [1, 1, 2])),
    ("R", dict(R=np.diag([1.0, 1.0, -1.0]))),
    ("size", dict(size=(640.5, 480))),
    ("dist", dict(dist=np.zeros(3))),
])
def test_camera_rejects_bad_parameters(field, kwargs):
    args = dict(name="c", size=(640, 480), K=K, dist=DIST, R=np.eye(3), t=np.zeros(3))
    args.update(kwargs)
    with pytest.raises(InvalidInput) as err:
        Camera(**args)
    assert err.value.field == field
