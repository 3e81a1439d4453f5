"""The analysis of a 3D trial: one walk in, the numbers a gait lab reports out.

Steps (:func:`analyze_trial`): canonical joint names and z up for joint-centre trials;
optional gap filling and low-pass of the trajectories; joint angles — a
Plug-in-Gait-style model when the PiG lower-body markers are there (calibrated on the
static trial when one is given), otherwise clinical sagittal angles from joint centres
(both hips seen) or of the one leg a side camera sees; heel strikes and toe offs (Zeni
et al. 2008, refined), compared with the file's own when it has them; gait cycles
normalised to 0–100 %; spatiotemporal parameters, bone lengths, and the Gait Profile
Score against the normal band.

Its result folder (:func:`write_analysis`) holds the angles (CSV, MOT), a C3D that keeps
the markers and puts the events in its EVENT group and the angles as
Plug-in-Gait-named points (``LKneeAngles`` …), the events, the cycles and the
parameters (JSON and CSV).  The camera set-ups analyse their 3D trial with the same
function and write the same files beside their own.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitscope import io
from gaitscope.data import SUBJECT_PARAMETERS, Angles, Events, Trial
from gaitscope.errors import InvalidInput
from gaitscope.filters import butterworth, fill_gaps
from gaitscope.gait.cycles import segment_cycles
from gaitscope.gait.events import ZeniEvents, match_events, with_foot_stand_ins
from gaitscope.gait.normative import GPS_VARIABLES, gait_profile_score
from gaitscope.gait.parameters import SpatioTemporal, bone_lengths, spatiotemporal
from gaitscope.gait.strides import GaitCheck, check_gait
from gaitscope.gait.validity import check_segments, parameter_label
from gaitscope.kinematics.frames import z_up
from gaitscope.kinematics.pig import PlugInGait, has_pig_markers
from gaitscope.kinematics.sagittal import (
    clinical_sagittal_angles,
    one_side_sagittal_angles,
    sees_both_hips,
)
from gaitscope.naming import subject_of
from gaitscope.pipelines.setup import (
    Input,
    Option,
    Output,
    Setup,
    Summary,
    SummaryTable,
    default_of,
)
from gaitscope.results import ResultFolder, write_cycles, write_events, write_parameters
from gaitscope.results.layout import ANALYSIS_C3D, ANGLES_CSV, ANGLES_MOT, written_by_gaitscope
from gaitscope.skeleton import pose_model_labels_to_canonical

__all__ = ["Analysis", "analyze_trial", "write_analysis", "analysis_row", "analysis_summary",
           "gait_line", "measurements_from", "SETUP"]

_SOURCE = "analyze"
_METRICS = ("stride_length_m", "step_length_m", "stride_time_s", "stance_pct",
            "double_support_pct", "step_width_m")
"""Per-side parameters of the summary table and the cohort row."""


@dataclass
class Analysis:
    """Everything the analysis of one trial produced.

    Attributes
    ----------
    trial
        The input trial with the computed ``angles`` and detected ``events``.
    model
        ``"plug-in-gait"``, ``"joint-centres"`` or ``"one-side-sagittal"``.
    cycles
        Side → ``(cycles (n, 101, angles), names)``.
    parameters
        The spatiotemporal parameters.
    bone_lengths_m
        Segment → ``(mean, sd)`` in metres (joint-centre models only).
    gps
        Side → ``(gps_deg, {variable: gvs_deg})`` (Baker et al. 2009).
    event_check
        When the file held events: kind → median absolute error (ms) of the detected
        events against them, and counts missed and false.
    gaps_filled
        Point → frames filled by the gap filling; empty without it.
    gait
        The gait check: walking or not, and the strides and steps accepted
        (:func:`gaitscope.gait.strides.check_gait`).
    bones_withheld
        Segment → why its length is withheld (:func:`~gaitscope.gait.validity.check_segments`).
    """

    trial: Trial
    model: str
    cycles: dict[str, tuple[np.ndarray, tuple[str, ...]]] = field(default_factory=dict)
    parameters: SpatioTemporal | None = None
    bone_lengths_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    gps: dict[str, tuple[float, dict[str, float]]] = field(default_factory=dict)
    event_check: dict[str, float] = field(default_factory=dict)
    gaps_filled: dict[str, int] = field(default_factory=dict)
    gait: GaitCheck | None = None
    bones_withheld: dict[str, str] = field(default_factory=dict)

    @property
    def withheld(self) -> dict[str, str]:
        """Every withheld value (parameter key or ``bone_lengths_m.<segment>``) → why."""
        out = dict(self.parameters.withheld) if self.parameters is not None else {}
        out.update({f"bone_lengths_m.{k}": v for k, v in self.bones_withheld.items()})
        return out


# -- the analysis ------------------------------------------------------------------------
def _joint_centres(trial: Trial) -> tuple[Trial, bool]:
    """A joint-centre trial (markerless, OpenSim, the twin) with canonical names, z up,
    and the pelvis and feet the event detector needs; whether feet were stood in."""
    m = trial.motion
    names = pose_model_labels_to_canonical(m.names)
    if names != m.names:
        m = m.rename(dict(zip(m.names, names, strict=True)))
    m, stand_in = with_foot_stand_ins(z_up(m))
    return trial.replace(motion=m), stand_in


def _joint_angles(trial: Trial, static: Trial | None, flat_foot: bool,
                  marker_diameter_m: float | None, measurements: dict[str, float] | None
                  ) -> tuple[Angles, str]:
    """The angles of the model the trial's points allow, and its name."""
    if has_pig_markers(trial):
        source = static if static is not None else trial
        diameter = marker_diameter_m
        if diameter is None and source.subject is not None:
            diameter = source.subject.parameters.get("marker_diameter_m")
        model = PlugInGait(flat_foot=flat_foot, measurements=measurements or None,
                           **({"marker_diameter_m": diameter} if diameter else {}))
        if static is not None:
            model.calibrate(static)
        return model.angles(trial), "plug-in-gait"
    if not sees_both_hips(trial.motion):      # one-sided cameras (seed 002): one leg seen
        return one_side_sagittal_angles(trial.motion), "one-side-sagittal"
    return clinical_sagittal_angles(trial.motion), "joint-centres"


