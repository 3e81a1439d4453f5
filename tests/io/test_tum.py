"""The TUM camera-pose table: gaitscope's poses.txt, written and read back."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gaitscope.errors import InvalidInput
from gaitscope.io.tum import read_tum_poses, write_tum_poses


def test_poses_file_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    R = Rotation.random(4, random_state=1).as_matrix()
    t = rng.normal(size=(4, 3))
    write_tum_poses(tmp_path / "poses.txt", R, t)
    R2, t2 = read_tum_poses(tmp_path / "poses.txt", 4)
    np.testing.assert_allclose(R2, R, atol=1e-8)
    np.testing.assert_allclose(t2, t, atol=1e-8)
    with pytest.raises(InvalidInput, match="4 poses for 5 frames"):
        read_tum_poses(tmp_path / "poses.txt", 5)
    (tmp_path / "bad.txt").write_text("0 1 2 3 0 0 0 2\n")
    with pytest.raises(InvalidInput, match="unit length"):
        read_tum_poses(tmp_path / "bad.txt", 1)
