"""Seed 002's stereo lab on the twin: synchronise, triangulate, filter — against truth.

The twin's subject walks past 2 (baseline 0.5 m) or 4 (90° arc) cameras 3 m from the
walkway, 640×480, f ≈ 700 px, 50 fps, 0.3 px marker noise, 1 % dropped frames, body
occlusion and unknown start offsets (≤ 0.5 s).  Printed: the sync error of the
dropped-object method, marker RMSE against the true trajectories (raw, and after the
zero-lag 6 Hz Butterworth), the share of marker-frames reconstructed, and the median
reprojection error.

Run: ``.venv/bin/python bench/stereo_twin.py``
"""

from __future__ import annotations

import sys
import time

import numpy as np

from gaitscope.data._timeseries import resample_linear
from gaitscope.filters import butterworth
from gaitscope.pipelines.stereo import reconstruct
from gaitscope.sim.scenes import stereo_lab


def main() -> int:
    for ncam in (2, 4):
        rows = []
        t0 = time.perf_counter()
        for seed in range(3):
            sc = stereo_lab(seed=seed, n_cameras=ncam, duration_s=4.0)
            view, drop = sc.sensors["markers"], sc.sensors["drop"]
            r = reconstruct(view.keypoints, sc.sensors["rig"], drop=drop.keypoints)
            true_rel = view.offsets_s - view.offsets_s[0]
            m, truth = r.trial.motion, sc.trial.motion
            names = [n for n in m.names if n in truth]
            tp = resample_linear(truth.select(names).positions, truth.times_s,
                                 m.times_s + view.offsets_s[0])
            raw = np.linalg.norm(m.select(names).positions - tp, axis=-1)
            smooth = np.linalg.norm(butterworth(m.select(names), cutoff_hz=6.0).positions - tp,
                                    axis=-1)
            rows.append((np.abs(r.offsets_s - true_rel)[1:].max() * 1e3,
                         np.sqrt(np.nanmean(raw ** 2)) * 1e3,
                         np.sqrt(np.nanmean(smooth ** 2)) * 1e3,
                         np.isfinite(raw).mean() * 100, np.nanmedian(r.reprojection_px)))
        a = np.array(rows)
        layout = "0.5 m baseline" if ncam == 2 else "90° arc"
        print(f"{ncam} cameras, 3 m, {layout} (3 walks, {time.perf_counter() - t0:.1f} s): "
              f"sync error max {a[:, 0].max():.2f} ms; "
              f"marker RMSE {a[:, 1].mean():.1f} mm raw, {a[:, 2].mean():.1f} mm filtered; "
              f"{a[:, 3].mean():.0f} % of marker-frames seen; reprojection {a[:, 4].mean():.2f} px")
    return 0


if __name__ == "__main__":
    sys.exit(main())
