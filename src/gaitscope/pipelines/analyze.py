"""The gait-analysis job: one trial in, the numbers a gait lab reports out.

Steps: read the trial (C3D or TRC); optionally low-pass the markers; joint angles — a
Plug-in-Gait-style model when the PiG lower-body markers are there (calibrated on the
static trial when one is given), otherwise clinical sagittal angles from joint
centres (e.g. a markerless or simulated skeleton); heel strikes and toe offs (Zeni et
al. 2008, refined); gait cycles normalised to 0–100 %; spatiotemporal parameters,
bone lengths, and the Gait Profile Score against the normal band.

:func:`write_analysis` writes angles (CSV, MOT), a C3D that keeps the markers, puts
the events in the EVENT group and the angles as Plug-in-Gait-named points
(``LKneeAngles`` …), events (CSV), cycles (CSV), parameters (JSON and CSV).
"""

from __future__ import annotations

import csv
import io as _stdio
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitscope.data import Angles, Trial
from gaitscope.errors import InvalidInput

__all__ = ["Analysis", "analyze_trial", "write_analysis", "PIG_MARKERS_NEEDED"]

PIG_MARKERS_NEEDED = ("LASI", "RASI", "LTHI", "RTHI", "LKNE", "RKNE", "LTIB", "RTIB", "LANK",
                      "RANK", "LTOE", "RTOE")
"""Markers whose presence selects the Plug-in-Gait model."""


@dataclass
class Analysis:
    """Everything the analysis of one trial produced.

    Attributes
    ----------
    trial
        The input trial with the computed ``angles`` and detected ``events``.
    model
        ``"plug-in-gait"`` or ``"joint-centres"``.
    cycles
        Side → ``(cycles (n, 101, angles), names)``.
    parameters
        The :class:`~gaitscope.gait.parameters.SpatioTemporal` result.
    bone_lengths_m
        Segment → ``(mean, sd)`` in metres (joint-centre models only).
    gps
        Side → ``(gps_deg, {variable: gvs_deg})`` (Baker et al. 2009).
    event_check
        When the file held events: kind → median absolute error (s) of the detected
        events against them, and counts.
    gaps_filled
        Point → frames filled by the gap filling (``max_gap_s``); empty without it.
    """

    trial: Trial
    model: str
    cycles: dict[str, tuple[np.ndarray, tuple[str, ...]]] = field(default_factory=dict)
    parameters: Any = None
    bone_lengths_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    gps: dict[str, tuple[float, dict[str, float]]] = field(default_factory=dict)
    event_check: dict[str, float] = field(default_factory=dict)
    gaps_filled: dict[str, int] = field(default_factory=dict)


def _has_pig_markers(trial: Trial) -> bool:
    """The Plug-in-Gait markers are there, and seen together in some frame."""
    from gaitscope.skeleton import pig_label

    m = trial.motion
    index = {pig_label(n): i for i, n in enumerate(m.names)}
    if not all(k in index for k in PIG_MARKERS_NEEDED):
        return False
    cols = [index[k] for k in PIG_MARKERS_NEEDED]
    return bool(np.isfinite(m.positions[:, cols]).all(axis=(1, 2)).any())


def _both_hips(motion) -> bool:
    return all(n in motion and np.isfinite(motion[n]).all(axis=1).any()
               for n in ("hip_l", "hip_r")) and bool(
        np.isfinite(motion["hip_l"] + motion["hip_r"]).all(axis=1).any())


def canonical_joints(trial: Trial) -> Trial:
    """``trial`` with pose-model joint labels (BODY_25, COCO, MediaPipe: ``RHip``,
    ``LHeel``, ``midHip`` … as OpenPose and OpenCap write them) renamed to canonical
    names; a trial that has no such labels is returned as it is."""
    from gaitscope.skeleton import KEYPOINT_MODELS

    table = {label.lower(): name for model in KEYPOINT_MODELS.values()
             for label, name in model.items()}
    names = trial.motion.names
    renamed = tuple(table.get(n.lower(), n) for n in names)
    if renamed == names or len(set(renamed)) != len(renamed):
        return trial
    return trial.replace(motion=trial.motion.rename(dict(zip(names, renamed, strict=True))))


