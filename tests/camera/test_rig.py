"""The rig calibration's corner order (the whole calibration is tested on the twin's lab,
tests/pipelines/test_mocap.py)."""

import numpy as np

from gaitscope.camera.rig import _canonical


def test_canonical_corner_order_undoes_a_180_degree_flip():
    j, i = np.mgrid[0:6, 0:9]
    corners = np.stack([100 + 10 * i.ravel(), 50 + 10 * j.ravel()], -1).astype(float)
    np.testing.assert_array_equal(_canonical(corners[::-1], 9), corners)
    np.testing.assert_array_equal(_canonical(corners, 9), corners)
