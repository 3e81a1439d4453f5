"""The digital twin's figures: cohort generation time, RGB-D render time, separability.

1. Time to generate the motion of seed 001's cohort (16 subjects × 6 patterns × 8
   repeats, 30 fps, diagonal walks; goal < 30 s).
2. Time to render one 640×480 RGB-D frame of the robot scene.
3. How separable the six patterns are with a simple baseline — a nearest-centroid
   classifier on per-trial means and ranges of the true joint angles, standardised,
   under leave-one-subject-out (LOSO) and an intra-subject split — printed next to
   seed 001's 61.6 % LOSO (its best method, Table III).  The twin must not be
   trivially separable.

Run: ``.venv/bin/python bench/twin.py``
"""

from __future__ import annotations

import sys
import time

import numpy as np

from gaitscope.sim.cohort import cohort
from gaitscope.sim.patterns import PATTERNS

FEATURES = ("hip_flexion", "hip_adduction", "hip_rotation", "knee_flexion",
            "ankle_dorsiflexion", "foot_progression", "ankle_inversion")


def features(trial) -> np.ndarray:
    a = trial.angles
    cols = []
    for name in FEATURES:
        for s in "lr":
            x = a[f"{name}_{s}"]
            cols += [x.mean(), np.ptp(x)]
    return np.array(cols)


def nearest_centroid(Xtr, ytr, Xte) -> np.ndarray:
    mu, sd = Xtr.mean(0), Xtr.std(0) + 1e-9
    Ztr, Zte = (Xtr - mu) / sd, (Xte - mu) / sd
    classes = np.unique(ytr)
    cent = np.stack([Ztr[ytr == c].mean(0) for c in classes])
    d = ((Zte[:, None, :] - cent[None]) ** 2).sum(-1)
    return classes[d.argmin(1)]


def main() -> int:
    t0 = time.perf_counter()
    items = list(cohort(16, PATTERNS, 8, seed=0))
    gen_s = time.perf_counter() - t0
    n_frames = sum(i.trial.motion.n_frames for i in items)
    print(f"cohort motion 16 × 6 × 8 = {len(items)} trials, {n_frames} frames: "
          f"{gen_s:.1f} s (goal < 30 s; {gen_s / len(items) * 1e3:.1f} ms/trial)")

    from gaitscope.sim.scenes import rgbd_robot

    rgbd_robot(seed=0, n_frames=1)  # builds and caches the room textures
    t0 = time.perf_counter()
    scene = rgbd_robot(seed=0, n_frames=10)
    per_frame = (time.perf_counter() - t0) / len(scene.sensors["rgbd"])
    print(f"RGB-D robot scene 640×480 (colour + depth + noise + truth): "
          f"{per_frame * 1e3:.0f} ms/frame (10 frames, incl. the walk and robot path)")

    X = np.stack([features(i.trial) for i in items])
    y = np.array([PATTERNS.index(i.pattern) for i in items])
    subj = np.array([i.subject for i in items])
    rep = np.array([i.repeat for i in items])
    loso = []
    for s in np.unique(subj):
        test = subj == s
        loso.append((nearest_centroid(X[~test], y[~test], X[test]) == y[test]).mean())
    intra = []
    rng = np.random.default_rng(0)
    for _ in range(20):
        half = rng.permutation(8)[:4]
        test = np.isin(rep, half)
        intra.append((nearest_centroid(X[~test], y[~test], X[test]) == y[test]).mean())
    print("nearest-centroid baseline on true-angle summaries (6 classes, chance 16.7 %):")
    print(f"  LOSO          {np.mean(loso) * 100:5.1f} ± {np.std(loso) * 100:4.1f} %   "
          f"(seed 001 best: 61.6 %)")
    print(f"  intra-subject {np.mean(intra) * 100:5.1f} ± {np.std(intra) * 100:4.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
