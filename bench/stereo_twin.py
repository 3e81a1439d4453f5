"""Seed 002's stereo lab on the twin, end to end, against truth.

Part 1 — calibration and capture with the seed's set-up (two 640×480 webcams, f ≈ 700 px,
3 m from the walkway, 0.5 m apart, 50 fps, 0.3 px marker noise, 1 % dropped frames, body
occlusion, start offsets ≤ 0.5 s): ``gaitscope calibrate`` on rendered board and rod
images (12 intrinsic views per camera, 10 synchronised board placements, the rod on the
floor), then ``gaitscope mocap`` on the marker tracks with the dropped object.  Printed:
focal-length error, reprojection errors, rod scale check, sync error, gravity, and the
sagittal angles (after the zero-lag 6 Hz Butterworth) against the twin's true angles.

Part 2 — marker accuracy by rig: the seed's pair, a 4-camera 90° arc (VGA, 3 m) and a
6-camera 120° arc (1280×960, f = 1400 px, 2.5 m).  Marker RMSE against the true
trajectories (the walk evaluated at each frame's time by cubic splines), overall and by
the number of cameras that saw the point, with the dropped-object sync.

Run: ``.venv/bin/python bench/stereo_twin.py``
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gaitscope import io
from gaitscope.camera.rig import calibrate_folder
from gaitscope.pipelines.mocap import reconstruct, run_mocap
from gaitscope.sim.cameras import smooth_at
from gaitscope.sim.scenes import stereo_lab, write_scene

RIGS = {
    "seed 002 pair: 2 × VGA, 3 m, 0.5 m baseline": (2, {}),
    "4 × VGA, 3 m, 90° arc": (4, {}),
    "6 × 1280×960 (f 1400 px), 2.5 m, 120° arc": (6, dict(distance_m=2.5,
                                                          image_size=(1280, 960),
                                                          focal_px=1400.0, arc_deg=120.0)),
}


def part1(seeds: range) -> None:
    rows = []
    t0 = time.perf_counter()
    for seed in seeds:
        scene = stereo_lab(seed=seed, duration_s=4.0, calibration_views=12,
                           extrinsic_views=10)
        with tempfile.TemporaryDirectory() as tmp:
            write_scene(scene, tmp)
            cal = calibrate_folder(Path(tmp) / "calibration")
            tracks, drop = io.read(Path(tmp) / "markers.npz"), io.read(Path(tmp) / "drop.npz")
        truth_rig = scene.sensors["rig"]
        focal = max(abs(c.K[i, i] / t.K[i, i] - 1) for c, t in zip(cal.rig, truth_rig,
                                                                    strict=True)
                    for i in (0, 1))
        intr = max(cal.intrinsics[c.name].rms_px_ for c in cal.rig)
        r = run_mocap(tracks, cal.rig, drop=drop, subject=scene.trial.subject)
        true_off = scene.sensors["markers"].offsets_s
        sync = np.abs(r.offsets_s - (true_off - true_off[0])).max()
        est, truth = r.analysis.trial.angles, scene.trial.angles
        t = est.times_s - r.quality["clock_shift_s"] + true_off[0]
        ang = {}
        for name in ("hip_flexion", "knee_flexion", "ankle_dorsiflexion"):
            for side in "lr":
                d = est[f"{name}_{side}"] - np.interp(t, truth.times_s,
                                                      truth[f"{name}_{side}"])
                if np.isfinite(d).sum() > 20:
                    ang.setdefault(name, []).append(
                        (np.sqrt(np.nanmean(d ** 2)),
                         np.sqrt(np.nanmean((d - np.nanmean(d)) ** 2))))
        rows.append((focal * 100, intr, cal.extrinsics.rms_px_,
                     abs(1 / cal.rod["scale_ratio"] - 1) * 100, sync * 1e3,
                     np.linalg.norm(r.gravity_m_s2), r.quality["reprojection_px_median"], ang))
    a = np.array([row[:7] for row in rows])
    print(f"Part 1 — seed 002 pair, calibrate + mocap on {len(rows)} walks "
          f"({time.perf_counter() - t0:.1f} s)")
    print(f"  focal length error max {a[:, 0].max():.3f} %; intrinsic reprojection max "
          f"{a[:, 1].max():.3f} px; extrinsic (bundle-adjusted) max {a[:, 2].max():.3f} px")
    print(f"  rod length vs board scale max {a[:, 3].max():.3f} %; sync error max "
          f"{a[:, 4].max():.2f} ms; gravity {a[:, 5].min():.3f}–{a[:, 5].max():.3f} m/s²; "
          f"marker reprojection median {a[:, 6].mean():.2f} px")
    print("  sagittal angles after 6 Hz filtering vs the twin's truth (worst walk, visible "
          "leg; RMSE / offset-free RMSE, °):")
    for name in ("hip_flexion", "knee_flexion", "ankle_dorsiflexion"):
        vals = np.array([v for row in rows for v in row[7].get(name, [])])
        note = "  (thigh from vertical: no pelvis seen from one side)" \
            if name == "hip_flexion" else ""
        print(f"    {name:<20} {vals[:, 0].max():5.2f} / {vals[:, 1].max():4.2f}{note}")


def part2(seeds: range) -> None:
    print("Part 2 — marker RMSE by rig (dropped-object sync, 0.3 px noise, "
          f"{len(seeds)} walks each)")
    for label, (n, opts) in RIGS.items():
        errs, by, seen, sync = [], {}, [], []
        for seed in seeds:
            sc = stereo_lab(seed=seed, n_cameras=n, duration_s=4.0, rig_options=opts)
            view, drop = sc.sensors["markers"], sc.sensors["drop"]
            trial, offsets, tri = reconstruct(view.keypoints, sc.sensors["rig"],
                                              drop=drop.keypoints)
            m = trial.motion
            tp = smooth_at(sc.trial.motion.select(m.names), m.times_s + view.offsets_s[0])
            e = np.linalg.norm(m.positions - tp, axis=-1) * 1e3
            errs.append(e[np.isfinite(e)])
            seen.append(np.isfinite(e).mean() * 100)
            sync.append(np.abs(offsets - (view.offsets_s - view.offsets_s[0])).max() * 1e3)
            for k, sel in (("2", tri.n_cameras == 2), ("3", tri.n_cameras == 3),
                           ("≥4", tri.n_cameras >= 4)):
                by.setdefault(k, []).append(e[sel & np.isfinite(e)])
        e = np.concatenate(errs)
        parts = ", ".join(f"{k} cameras {np.sqrt(np.mean(np.concatenate(v) ** 2)):.2f}"
                          for k, v in by.items() if sum(len(x) for x in v))
        print(f"  {label}: RMSE {np.sqrt(np.mean(e ** 2)):.2f} mm (median "
              f"{np.median(e):.2f}); by cameras: {parts} mm; {np.mean(seen):.0f} % of "
              f"marker-frames seen; sync error max {max(sync):.2f} ms")


def main() -> int:
    part1(range(3))
    part2(range(3))
    return 0


if __name__ == "__main__":
    sys.exit(main())
