"""The stereo set-up end to end on the twin: sync, triangulate, against the truth."""

import numpy as np
import pytest

from gaitscope.data.timeseries import resample_linear
from gaitscope.errors import InvalidInput
from gaitscope.pipelines.stereo import reconstruct
from gaitscope.sim.scenes import stereo_lab


def _errors(scene, result):
    view = scene.sensors["markers"]
    m, truth = result.trial.motion, scene.trial.motion
    names = [n for n in m.names if n in truth]
    tp = resample_linear(truth.select(names).positions, truth.times_s,
                         m.times_s + view.offsets_s[0])
    return np.linalg.norm(m.select(names).positions - tp, axis=-1)


@pytest.mark.parametrize("n_cameras,rmse_mm", [(2, 14.0), (4, 4.0)])
def test_reconstruction_against_truth(n_cameras, rmse_mm):
    # 3 m from the walkway, 0.5 m baseline (2) or a 90° arc (4), 0.3 px noise: the depth
    # error of a pair is z²·√2σ/(f·b) ≈ 11 mm; measured 10.3 mm (2) and 2.7 mm (4)
    scene = stereo_lab(seed=1, n_cameras=n_cameras, duration_s=3.0)
    view, drop = scene.sensors["markers"], scene.sensors["drop"]
    result = reconstruct(view.keypoints, scene.sensors["rig"], drop=drop.keypoints)
    true_rel = view.offsets_s - view.offsets_s[0]
    assert np.abs(result.offsets_s - true_rel).max() < 0.002      # sync within 2 ms
    err = _errors(scene, result)
    assert np.isfinite(err).mean() > 0.15                           # the walk passes by
    assert np.sqrt(np.nanmean(err ** 2)) * 1e3 < rmse_mm


def test_camera_count_mismatch_is_named():
    scene = stereo_lab(seed=0, n_cameras=2, duration_s=1.0)
    rig = scene.sensors["rig"]
    with pytest.raises(InvalidInput, match="rig"):
        reconstruct(scene.sensors["markers"].keypoints, rig.select([rig.names[0]]))