def _without_ankle(angles: Angles) -> Angles:
    """``angles`` with the ankle angle withheld (feet stood in by the ankles)."""
    deg = np.array(angles.deg)
    for name in ("ankle_dorsiflexion_l", "ankle_dorsiflexion_r"):
        if name in angles.names:
            deg[:, angles.index(name)] = np.nan
    return Angles(deg, angles.names, angles.rate_hz, t0_s=angles.t0_s)


def _event_check(detected: Events, recorded: Events | None, trial: Trial) -> dict[str, float]:
    """Detected events against the file's own: median |Δ| (ms), missed and false."""
    if recorded is None or not len(recorded.select(kind="heel_strike")):
        return {}
    m = trial.motion
    match = match_events(detected, recorded, start_s=m.t0_s, end_s=m.t0_s + m.duration_s)
    return {**{f"{k}_median_abs_ms": match.median_abs_ms(k) for k in ("heel_strike", "toe_off")},
            **{f"{k}_missed": float(v) for k, v in match.missed.items()},
            **{f"{k}_false": float(v) for k, v in match.false.items()}}


def _cycles_and_gps(angles: Angles, events: Events, gait: GaitCheck, out: Analysis) -> None:
    """Per side: the cycles of every angle over the strides the gait check accepted,
    and the Gait Profile Score of the angles seen throughout a cycle (into ``out``)."""
    for side in "LR":
        try:
            cyc, start, _ = segment_cycles(angles, events, side)
        except InvalidInput:
            continue
        accepted = np.array([x.start_s for x in gait.accepted_strides(side)])
        keep = np.array([len(accepted) > 0 and bool(np.isclose(accepted, t).any())
                         for t in start], bool)
        cyc = cyc[keep] if len(cyc) else cyc
        out.cycles[side] = (cyc, angles.names)
        variables = {}
        for var in GPS_VARIABLES:
            name = f"{var}_{side.lower()}"
            if name in angles.names and len(cyc):
                values = cyc[:, :, angles.index(name)]
                whole = np.isfinite(values).all(axis=1)      # cycles seen throughout
                if whole.any():
                    variables[name] = values[whole]
        if variables:
            out.gps[side] = gait_profile_score(variables)


