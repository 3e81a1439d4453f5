"""The analysis core against the digital twin's ground truth.

For a small cohort (4 subjects × 6 patterns × 1 repeat, 100 Hz, diagonal walks), run
the analysis job on the twin's markers and compare with the truth:

- joint angles: RMSE of the Plug-in-Gait-style model (no static trial; the twin's
  idealised markers) and of the joint-centre sagittal angles, against the true
  angles that generated the walk;
- events: median absolute error of the refined Zeni detector against the twin's
  heel strikes and toe offs, and missed/false counts;
- spatiotemporal: speed and cadence errors.

Run: ``.venv/bin/python bench/analysis_twin.py``
"""

from __future__ import annotations

import sys
import time

import numpy as np

from gaitscope.gait.events import ZeniEvents, match_events
from gaitscope.gait.parameters import spatiotemporal
from gaitscope.kinematics.pig import PlugInGait
from gaitscope.kinematics.sagittal import clinical_sagittal_angles
from gaitscope.sim import PATTERNS, random_body, random_style, simulate_walk

ANGLES = ("hip_flexion", "knee_flexion", "ankle_dorsiflexion", "hip_adduction",
          "hip_rotation", "foot_progression")


def main() -> int:
    rng = np.random.default_rng(0)
    pig_err = {a: [] for a in ANGLES}
    jc_err = {a: [] for a in ("knee_flexion", "ankle_dorsiflexion")}
    hs, to, missed, false, speed, cadence = [], [], 0, 0, [], []
    t0 = time.perf_counter()
    n = 0
    for s in range(4):
        body = random_body(rng, subject_id=f"S{s}")
        style = random_style(rng, "normal")
        for pattern in PATTERNS:
            trial = simulate_walk(body, pattern, style, duration_s=6.0, rate_hz=100.0,
                                  heading_rad=float(np.arctan2(2, 3)), rng=rng,
                                  start_phase=float(rng.uniform()))
            n += 1
            truth = trial.angles
            ours = PlugInGait().angles(trial)
            for a in ANGLES:
                for side in "lr":
                    d = ours[f"{a}_{side}"] - truth[f"{a}_{side}"]
                    pig_err[a].append(np.sqrt(np.nanmean((d - np.nanmean(d)) ** 2)))
            jc = clinical_sagittal_angles(trial.motion)
            for a in jc_err:
                for side in "lr":
                    d = jc[f"{a}_{side}"] - truth[f"{a}_{side}"]
                    jc_err[a].append(np.sqrt(np.nanmean(d ** 2)))
            ev = ZeniEvents().detect(trial).events_
            m = trial.motion
            match = match_events(ev, trial.events, start_s=m.t0_s, end_s=m.t0_s + m.duration_s)
            hs += list(np.abs(match.errors_s["heel_strike"]))
            to += list(np.abs(match.errors_s["toe_off"]))
            missed += sum(match.missed.values())
            false += sum(match.false.values())
            p = spatiotemporal(trial.replace(events=ev))
            speed.append(abs(p.speed_m_s / trial.meta["speed_m_s"] - 1))
            cadence.append(abs(p.cadence_steps_min / trial.meta["cadence_steps_min"] - 1))
    print(f"twin analysis: {n} trials (4 subjects × 6 patterns, 100 Hz, diagonal), "
          f"{time.perf_counter() - t0:.1f} s")
    print("Plug-in-Gait model vs true angles (offset-free RMSE, °; idealised markers, "
          "Davis hip, no static):")
    for a, e in pig_err.items():
        print(f"  {a:<20} median {np.median(e):5.2f}   max {np.max(e):5.2f}")
    print("joint-centre sagittal angles vs truth (RMSE, °):")
    for a, e in jc_err.items():
        print(f"  {a:<20} median {np.median(e):5.2f}   max {np.max(e):5.2f}")
    print(f"events (refined Zeni) vs truth: heel strike median {np.median(hs) * 1e3:.1f} ms, "
          f"toe off {np.median(to) * 1e3:.1f} ms, missed {missed}, false {false}")
    print(f"speed error median {np.median(speed) * 100:.2f} %, "
          f"cadence error median {np.median(cadence) * 100:.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