def z_up(trial: Trial) -> Trial:
    """``trial`` turned so that up is +z (gaitscope's lab frame), if it is not already.

    OpenSim and OpenCap files put up along +y.  Up is taken as the axis along which the
    hips (or pelvis markers) lie furthest from the feet, on average; its sign from the
    same vector.  A trial without such points is returned as it is.
    """
    m = trial.motion
    high = [n for n in ("mid_hip", "hip_l", "hip_r", "neck") if n in m]
    low = [n for n in ("heel_l", "heel_r", "ankle_l", "ankle_r", "toe_l", "toe_r") if n in m]
    if not high or not low:
        return trial
    d = np.nanmean(m.positions[:, [m.index(n) for n in high]], axis=(0, 1)) - \
        np.nanmean(m.positions[:, [m.index(n) for n in low]], axis=(0, 1))
    axis = int(np.nanargmax(np.abs(d)))
    if axis == 2 and d[2] > 0:
        return trial
    up = np.zeros(3)
    up[axis] = np.sign(d[axis])
    # rotation taking ``up`` to +z, keeping the first remaining axis as x
    x = np.zeros(3)
    x[0 if axis != 0 else 1] = 1.0
    y = np.cross(up, x)
    R = np.stack([x, y, up])                     # rows: new x, y, z in old coordinates
    return trial.replace(motion=m.transform(R, np.zeros(3)))


def _stand_in_feet(trial: Trial) -> tuple[Trial, bool]:
    """Pose models without foot points (COCO-17, COCO-18) get heel and toe points at the
    ankle, so that gait events can be detected from the ankles (the ankle's most
    anterior and posterior positions relative to the pelvis stand in for the heel's and
    the toe's, Zeni 2008; expect later heel strikes and earlier toe offs than from
    feet); the ankle angle is then not computed.  A missing ``mid_hip`` is the hips'
    midpoint.  Returns the trial and whether foot stand-ins were added."""
    m = trial.motion
    if "mid_hip" not in m and "hip_l" in m and "hip_r" in m:   # the pelvis, for events
        m = m.with_points(((m["hip_l"] + m["hip_r"]) / 2)[:, None], ["mid_hip"])
        trial = trial.replace(motion=m)
    feet = [f"{p}_{s}" for p in ("heel", "toe") for s in "lr"]
    if all(n in m for n in feet) or not all(f"ankle_{s}" in m for s in "lr"):
        return trial, False
    add = [n for n in feet if n not in m]
    pos = np.stack([m[f"ankle_{n[-1]}"] for n in add], axis=1)
    return trial.replace(motion=m.with_points(pos, add)), True


def _angles(trial: Trial, static: Trial | None, flat_foot: bool,
            marker_diameter_m: float | None, measurements: dict[str, float] | None
            ) -> tuple[Angles, str]:
    if _has_pig_markers(trial):
        from gaitscope.kinematics.pig import PlugInGait

        source = static if static is not None else trial
        diameter = marker_diameter_m
        if diameter is None and source.subject is not None:
            diameter = source.subject.parameters.get("marker_diameter_m")
        model = PlugInGait(flat_foot=flat_foot, measurements=measurements or None,
                           **({"marker_diameter_m": diameter} if diameter else {}))
        if static is not None:
            model.calibrate(static)
        return model.angles(trial), "plug-in-gait"
    from gaitscope.kinematics.sagittal import clinical_sagittal_angles, one_side_sagittal_angles

    if not _both_hips(trial.motion):          # one-sided cameras (seed 002): one leg seen
        return one_side_sagittal_angles(trial.motion), "one-side-sagittal"
    return clinical_sagittal_angles(trial.motion), "joint-centres"