def analyze_trial(trial: Trial, static: Trial | None = None, *, flat_foot: bool = False,
                  marker_diameter_m: float | None = None, cutoff_hz: float | None = None,
                  detect_events: bool = True, measurements: dict[str, float] | None = None,
                  fill_gaps_s: float | None = None,
                  treadmill_speed_m_s: float | None = None) -> Analysis:
    """Analyse one walking trial (module notes).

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
    fill_gaps_s
        Fill gaps of each trajectory up to this long (cubic spline,
        :func:`~gaitscope.filters.fill_gaps`) before filtering; the frames filled per
        point are reported (:attr:`Analysis.gaps_filled`).  ``None``: no filling.
    treadmill_speed_m_s
        The belt's speed when the walk is on a treadmill (the gait check finds it); by
        default it is measured from the standing foot.

    Only the strides and steps the gait check accepts are measured; without walking
    no spatiotemporal parameter is given (:attr:`Analysis.gait` says why), and values
    outside their physiological bounds or inconsistent with the trial's others are
    withheld with their reasons (:attr:`Analysis.withheld`).
    """
    stand_in = False
    if not has_pig_markers(trial):
        trial, stand_in = _joint_centres(trial)
    filled: dict[str, int] = {}
    if fill_gaps_s:
        gap = fill_gaps(trial.motion, max_gap_s=fill_gaps_s)
        trial = trial.replace(motion=gap.data)
        filled = {n: int(k) for n, k in zip(trial.motion.names,
                                            gap.filled.any(axis=-1).sum(axis=0), strict=True)}
    if cutoff_hz:
        trial = trial.replace(motion=butterworth(trial.motion, cutoff_hz=cutoff_hz))
    angles, model = _joint_angles(trial, static, flat_foot, marker_diameter_m, measurements)
    if stand_in:                                  # no foot points: no ankle angle
        angles = _without_ankle(angles)
    recorded = trial.events
    if detect_events:
        events = ZeniEvents().detect(trial).events_
    elif recorded is not None and len(recorded):
        events = recorded
    else:
        raise InvalidInput("the trial holds no events; let gaitscope detect them",
                           source=_SOURCE, field="events")
    out = Analysis(trial.replace(angles=angles, events=events), model, gaps_filled=filled)
    if detect_events:
        out.event_check = _event_check(events, recorded, trial)
    out.gait = check_gait(trial.motion, events)
    _cycles_and_gps(angles, events, out.gait, out)
    out.parameters = spatiotemporal(out.trial, events=events, gait=out.gait,
                                    treadmill_speed_m_s=treadmill_speed_m_s)
    if model == "joint-centres":
        out.bone_lengths_m = {k: (float(v[0]), float(v[1]))
                              for k, v in bone_lengths(trial.motion).items()}
        height = trial.subject.height_m if trial.subject is not None else None
        out.bones_withheld = check_segments({k: v[0] for k, v in out.bone_lengths_m.items()},
                                            height_m=height)
    return out


# -- its files ---------------------------------------------------------------------------
def _parameters_doc(result: Analysis) -> dict[str, Any]:
    """The content of ``parameters.json``."""
    return {
        "model": result.model,
        "parameters": result.parameters.as_dict() if result.parameters is not None else {},
        "gps_deg": {s: g for s, (g, _) in result.gps.items()},
        "gvs_deg": {s: v for s, (_, v) in result.gps.items()},
        "bone_lengths_m": {k: (None, None) if k in result.bones_withheld else v
                           for k, v in result.bone_lengths_m.items()},
        "event_check": result.event_check,
        "n_cycles": {s: int(c.shape[0]) for s, (c, _) in result.cycles.items()},
        "gaps_filled": result.gaps_filled,
        "gait_check": result.gait.as_dict() if result.gait is not None else None,
        "withheld": result.withheld,
        "notes": list(result.parameters.notes) if result.parameters is not None else [],
    }


