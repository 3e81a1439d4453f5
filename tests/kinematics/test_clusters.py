"""Rigid clusters: the fitted pose of a moved cluster, markers rebuilt from a static."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gaitscope.data import Motion
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.clusters import rebuild_markers, rigid_fit

CLUSTER = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.02], [0.0, 0.08, -0.01], [0.05, 0.04, 0.1]])
KNEE = np.array([0.02, -0.06, -0.3])                       # carried by the cluster


def _moved(n: int = 50, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    R = Rotation.random(n, random_state=rng).as_matrix()
    t = rng.normal(size=(n, 3))
    return R, t


def test_rigid_fit_recovers_the_pose_with_a_marker_unseen():
    R, t = _moved()
    cur = np.einsum("fij,kj->fki", R, CLUSTER) + t[:, None]
    cur[::3, 1] = np.nan                                    # 3 of 4 seen in a third
    cur[5, :2] = np.nan                                     # 2 of 4: no pose
    R_fit, t_fit = rigid_fit(CLUSTER, cur)
    ok = np.ones(len(R), bool)
    ok[5] = False
    np.testing.assert_allclose(R_fit[ok], R[ok], atol=1e-9)
    np.testing.assert_allclose(t_fit[ok], t[ok], atol=1e-9)
    assert np.isnan(R_fit[5]).all() and np.isnan(t_fit[5]).all()
    assert np.allclose(np.linalg.det(R_fit[ok]), 1.0)       # rotations, no reflections


def test_markers_off_after_the_static_are_rebuilt_exactly():
    names = ("c1", "c2", "c3", "c4")
    static = Motion(np.tile(np.vstack([CLUSTER, KNEE]), (10, 1, 1)), (*names, "knee"), 100.0)
    R, t = _moved()
    walk = Motion(np.einsum("fij,kj->fki", R, CLUSTER) + t[:, None], names, 100.0)
    out, rebuilt = rebuild_markers(static, walk, {"thigh_l": names}, {"knee": "thigh_l"})
    assert rebuilt == {"knee": "thigh_l"}
    np.testing.assert_allclose(out["knee"], np.einsum("fij,j->fi", R, KNEE) + t, atol=1e-9)
    # a marker the walk sees is kept; one the static lacks is not made up
    again, none = rebuild_markers(static, out, {"thigh_l": names}, {"knee": "thigh_l",
                                                                    "ankle": "thigh_l"})
    assert none == {} and "ankle" not in again


def test_a_cluster_of_two_is_refused():
    m = Motion(np.zeros((3, 2, 3)), ("a", "b"), 100.0)
    with pytest.raises(InvalidInput) as e:
        rebuild_markers(m, m, {"thigh_l": ("a", "b")}, {"knee": "thigh_l"}, source="w.trc")
    assert e.value.field == "clusters.thigh_l" and e.value.source == "w.trc"
