"""The demo job: a simulated walk through every trajectory format and back, analysed.

It runs on the embedded default — the digital twin — so it needs no data: simulate a
subject, write the trial as C3D, TRC, CSV and MOT, read each back and check the round
trips, then run the analysis job (:mod:`gaitscope.pipelines.analyze`: Plug-in-Gait
angles from the markers, detected events, cycles, spatiotemporal parameters, GPS) on
the re-read C3D and compare with the simulator's ground truth.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope import io
from gaitscope.data import Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_path

__all__ = ["DemoResult", "run_demo"]


@dataclass
class DemoResult:
    """What the demo measured: table rows (quantity, measured, truth, error) and files."""

    rows: list[tuple[str, str, str, str]] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)


def _max_error_m(a: Motion, b: Motion) -> float:
    if a.names != b.names or a.positions.shape != b.positions.shape:
        raise InvalidInput("round trip changed the point set", source="demo")
    return float(np.nanmax(np.abs(a.positions - b.positions)))


def truth_body(trial: Trial):
    """The twin's body of a :func:`gaitscope.sim.walk` trial (mean proportions)."""
    from gaitscope.sim import make_body

    s = trial.subject
    return make_body(s.height_m, s.mass_kg, s.sex, subject_id=s.id)


def run_demo(out_dir: str | os.PathLike[str], *, seed_height_m: float = 1.75) -> DemoResult:
    """Run the demo job, writing its files into ``out_dir`` (created if needed).

    Returns
    -------
    DemoResult
        Table rows for display, the files written, and the raw measured values.
    """
    from gaitscope.sim import static_trial, walk

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    truth = walk(height_m=seed_height_m)
    res = DemoResult()

    paths = {ext: out / f"demo_walk.{ext}" for ext in ("c3d", "trc", "csv", "mot")}
    io.write(paths["c3d"], truth)
    io.write(paths["trc"], truth.motion)
    io.write(paths["csv"], truth.motion)
    io.write(paths["mot"], truth.angles)
    res.files = list(paths.values())

    c3d: Trial = io.read(paths["c3d"])
    errors = {
        "C3D": _max_error_m(truth.motion, c3d.motion),
        "TRC": _max_error_m(truth.motion, io.read(paths["trc"])),
        "CSV": _max_error_m(truth.motion, io.read(paths["csv"])),
    }
    mot = io.read(paths["mot"])
    ang_err = float(np.nanmax(np.abs(mot.select(truth.angles.names).deg - truth.angles.deg)))
    for fmt, err in errors.items():
        res.rows.append((f"{fmt} round trip", f"{err * 1e3:.2g} mm", "0", "max |Δ|"))
    res.rows.append(("MOT round trip", f"{ang_err:.2g}°", "0", "max |Δ|"))
    ev_ok = np.array_equal(c3d.events.time_s, np.float32(truth.events.time_s).astype(float))
    res.rows.append(("C3D events", f"{len(c3d.events)}", f"{len(truth.events)}",
                     "exact" if ev_ok else "changed"))

    # the analysis job on what came back from disk, events detected, not read
    from gaitscope.pipelines.analyze import analyze_trial, write_analysis

    static = static_trial(truth_body(truth))
    io.write(out / "demo_static.c3d", static)
    res.files.append(out / "demo_static.c3d")
    analysis = analyze_trial(c3d.replace(events=None), io.read(out / "demo_static.c3d"),
                             flat_foot=True)
    p = analysis.parameters
    m = c3d.motion
    true_stride = truth.meta["speed_m_s"] * 120.0 / truth.meta["cadence_steps_min"]
    stride = float(np.nanmean([p.per_side[s]["stride_length_m"][0] for s in "LR"]))
    res.values.update(speed_m_s=p.speed_m_s, cadence_steps_min=p.cadence_steps_min,
                      stride_m=stride)

    def add(name: str, value: float, true: float, unit: str, fmt: str = ".3f") -> None:
        res.rows.append((name, f"{value:{fmt}} {unit}", f"{true:{fmt}} {unit}",
                         f"{abs(value - true) / abs(true) * 100:.2f} %"))

    add("walking speed", p.speed_m_s, truth.meta["speed_m_s"], "m/s")
    add("cadence", p.cadence_steps_min, truth.meta["cadence_steps_min"], "steps/min", ".1f")
    add("stride length", stride, true_stride, "m")
    from gaitscope.gait.events import match_events

    match = match_events(analysis.trial.events, truth.events, start_s=m.t0_s,
                         end_s=m.t0_s + m.duration_s)
    for kind, label in (("heel_strike", "heel strikes"), ("toe_off", "toe offs")):
        missed = match.missed[kind] + match.false[kind]
        res.rows.append((f"{label} (median |Δ|)", f"{match.median_abs_ms(kind):.1f} ms", "0",
                         "all found" if missed == 0 else f"{missed} missed/false"))
    for name in ("knee_flexion_r", "hip_flexion_r"):
        d = analysis.trial.angles[name] - truth.angles[name]
        rmse = float(np.sqrt(np.nanmean((d - np.nanmean(d)) ** 2)))
        res.rows.append((f"{name.replace('_', ' ')} (PiG)", f"{rmse:.2f}° RMSE", "0",
                         f"offset {np.nanmean(d):+.1f}°"))
        res.values[f"{name}_rmse_deg"] = rmse
    if "L" in analysis.gps:
        res.rows.append(("Gait Profile Score (L)", f"{analysis.gps['L'][0]:.2f}°", "≈ 0",
                         "mean walker"))
        res.values["gps_l_deg"] = float(analysis.gps["L"][0])
    for seg, (a, b) in (("thigh_r", ("hip_r", "knee_r")), ("shank_r", ("knee_r", "ankle_r"))):
        lengths = np.linalg.norm(m[b] - m[a], axis=1)
        add(f"{seg.split('_')[0]} length ({seg[-1].upper()})", float(np.nanmean(lengths)),
            truth.subject.bone_lengths_m[seg], "m", ".4f")
        res.values[f"{seg}_m"] = float(np.nanmean(lengths))
    res.files += write_analysis(analysis, out / "analysis")

    summary = out / "demo_summary.json"
    with atomic_path(summary) as tmp:
        true_values = {"speed_m_s": truth.meta["speed_m_s"],
                       "cadence_steps_min": truth.meta["cadence_steps_min"],
                       "stride_m": true_stride,
                       **{f"{k}_m": v for k, v in truth.subject.bone_lengths_m.items()}}
        tmp.write_text(json.dumps({"measured": res.values, "truth": true_values,
                                   "round_trip_max_error_m": errors,
                                   "mot_max_error_deg": ang_err}, indent=2))
    res.files.append(summary)
    return res