def analyze_trial(trial: Trial, static: Trial | None = None, *, flat_foot: bool = False,
                  marker_diameter_m: float | None = None, cutoff_hz: float | None = None,
                  detect_events: bool = True,
                  measurements: dict[str, float] | None = None,
                  max_gap_s: float | None = None) -> Analysis:
    """Analyse one walking trial.

    Parameters
    ----------
    trial
        The walk (markers or joint centres, metres).
    static
        The subject's static calibration trial (Plug-in-Gait model only).
    flat_foot, marker_diameter_m
        Plug-in-Gait options (the diameter defaults to the file's
        ``PROCESSING:MarkerDiameter``, else 14 mm).
    cutoff_hz
        Low-pass the trajectories first (zero-lag 4th-order Butterworth); ``None``:
        use them as they are (Vicon exports are already filtered).
    detect_events
        Detect heel strikes and toe offs (Zeni 2008, refined); if false, use the
        trial's own events.
    measurements
        Subject measurements (keys of :data:`gaitscope.data.SUBJECT_PARAMETERS`, metres)
        overriding the file's ``PROCESSING`` values.
    max_gap_s
        Fill gaps of each trajectory up to this long (cubic spline,
        :func:`~gaitscope.filters.fill_gaps`) before filtering; the frames filled per
        point are reported (:attr:`Analysis.gaps_filled`).  ``None``: no filling.
    """
    from gaitscope.gait.cycles import segment_cycles
    from gaitscope.gait.events import ZeniEvents, match_events
    from gaitscope.gait.normative import GPS_VARIABLES, gait_profile_score
    from gaitscope.gait.parameters import bone_lengths, spatiotemporal

    stand_in = False
    if not _has_pig_markers(trial):
        trial, stand_in = _stand_in_feet(z_up(canonical_joints(trial)))
    filled: dict[str, int] = {}
    if max_gap_s:
        from gaitscope.filters import fill_gaps

        gap = fill_gaps(trial.motion, max_gap_s=max_gap_s)
        trial = trial.replace(motion=gap.data)
        filled = {n: int(k) for n, k in zip(trial.motion.names,
                                            gap.filled.any(axis=-1).sum(axis=0), strict=True)}
    if cutoff_hz:
        from gaitscope.filters import butterworth

        trial = trial.replace(motion=butterworth(trial.motion, cutoff_hz=cutoff_hz))
    angles, model = _angles(trial, static, flat_foot, marker_diameter_m, measurements)
    if stand_in:                                  # no foot points: no ankle angle
        from gaitscope.data import Angles

        deg = np.array(angles.deg)
        for name in ("ankle_dorsiflexion_l", "ankle_dorsiflexion_r"):
            if name in angles.names:
                deg[:, angles.index(name)] = np.nan
        angles = Angles(deg, angles.names, angles.rate_hz, t0_s=angles.t0_s)
    recorded = trial.events
    if detect_events:
        events = ZeniEvents().detect(trial).events_
    elif recorded is not None and len(recorded):
        events = recorded
    else:
        raise InvalidInput("the trial holds no events; let gaitscope detect them",
                           source="analyze", field="events")
    out = Analysis(trial.replace(angles=angles, events=events), model, gaps_filled=filled)
    m = trial.motion
    if detect_events and recorded is not None and len(recorded.select(kind="heel_strike")):
        match = match_events(events, recorded, start_s=m.t0_s, end_s=m.t0_s + m.duration_s)
        out.event_check = {
            **{f"{k}_median_abs_ms": match.median_abs_ms(k) for k in ("heel_strike", "toe_off")},
            **{f"{k}_missed": float(v) for k, v in match.missed.items()},
            **{f"{k}_false": float(v) for k, v in match.false.items()},
        }
    for side in "LR":
        try:
            cyc, _, _ = segment_cycles(angles, events, side)
        except InvalidInput:
            continue
        out.cycles[side] = (cyc, angles.names)
        suffix = f"_{side.lower()}"
        variables = {}
        for var in GPS_VARIABLES:
            name = var + suffix
            if name in angles.names and len(cyc):
                values = cyc[:, :, angles.index(name)]
                whole = np.isfinite(values).all(axis=1)      # cycles seen throughout
                if whole.any():
                    variables[name] = values[whole]
        if variables:
            out.gps[side] = gait_profile_score(variables)
    out.parameters = spatiotemporal(out.trial, events=events)
    if model == "joint-centres":
        out.bone_lengths_m = {k: (float(v[0]), float(v[1]))
                              for k, v in bone_lengths(m).items()}
    return out


def _atomic_text(path: Path, text: str) -> None:
    from gaitscope.io.files import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_analysis(result: Analysis, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the analysis into ``out_dir``; returns the files written."""
    from gaitscope import io

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trial = result.trial
    files = []
    for name, obj in (("angles.csv", trial.angles), ("angles.mot", trial.angles),
                      ("analysis.c3d", trial)):
        io.write(out / name, obj)
        files.append(out / name)
    ev = trial.events
    buf = _stdio.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["time_s", "side", "kind"])
    for t, s, k in zip(ev.time_s, ev.side, ev.kind, strict=True):
        w.writerow([f"{t:.6f}", s, k])
    _atomic_text(out / "events.csv", buf.getvalue())
    files.append(out / "events.csv")
    for side, (cyc, names) in result.cycles.items():
        buf = _stdio.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["cycle", "percent", *names])
        for c in range(cyc.shape[0]):
            for p in range(cyc.shape[1]):
                w.writerow([c, p, *(f"{v:.6g}" for v in cyc[c, p])])
        _atomic_text(out / f"cycles_{side}.csv", buf.getvalue())
        files.append(out / f"cycles_{side}.csv")
    params = result.parameters.as_dict() if result.parameters is not None else {}
    summary = {
        "model": result.model,
        "parameters": params,
        "gps_deg": {s: g for s, (g, _) in result.gps.items()},
        "gvs_deg": {s: v for s, (_, v) in result.gps.items()},
        "bone_lengths_m": result.bone_lengths_m,
        "event_check": result.event_check,
        "n_cycles": {s: int(c.shape[0]) for s, (c, _) in result.cycles.items()},
        "gaps_filled": result.gaps_filled,
    }
    _atomic_text(out / "parameters.json", json.dumps(summary, indent=1, default=float))
    buf = _stdio.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["parameter", "value"])
    for k, v in params.items():
        w.writerow([k, f"{v:.6g}"])
    _atomic_text(out / "parameters.csv", buf.getvalue())
    files += [out / "parameters.json", out / "parameters.csv"]
    return files