def write_analysis(result: Analysis, folder: str | os.PathLike[str]) -> list[Path]:
    """Write the analysis's files into ``folder`` (module notes); returns them."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    out = Path(folder)
    trial = result.trial
    files = []
    for name, obj in ((ANGLES_CSV, trial.angles), (ANGLES_MOT, trial.angles),
                      (ANALYSIS_C3D, trial)):
        io.write(out / name, obj)
        files.append(out / name)
    files.append(write_events(out, trial.events))
    for side, (cyc, names) in result.cycles.items():
        files.append(write_cycles(out, side, cyc, names))
    files += write_parameters(out, _parameters_doc(result))
    return files


def _finite(v: Any) -> float | None:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if np.isfinite(v) else None


def analysis_row(result: Analysis) -> tuple[dict[str, Any], list[str]]:
    """A cohort-table row (counts, speed, cadence, per-side parameters, GPS) and its
    quality flags (``few_cycles_L``, ``no_gps_R``, ``events_disagree_with_file``)."""
    p = result.parameters.as_dict() if result.parameters is not None else {}
    row: dict[str, Any] = {"model": result.model, "n_events": int(len(result.trial.events)),
                           "speed_m_s": _finite(p.get("speed_m_s")),
                           "cadence_steps_min": _finite(p.get("cadence_steps_min"))}
    flags = []
    if result.gait is not None and not result.gait.walking:
        flags.append("no_gait")
    flags += [f"withheld_{k}" for k in result.withheld if not k.endswith("_sd")]
    for side in "LR":
        n = int(result.cycles[side][0].shape[0]) if side in result.cycles else 0
        row[f"n_cycles_{side}"] = n
        if n < 2:
            flags.append(f"few_cycles_{side}")
        for m in _METRICS:
            row[f"{m}_{side}"] = _finite(p.get(f"{m}_{side}_mean"))
        gps = result.gps.get(side)
        row[f"gps_deg_{side}"] = None if gps is None else _finite(gps[0])
        if gps is None:
            flags.append(f"no_gps_{side}")
    ec = result.event_check
    if ec and max(ec.get("heel_strike_median_abs_ms", 0.0),
                  ec.get("toe_off_median_abs_ms", 0.0)) > 30.0:
        flags.append("events_disagree_with_file")
    return row, flags


def gait_line(result: Analysis) -> str:
    """One sentence on the trial's gait: speed, cadence and events (withheld ones
    said so), or why no gait was found."""
    p, gait = result.parameters, result.gait
    n = len(result.trial.events)
    if gait is not None and not gait.walking:
        return f"no gait found: {gait.reason}; no spatiotemporal parameter is given ({n} events)"
    withheld = result.withheld

    def said(key: str, fmt: str, unit: str) -> str:
        v = p.measured()[key] if p else np.nan
        return "withheld" if key in withheld else (f"{v:{fmt}} {unit}" if np.isfinite(v)
                                                   else "not measured")

    mode = " on a treadmill" if gait is not None and gait.mode == "treadmill" else ""
    return (f"speed {said('speed_m_s', '.3f', 'm/s')}, cadence "
            f"{said('cadence_steps_min', '.1f', 'steps/min')}, {n} events{mode}")


def analysis_summary(result: Analysis, title: str) -> Summary:
    """The command line's table of the spatiotemporal parameters and GPS, its line of
    speed, cadence and events, and every withheld value with its reason; without
    walking, the reason instead of the numbers."""
    p, gait = result.parameters, result.gait
    walking = gait is None or gait.walking
    table = SummaryTable(f"{title} — {result.model} model", ("parameter", "left", "right"))
    units = {"stride_length_m": "m", "step_length_m": "m", "stride_time_s": "s",
             "stance_pct": "%", "double_support_pct": "%", "step_width_m": "m"}
    withheld = result.withheld
    for name in _METRICS if walking else ():
        cells = []
        for s in "LR":
            mean, sd = p.per_side[s].get(name, (np.nan, np.nan)) if p else (np.nan, np.nan)
            if f"{name}_{s}_mean" in withheld:
                cells.append("withheld")
            else:
                cells.append(f"{mean:.3f} ± {sd:.3f} {units[name]}" if np.isfinite(mean)
                             else "—")
        table.rows.append((name.replace("_", " "), *cells))
    table.rows.append(("GPS", *(f"{result.gps[s][0]:.2f}°" if s in result.gps else "—"
                                for s in "LR")))
    lines, notes = [gait_line(result)], list(p.notes) if p is not None and walking else []
    if gait is not None and walking:
        n = {s: len(gait.accepted_strides(s)) for s in "LR"}
        total = {s: sum(x.side == s for x in gait.strides) for s in "LR"}
        if any(n[s] < total[s] for s in "LR"):
            lines.append("strides measured: " + ", ".join(
                f"{'left' if s == 'L' else 'right'} {n[s]} of {total[s]}" for s in "LR")
                + " (the others incomplete or implausible: see parameters.json)")
    ec = result.event_check
    if ec:
        lines.append("events vs the file's: " + ", ".join(
            _event_agreement(ec, k) for k in ("heel_strike", "toe_off")))
    shown = [k for k in withheld if not k.endswith("_sd")]
    return Summary([table], lines, notes,
                   withheld=[f"{parameter_label(k)}: {withheld[k]}" for k in shown])


def _event_agreement(check: Mapping[str, float], kind: str) -> str:
    """``"heel strike median 4.0 ms (1 missed)"``, or why there is no median."""
    words = kind.replace("_", " ")
    median = check[f"{kind}_median_abs_ms"]
    text = (f"{words} median {median:.1f} ms" if np.isfinite(median)
            else f"{words}: none of the file's matched")
    extra = [f"{int(check[f'{kind}_{k}'])} {k}" for k in ("missed", "false")
             if check.get(f"{kind}_{k}", 0) > 0]
    return text + (f" ({', '.join(extra)})" if extra else "")


# -- the set-up ----------------------------------------------------------------------------
def measurements_from(items: Iterable[str] | Mapping[str, float] | None) -> dict[str, float]:
    """Subject measurements from ``["leg_length_l=940", …]`` or ``{"leg_length_l":
    940}`` (millimetres) as ``{"leg_length_l_m": 0.94, …}``."""
    pairs = list(items.items()) if isinstance(items, Mapping) else \
        [item.partition("=")[::2] for item in items or []]
    out = {}
    known = [k for k in SUBJECT_PARAMETERS if k != "marker_diameter_m"]  # its own option
    for key, value in pairs:
        name = str(key).strip().removesuffix("_m").removesuffix("_mm") + "_m"
        try:
            mm = float(value)
        except (TypeError, ValueError):
            raise InvalidInput(f"expected NAME=MILLIMETRES, got {key}={value}",
                               source="measure", field=str(key)) from None
        if name not in known or not 0 < mm < 1e4:
            raise InvalidInput(f"unknown measurement, or not a length in millimetres: "
                               f"{key}={value}; known: {', '.join(k[:-2] for k in known)}",
                               source="measure", field=str(key))
        out[name] = mm / 1000.0
    return out


MEASURE = Option(
    "measure", "A subject measurement in millimetres overriding the file's, e.g. "
               "leg_length_l=940 (leg_length, knee_width, ankle_width _l/_r, inter_asis, "
               "asis_trochanter_l/_r); repeat for several.", default=(), type=str,
    multiple=True)
"""The subject-measurement option (shared with the camera rig's set-up)."""


def _read(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> dict[str, Any]:
    static = inputs["static"]
    return {"trial": io.read_trial(inputs["trial"]),
            "static": io.read_trial(static) if static is not None else None}


def _compute(data: Mapping[str, Any], options: Mapping[str, Any]) -> Analysis:
    mm = options["marker_diameter_mm"]
    if mm is not None and not 0 < mm < 100:
        raise InvalidInput(f"expected a marker diameter in millimetres (0–100), got {mm:g}",
                           source=_SOURCE, field="marker_diameter_mm")
    return analyze_trial(data["trial"], data["static"], flat_foot=options["flat_foot"],
                         marker_diameter_m=None if mm is None else mm / 1000.0,
                         cutoff_hz=options["cutoff_hz"],
                         detect_events=options["detect_events"],
                         measurements=measurements_from(options["measure"]) or None,
                         fill_gaps_s=options["fill_gaps_s"],
                         treadmill_speed_m_s=_belt_speed(options["treadmill_speed_m_s"]))


def _belt_speed(value: float | None) -> float | None:
    if value is not None and not 0 < value <= 5:
        raise InvalidInput(f"expected the treadmill's belt speed in m/s (0–5), got {value:g}",
                           source=_SOURCE, field="treadmill_speed_m_s")
    return value


def _write(result: Analysis, folder: ResultFolder, options: Mapping[str, Any]) -> None:
    write_analysis(result, folder.path)


def _summary(result: Analysis, inputs: Mapping[str, Any]) -> Summary:
    return analysis_summary(result, Path(inputs["trial"]).name)


def _trial_files(root: Path, exclude: Sequence[Path]) -> tuple[list[Path], list[Path]]:
    """(walking trials, static trials) below ``root``: ``.c3d`` and ``.trc`` files (a
    ``.trc`` beside a ``.c3d`` of the same stem is the same trial); a name holding
    ``static`` is a static trial.  What gaitscope wrote there (result folders, e.g. an
    earlier batch's) is left out."""
    def excluded(p: Path) -> bool:
        r = p.resolve()
        return any(r == e or e in r.parents for e in exclude) or written_by_gaitscope(p, root)

    files = sorted(p for p in root.rglob("*") if p.is_file()
                   and p.suffix.lower() in (".c3d", ".trc") and not excluded(p))
    c3d = {(p.parent, p.stem) for p in files if p.suffix.lower() == ".c3d"}
    files = [p for p in files if p.suffix.lower() == ".c3d" or (p.parent, p.stem) not in c3d]
    static = [p for p in files if "static" in p.stem.lower()]
    return [p for p in files if p not in static], static


def discover(root: Path, exclude: Sequence[Path] = ()) -> list[tuple[Path, dict[str, Any]]]:
    """Every walking trial below ``root``, each with the static trial of its subject
    (the first by name) when there is one."""
    walks, statics = _trial_files(root, [Path(e).resolve() for e in exclude])
    static_of: dict[str, Path] = {}
    for s in statics:
        static_of.setdefault(subject_of(s, root)[0], s)
    return [(f, {"trial": f, **({"static": static_of[sub]} if (sub := subject_of(f, root)[0])
                                in static_of else {})}) for f in walks]


SETUP = Setup(
    name="analyze",
    help="Joint angles, gait events, cycles, spatiotemporal parameters and GPS of a trial.",
    inputs=(
        Input("trial", "The walking trial (.c3d or .trc).", required=True, argument=True),
        Input("static", "Static calibration trial (.c3d)."),
    ),
    options=(
        Option("flat_foot", "Plug-in Gait flat-foot calibration.",
               default_of(PlugInGait, "flat_foot"), bool),
        Option("marker_diameter_mm", "Marker diameter, mm (default: the file's "
               "PROCESSING:MarkerDiameter, else 14)."),
        Option("cutoff_hz", "Low-pass the trajectories first (zero-lag Butterworth), Hz; "
               "default: as recorded.", default_of(analyze_trial, "cutoff_hz")),
        Option("fill_gaps_s", "Fill trajectory gaps up to this long (s, cubic spline) "
               "first; the frames filled per point go into parameters.json and the report.",
               default_of(analyze_trial, "fill_gaps_s")),
        Option("treadmill_speed_m_s", "On a treadmill, the belt's speed (m/s); default: "
               "measured from the standing foot.",
               default_of(analyze_trial, "treadmill_speed_m_s")),
        Option("detect_events", "Detect heel strikes and toe offs (compared with the "
               "file's own when it has them), or use the file's events.",
               default_of(analyze_trial, "detect_events"), bool,
               flag="--detect-events/--file-events"),
        MEASURE,
    ),
    output=Output(Path("analysis"), "Folder for the results."),
    kind="analysis",
    read=_read,
    compute=_compute,
    write=_write,
    summary=_summary,
    row=analysis_row,
    discover=discover,
    status="analysing…",
)
"""The analysis of a 3D trial."""
