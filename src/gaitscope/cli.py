"""The ``gaitscope`` command line: a thin typer app over the library.

Every error gaitscope raises on purpose becomes one line on stderr and exit code 2;
nothing else ever prints a traceback (set ``GAITSCOPE_DEBUG=1`` to see one).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from gaitscope import __version__
from gaitscope.errors import GaitscopeError

app = typer.Typer(
    name="gaitscope",
    help="gaitscope — a low-cost gait laboratory: cameras, RGB-D and pressure walkways "
         "to 3D skeletons, joint angles, gait events and reports.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()


def _add_subcommands() -> None:
    from gaitscope.batch.cli import batch_command
    from gaitscope.classify.cli import classify_app

    app.add_typer(classify_app, name="classify",
                  help="Abnormal-gait recognition (seed 001): train, evaluate, predict.")
    app.command("batch")(batch_command)


_add_subcommands()


def _print_files(files) -> None:
    console.print("files written:")
    for f in files:
        console.print(f"  {f}")


def _version(value: bool) -> None:
    if value:
        console.print(f"gaitscope {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Show the version and exit.")] = False,
) -> None:
    """gaitscope — a low-cost gait laboratory."""


@app.command()
def info(
    path: Annotated[Path, typer.Argument(help="A C3D, TRC, MOT, CSV, calibration TOML, "
                                         "Bouguet .mat/.m, pressure export, depth PNG, "
                                         "video, or OpenPose JSON folder.")],
    rate_hz: Annotated[float | None, typer.Option(
        help="Frame rate for files that do not store one (OpenPose JSON: 30 Hz if not "
             "given) or to override a pressure export's.")] = None,
    depth_scale: Annotated[float, typer.Option(
        help="Raw depth units per metre of a depth PNG (1000: mm; 5000: TUM).")] = 1000.0,
) -> None:
    """Show what a file holds."""
    from gaitscope import io
    from gaitscope.summary import summarize

    fmt = io.format_of(path)
    options: dict[str, object] = {}
    if fmt.module == "openpose":
        options["rate_hz"] = 30.0 if rate_hz is None else rate_hz
        if rate_hz is None:
            console.print("[yellow]note:[/] OpenPose JSON stores no frame rate; "
                          "assuming 30 Hz (--rate-hz)")
    elif fmt.module == "pressure" and rate_hz is not None:
        options["rate_hz"] = rate_hz
    elif fmt.module == "depth":
        options["scale"] = depth_scale
    obj = io.read(path, **options)
    table = Table(title=f"{path.name} — {fmt.name}", show_header=False, title_justify="left")
    table.add_column("field", style="bold")
    table.add_column("value", overflow="fold")
    for key, value in summarize(obj):
        table.add_row(key, value)
    console.print(table)


@app.command()
def convert(
    src: Annotated[Path, typer.Argument(help="Input file (.c3d, .trc, .csv).")],
    dst: Annotated[Path, typer.Argument(help="Output file (.c3d, .trc, .csv, .mot).")],
) -> None:
    """Convert between C3D, TRC and CSV (and C3D angles to MOT)."""
    from gaitscope.pipelines.convert import convert_file

    dropped = convert_file(src, dst)
    console.print(f"wrote {dst}")
    for what in dropped:
        console.print(f"[yellow]note:[/] {dst.suffix} cannot hold {what}; not written")


def _measurements(items: list[str]) -> dict[str, float]:
    """``["leg_length_l=940", …]`` (mm) → ``{"leg_length_l_m": 0.94, …}``."""
    from gaitscope.data import SUBJECT_PARAMETERS
    from gaitscope.errors import InvalidInput

    out = {}
    for item in items:
        key, _, value = item.partition("=")
        name = key.strip().removesuffix("_m").removesuffix("_mm") + "_m"
        try:
            mm = float(value)
        except ValueError:
            raise InvalidInput(f"expected NAME=MILLIMETRES, got {item!r}",
                               source="--measure", field=key) from None
        if name not in SUBJECT_PARAMETERS or not mm > 0:
            raise InvalidInput(f"unknown measurement or not > 0: {item!r}; known: "
                               f"{', '.join(k[:-2] for k in SUBJECT_PARAMETERS)}",
                               source="--measure", field=key)
        out[name] = mm / 1000.0
    return out


@app.command()
def analyze(
    trial: Annotated[Path, typer.Argument(help="The walking trial (.c3d or .trc).")],
    out: Annotated[Path, typer.Option(help="Folder for the results.")] = Path("analysis"),
    static: Annotated[Path | None, typer.Option(help="Static calibration trial (.c3d).")]
    = None,
    flat_foot: Annotated[bool, typer.Option(help="Plug-in Gait flat-foot calibration.")]
    = False,
    marker_diameter_mm: Annotated[float | None, typer.Option(
        help="Marker diameter (default: the file's PROCESSING:MarkerDiameter, else 14).")]
    = None,
    cutoff_hz: Annotated[float | None, typer.Option(
        help="Low-pass the trajectories first (zero-lag Butterworth); default: as recorded.")]
    = None,
    fill_gaps_s: Annotated[float | None, typer.Option(
        help="Fill trajectory gaps up to this long (s, cubic spline) first; the frames "
             "filled per point go into parameters.json and the report.")] = None,
    measure: Annotated[list[str] | None, typer.Option(
        "--measure", help="A subject measurement in millimetres overriding the file's, e.g. "
                          "--measure leg_length_l=940 --measure knee_width_r=105 "
                          "(leg_length, knee_width, ankle_width _l/_r, inter_asis, "
                          "asis_trochanter_l/_r).")] = None,
) -> None:
    """Joint angles, gait events, cycles, spatiotemporal parameters and GPS of a trial."""
    from gaitscope import io
    from gaitscope.pipelines.analyze import analyze_trial, write_analysis

    measurements = _measurements(measure or [])
    with console.status("analysing…"):
        walk = io.read_trial(trial)
        calib = io.read_trial(static) if static is not None else None
        result = analyze_trial(walk, calib, flat_foot=flat_foot, cutoff_hz=cutoff_hz,
                               marker_diameter_m=None if marker_diameter_mm is None
                               else marker_diameter_mm / 1000.0, measurements=measurements,
                               max_gap_s=fill_gaps_s)
        files = write_analysis(result, out)
    p = result.parameters
    table = Table(title=f"{trial.name} — {result.model} model", title_justify="left")
    for col in ("parameter", "left", "right"):
        table.add_column(col, justify="left" if col == "parameter" else "right")
    for name, unit in (("stride_length_m", "m"), ("step_length_m", "m"), ("stride_time_s", "s"),
                       ("stance_pct", "%"), ("double_support_pct", "%"), ("step_width_m", "m")):
        row = [name.replace("_", " ")]
        for s in "LR":
            mean, sd = p.per_side[s].get(name, (float("nan"), float("nan")))
            row.append(f"{mean:.3f} ± {sd:.3f} {unit}")
        table.add_row(*row)
    table.add_row("GPS", *(f"{result.gps[s][0]:.2f}°" if s in result.gps else "—" for s in "LR"))
    console.print(table)
    console.print(f"speed {p.speed_m_s:.3f} m/s, cadence {p.cadence_steps_min:.1f} steps/min, "
                  f"{len(result.trial.events)} events")
    if result.event_check:
        ec = result.event_check
        console.print(f"events vs the file's: heel strike median "
                      f"{ec['heel_strike_median_abs_ms']:.1f} ms, toe off "
                      f"{ec['toe_off_median_abs_ms']:.1f} ms")
    _print_files(files)


def _pair(text: str, option: str) -> tuple[int, int]:
    """``"9x6"`` → ``(9, 6)``."""
    from gaitscope.errors import InvalidInput

    try:
        a, b = (int(v) for v in text.lower().replace("×", "x").split("x"))
    except ValueError:
        raise InvalidInput(f"expected COLUMNSxROWS, got {text!r}", source=option,
                           field=option) from None
    return a, b


def _floats(text: str, option: str) -> list[float]:
    from gaitscope.errors import InvalidInput

    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InvalidInput(f"expected comma-separated numbers, got {text!r}", source=option,
                           field=option) from None


@app.command()
def calibrate(
    folder: Annotated[Path, typer.Argument(help="Calibration folder: intrinsic/<camera>/ "
                                           "(images, or intrinsic/<camera>.mp4), "
                                           "extrinsic/<camera>/ (synchronised board views, "
                                           "same file name = same moment), optional "
                                           "rod/<camera>.png.")],
    out: Annotated[Path, typer.Option(help="Calibration TOML to write (Pose2Sim/anipose "
                                           "layout); the report goes beside it.")]
    = Path("calibration.toml"),
    board: Annotated[str, typer.Option(help="checkerboard or charuco.")] = "checkerboard",
    inner_corners: Annotated[str, typer.Option(help="Inner corners, COLUMNSxROWS.")] = "9x6",
    square_mm: Annotated[float, typer.Option(help="Side of a board square, mm.")] = 60.0,
    rod_mm: Annotated[str, typer.Option(help="Rod marker positions from its first, mm.")]
    = "0,250,500,750,1000",
    scale: Annotated[str, typer.Option(help="Metric scale from the 'board' (the rod is a "
                                            "check) or the 'rod'.")] = "board",
    report: Annotated[Path | None, typer.Option(help="Report JSON (default: "
                                                     "<out>_report.json).")] = None,
) -> None:
    """Calibrate a camera rig: intrinsics, extrinsics (bundle-adjusted), rod world frame."""
    from gaitscope.pipelines.calibrate import (
        calibrate_folder,
        calibration_summary,
        write_calibration,
    )

    spacing = [v / 1000.0 for v in _floats(rod_mm, "--rod-mm")]
    with console.status("calibrating…"):
        result = calibrate_folder(folder, board=board,
                                  inner_corners=_pair(inner_corners, "--inner-corners"),
                                  square_m=square_mm / 1000.0, rod_spacing_m=spacing,
                                  scale=scale)
        files = write_calibration(result, out, report)
    summary = calibration_summary(result)
    table = Table(title=f"{folder} — {len(result.rig)} camera(s)", title_justify="left")
    for col in ("camera", "views", "rejected", "RMS px", "fx ± px", "coverage", "position m"):
        table.add_column(col, justify="left" if col == "camera" else "right")
    for name, rep in summary["cameras"].items():
        fx = rep["parameters"]["fx"]
        table.add_row(name, str(rep["views_used"]), str(len(rep["rejected_views"])),
                      f"{rep['rms_px']:.3f}", f"{fx:.1f} ± {rep['uncertainty']['fx']:.1f}",
                      f"{100 * rep['coverage']:.0f} %",
                      ", ".join(f"{v:.3f}" for v in rep["position_m"]))
    console.print(table)
    if "extrinsic" in summary:
        ex = summary["extrinsic"]
        console.print(f"extrinsics: {ex['rms_px']:.3f} px RMS after bundle adjustment "
                      f"({ex['initial_rms_px']:.3f} px before); shared views "
                      + ", ".join(f"{k} {v}" for k, v in ex["shared_views"].items()))
    if "rod" in summary:
        rod = summary["rod"]
        console.print(f"rod: world frame at its first marker; its length agrees with the "
                      f"board to {100 * abs(1 / rod['scale_ratio'] - 1):.2f} % "
                      f"(residual {rod['residual_rms_mm']:.2f} mm RMS)")
    for w in summary["warnings"]:
        console.print(f"[yellow]warning:[/] {w}")
    _print_files(files)


@app.command()
def mocap(
    calibration: Annotated[Path, typer.Option(help="The rig's calibration TOML (from "
                                                   "gaitscope calibrate).")],
    tracks: Annotated[Path | None, typer.Option(
        help="2D tracks of every camera: a gaitscope track file (.npz).")] = None,
    keypoints: Annotated[list[Path] | None, typer.Option(
        "--keypoints", help="An OpenPose JSON folder per camera, in the calibration's "
                            "camera order (repeat the option).")] = None,
    rate_hz: Annotated[float | None, typer.Option(
        help="Frame rate of OpenPose JSON (which stores none).")] = None,
    drop: Annotated[Path | None, typer.Option(
        help="The dropped object's 2D tracks (.npz): synchronises the cameras and levels "
             "the floor with gravity.")] = None,
    offsets_ms: Annotated[str | None, typer.Option(
        help="Known camera start offsets, ms, comma-separated (instead of --drop).")] = None,
    subject: Annotated[Path | None, typer.Option(
        help="A C3D holding the subject's measurements (e.g. the static trial).")] = None,
    measure: Annotated[list[str] | None, typer.Option(
        "--measure", help="A subject measurement in mm, e.g. --measure leg_length_l=940.")]
    = None,
    cutoff_hz: Annotated[float, typer.Option(help="Low-pass before the analysis, Hz.")] = 6.0,
    people: Annotated[bool, typer.Option(
        "--people", help="OpenPose input: capture every person (associated across cameras "
                         "and over time), each into out/person_N.")] = False,
    out: Annotated[Path, typer.Option(help="Folder for the 3D trial and its analysis.")]
    = Path("mocap"),
) -> None:
    """Reconstruct 3D trajectories from 2D tracks and a calibration, then analyse the walk."""
    from gaitscope import io
    from gaitscope.errors import InvalidInput
    from gaitscope.pipelines.mocap import run_mocap, write_mocap

    if (tracks is None) == (not keypoints):
        raise InvalidInput("give either --tracks or --keypoints (one folder per camera)",
                           source="mocap", field="tracks")
    rig = io.read(calibration)
    if type(rig).__name__ != "CameraRig":
        raise InvalidInput(f"holds a {type(rig).__name__}, not a calibration",
                           source=calibration, field="calibration")
    if people:
        _mocap_people(rig, keypoints or [], rate_hz, drop, offsets_ms, cutoff_hz, out,
                      calibration)
        return
    if tracks is not None:
        source = str(tracks)
        kp = io.read(tracks)
    else:
        from gaitscope.io.openpose import read_openpose

        if rate_hz is None:
            raise InvalidInput("OpenPose JSON stores no frame rate; give --rate-hz",
                               source="mocap", field="rate_hz")
        source = ", ".join(str(k) for k in keypoints)
        import dataclasses

        kp = read_openpose(list(keypoints), rate_hz=rate_hz)
        if kp.n_cameras == len(rig):               # folders are in the rig's camera order
            kp = dataclasses.replace(kp, camera_names=rig.names)
    if type(kp).__name__ != "Keypoints2D":
        raise InvalidInput(f"holds a {type(kp).__name__}, not 2D tracks", source=source,
                           field="tracks")
    drop_kp = io.read(drop) if drop is not None else None
    offsets = None if offsets_ms is None else \
        [v / 1000.0 for v in _floats(offsets_ms, "--offsets-ms")]
    subj = None
    if subject is not None:
        subj = io.read(subject)
        subj = getattr(subj, "subject", None)
        if subj is None:
            raise InvalidInput("holds no subject measurements", source=subject,
                               field="PROCESSING")
    with console.status("reconstructing and analysing…"):
        result = run_mocap(kp, rig, drop=drop_kp, offsets_s=offsets, subject=subj,
                           measurements=_measurements(measure or []) or None,
                           cutoff_hz=cutoff_hz, source=source)
        files = write_mocap(result, out, calibration=calibration)
    q = result.quality
    console.print(f"{len(rig)} cameras, offsets "
                  + ", ".join(f"{v:.1f}" for v in q["offsets_ms"]) + " ms; reprojection "
                  f"median {q['reprojection_px_median']:.2f} px, 95 % "
                  f"{q['reprojection_px_p95']:.2f} px")
    if q["gravity_m_s2"] is not None:
        console.print(f"dropped object: g = {q['gravity_m_s2']:.2f} m/s² (scale check), "
                      f"floor levelled by {q['levelled_by_deg']:.2f}°")
    cov = q["coverage_pct"]
    console.print(f"{len(cov)} points, seen {min(cov.values()):.0f}–{max(cov.values()):.0f} % "
                  "of frames")
    a = result.analysis
    p = a.parameters
    console.print(f"{a.model} angles; speed {p.speed_m_s:.3f} m/s, cadence "
                  f"{p.cadence_steps_min:.1f} steps/min, {len(a.trial.events)} events")
    _print_files(files)


def _mocap_people(rig, keypoints: list[Path], rate_hz: float | None, drop: Path | None,
                  offsets_ms: str | None, cutoff_hz: float, out: Path,
                  calibration: Path) -> None:
    """``gaitscope mocap --people``: every person of OpenPose folders."""
    from gaitscope import io
    from gaitscope.errors import InvalidInput
    from gaitscope.io.openpose import read_openpose_people
    from gaitscope.pipelines.mocap import run_mocap_people, write_mocap

    if not keypoints or rate_hz is None:
        raise InvalidInput("--people needs --keypoints (one OpenPose folder per camera) and "
                           "--rate-hz", source="mocap", field="people")
    offsets = None
    if drop is not None:
        from gaitscope.camera.sync import DropSync

        d = io.read(drop)
        offsets = DropSync().fit(d, d.rate_hz).offsets_s_
    elif offsets_ms is not None:
        offsets = [v / 1000.0 for v in _floats(offsets_ms, "--offsets-ms")]
    with console.status("associating people and reconstructing…"):
        detections, names = read_openpose_people(keypoints)
        results = run_mocap_people(detections, names, rig, rate_hz=rate_hz, offsets_s=offsets,
                                   cutoff_hz=cutoff_hz)
        written = [write_mocap(r, out / f"person_{k + 1}", calibration=calibration)
                   for k, r in enumerate(results)]
    console.print(f"{len(results)} people found in {len(rig)} cameras")
    for k, (r, files) in enumerate(zip(results, written, strict=True)):
        p = r.analysis.parameters
        console.print(f"person {k + 1}: {r.analysis.model} angles, speed {p.speed_m_s:.2f} m/s, "
                      f"{len(r.analysis.trial.events)} events → {files[0].parent}")


@app.command()
def keypoints(
    video: Annotated[Path, typer.Argument(help="A video file or a folder of images.")],
    out: Annotated[Path, typer.Option(help="OpenPose JSON folder to write.")]
    = Path("keypoints"),
    rate_hz: Annotated[float | None, typer.Option(
        help="Frame rate (default: the video's; 30 for an image folder).")] = None,
) -> None:
    """2D pose keypoints of a video with MediaPipe Pose (offline; the [pose] extra)."""
    from gaitscope import io
    from gaitscope.detect.pose import MediaPipePose, detect_frames
    from gaitscope.io.video import iter_frames, video_info

    rate = rate_hz if rate_hz is not None else \
        (30.0 if video.is_dir() else video_info(video).rate_hz)
    backend = MediaPipePose()
    with console.status("detecting…"):
        kp = detect_frames(backend, iter_frames(video), rate_hz=rate,
                           camera_name=video.stem if video.is_file() else video.name)
        backend.close()
        io.write(out, kp)
    seen = np.isfinite(kp.xy[0, :, :, 0]).any(axis=1).mean()
    console.print(f"{kp.n_frames} frames, a person in {100 * seen:.0f} %; wrote {out}")


@app.command()
def walkway(
    pressure: Annotated[Path, typer.Option(help="The walkway's pressure export (.asf).")],
    camera: Annotated[Path, typer.Option(help="Calibration TOML of the camera facing it.")],
    corners: Annotated[Path, typer.Option(
        help="JSON of the frame corners in the image: {\"a\": [u, v], \"b\": …, \"c\": …, "
             "\"d\": …} pixels.")],
    keypoints: Annotated[Path | None, typer.Option(
        help="OpenPose JSON folder of the camera's 2D joints.")] = None,
    video: Annotated[Path | None, typer.Option(
        help="Or the camera's video (2D joints by MediaPipe, the [pose] extra).")] = None,
    rate_hz: Annotated[float, typer.Option(help="Camera frame rate.")] = 30.0,
    side: Annotated[str, typer.Option(help="R: camera on the walker's right; L: left.")]
    = "R",
    smooth: Annotated[bool, typer.Option(
        "--smooth/--raw", help="Low-pass the feet distance (3 Hz) and the foot tracks "
                               "(4 Hz) for detector keypoints; --raw as the paper.")] = False,
    fit: Annotated[bool, typer.Option(
        "--fit/--no-fit", help="Also the least-squares bone lengths over the pass.")] = True,
    out: Annotated[Path, typer.Option(help="Folder for bones.json.")] = Path("walkway"),
) -> None:
    """Bone lengths from one camera fused with a pressure walkway (seed 000)."""
    from gaitscope import io
    from gaitscope.errors import InvalidInput
    from gaitscope.pipelines.walkway import read_corners, run_walkway, write_walkway

    if (keypoints is None) == (video is None):
        raise InvalidInput("give either --keypoints or --video", source="walkway",
                           field="keypoints")
    cam = _intrinsics(camera)
    px = read_corners(corners)
    mat = io.read(pressure)
    with console.status("fusing the walkway and the camera…"):
        if keypoints is not None:
            from gaitscope.io.openpose import read_openpose

            kp = read_openpose(keypoints, rate_hz=rate_hz)
        else:
            from gaitscope.detect.pose import MediaPipePose, detect_frames
            from gaitscope.io.video import iter_frames

            kp = detect_frames(MediaPipePose(), iter_frames(video), rate_hz=rate_hz)
        result = run_walkway(mat, kp, cam, px, side=side, fit_pass=fit,
                             distance_cutoff_hz=3.0 if smooth else None,
                             stance_cutoff_hz=4.0 if smooth else None)
        files = write_walkway(result, out)
    console.print(f"T1 = {result.t1_s:.3f} s (walkway time of the first camera frame); "
                  f"eq. (2) deviation {100 * result.eq2_deviation:.2f} %; "
                  f"{len(result.steps)} steps, {len(result.frames)} equal-load frames")
    table = Table(title="bone lengths, mm", title_justify="left")
    table.add_column("bone")
    table.add_column("seed 000 (median over frames)", justify="right")
    table.add_column("least squares ± SD", justify="right")

    def mm(v) -> str:
        return "—" if v is None or not np.isfinite(v) else f"{1e3 * v:.1f}"

    fit_l, fit_sd = result.fit_lengths_m or {}, result.fit_sd_m or {}
    for bone in dict.fromkeys([*result.paper_lengths_m, *fit_l]):
        ls = mm(fit_l.get(bone))
        if ls != "—":
            ls += f" ± {mm(fit_sd.get(bone))}"
        table.add_row(bone.replace("_", " "), mm(result.paper_lengths_m.get(bone)), ls)
    console.print(table)
    for note in result.notes:
        console.print(f"[yellow]note:[/] {note}")
    _print_files(files)


def _intrinsics(path: Path):
    from gaitscope import io

    return io.read_rig(path, field="intrinsics")[0]


@app.command("rgbd-map")
def rgbd_map(
    color: Annotated[Path, typer.Option(help="Folder of colour frames of the room.")],
    depth: Annotated[Path, typer.Option(help="Folder of 16-bit depth PNGs, same count.")],
    intrinsics: Annotated[Path, typer.Option(help="Calibration TOML of the colour camera.")],
    out: Annotated[Path, typer.Option(help="The map file to write (.npz).")] = Path("map.npz"),
    poses: Annotated[Path | None, typer.Option(
        help="Camera poses, one TUM row per frame (id tx ty tz qx qy qz qw, camera → "
             "world); without it poses are chained frame to frame from the first.")] = None,
    depth_scale: Annotated[float, typer.Option(help="Depth units per metre.")] = 1000.0,
) -> None:
    """Build the room's keyframe map (ORB features with 3D points, floor plane)."""
    from gaitscope.pipelines.rgbd import build_map, read_frames, read_poses
    from gaitscope.rgbd import save_map

    cam = _intrinsics(intrinsics)
    with console.status("building the map…"):
        colors, depths = read_frames(color, depth, depth_scale=depth_scale)
        known = read_poses(poses, len(colors)) if poses is not None else None
        builder = build_map(colors, depths, cam, poses=known)
        m = builder.map_
        save_map(m, out)
    floor = ("none found" if not np.isfinite(m.floor_normal).all() else
             f"normal ({', '.join(f'{v:.3f}' for v in m.floor_normal)}), "
             f"offset {m.floor_offset_m:.3f} m")
    console.print(f"{len(colors)} frames → {len(m.keyframe_frames)} keyframes, "
                  f"{len(m.points_m)} map points; floor {floor}")
    console.print(f"wrote {out}")


@app.command()
def rgbd(
    color: Annotated[Path, typer.Option(help="Folder of colour frames.")],
    depth: Annotated[Path, typer.Option(help="Folder of 16-bit depth PNGs registered to "
                                             "the colour camera.")],
    intrinsics: Annotated[Path, typer.Option(help="Calibration TOML of the colour camera.")],
    keypoints: Annotated[Path, typer.Option(help="OpenPose JSON folder of the 2D joints.")],
    map_file: Annotated[Path | None, typer.Option(
        "--map", help="The room's map (gaitscope rgbd-map) for a moving camera; without "
                      "it the camera is taken as still.")] = None,
    rate_hz: Annotated[float, typer.Option(help="Frame rate.")] = 30.0,
    depth_scale: Annotated[float, typer.Option(help="Depth units per metre.")] = 1000.0,
    mask: Annotated[bool, typer.Option(help="Seed 001's human mask in relocalization.")]
    = True,
    out: Annotated[Path, typer.Option(help="Folder for the results.")] = Path("rgbd"),
) -> None:
    """3D lower limb from one RGB-D camera in a fixed world frame, then the gait analysis."""
    from gaitscope.io.openpose import read_openpose
    from gaitscope.pipelines.rgbd import read_frames, run_rgbd, write_rgbd
    from gaitscope.rgbd import load_map

    cam = _intrinsics(intrinsics)
    kf_map = load_map(map_file) if map_file is not None else None
    with console.status("processing the RGB-D frames…"):
        colors, depths = read_frames(color, depth, depth_scale=depth_scale)
        kp = read_openpose(keypoints, rate_hz=rate_hz)
        result = run_rgbd(colors, depths, kp, cam, keyframe_map=kf_map,
                          mask_margin=0.1 if mask else None)
        files = write_rgbd(result, out)
    modes = ", ".join(f"{m} {n}" for m, n in zip(*np.unique(result.modes, return_counts=True),
                                                  strict=True))
    console.print(f"{len(result.modes)} frames ({modes}); {np.median(result.latency_ms):.1f} ms "
                  f"per frame (median; localization {np.median(result.localization_ms):.1f} ms)")
    if result.analysis is not None:
        p = result.analysis.parameters
        console.print(f"speed {p.speed_m_s:.3f} m/s, cadence {p.cadence_steps_min:.1f} "
                      f"steps/min, {len(result.analysis.trial.events)} events")
    for note in result.notes:
        console.print(f"[yellow]note:[/] {note}")
    _print_files(files)


@app.command()
def simulate(
    scene: Annotated[str, typer.Option(help="stereo (seed 002), rgbd (seed 001), walkway "
                                            "(seed 000) or cohort (seed 001's 16 × 6 × 8).")]
    = "stereo",
    out: Annotated[Path, typer.Option(help="Folder for the scene's files.")] = Path("sim_out"),
    seed: Annotated[int, typer.Option(help="Random seed: the same seed, the same output.")] = 0,
    pattern: Annotated[str, typer.Option(help="Gait pattern: normal, in_toeing, out_toeing, "
                                              "drop_foot, supination, pronation.")] = "normal",
    subjects: Annotated[int, typer.Option(help="Cohort: number of subjects.")] = 16,
    repeats: Annotated[int, typer.Option(help="Cohort: repeats per pattern.")] = 8,
) -> None:
    """Render the digital twin's subjects into a lab's sensors, with ground truth."""
    from rich.progress import Progress

    from gaitscope.sim.scenes import make_scene, write_scene

    if scene == "cohort":
        from gaitscope import io
        from gaitscope.sim.cohort import cohort
        from gaitscope.sim.patterns import PATTERNS

        out.mkdir(parents=True, exist_ok=True)
        total = subjects * len(PATTERNS) * repeats
        with Progress(console=console) as progress:
            task = progress.add_task("simulating the cohort", total=total)
            for item in cohort(subjects, PATTERNS, repeats, seed=seed):
                name = f"S{item.subject + 1:02d}_{item.pattern}_{item.repeat + 1:02d}.c3d"
                io.write(out / name, item.trial)
                progress.advance(task)
        console.print(f"wrote {total} trials (C3D: markers, true angles, events) to {out}")
        return
    options = {"stereo": {"calibration_views": 12, "extrinsic_views": 10},
               "rgbd": {"survey_frames": 72}}.get(scene, {})
    with console.status(f"rendering the {scene} scene…"):
        result = make_scene(scene, seed=seed, pattern=pattern, **options)
        files = write_scene(result, out)
    console.print(f"{result.name} scene: {result.trial}")
    for f in files:
        console.print(f"  {f}")


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="Folder for the demo's outputs.")] = Path("demo_out"),
) -> None:
    """Simulate a walking subject, write it in every format, read it back and analyse it."""
    from gaitscope.pipelines.demo import run_demo

    with console.status("simulating and analysing the demo walk…"):
        result = run_demo(out)
    table = Table(title="gaitscope demo — a simulated normal walk", title_justify="left")
    for col in ("quantity", "measured", "truth", "error"):
        table.add_column(col, justify="left" if col == "quantity" else "right")
    for row in result.rows:
        table.add_row(*row)
    console.print(table)
    from gaitscope.report import write_report

    with console.status("writing the report…"):
        report = write_report(Path(out) / "analysis", Path(out) / "report.html",
                              title="Gait report — gaitscope demo")
    _print_files([*result.files, report])
    console.print(f"report: {report}")


@app.command()
def report(
    result_dir: Annotated[Path, typer.Argument(
        help="A result folder of analyze, mocap, rgbd, walkway or demo (or a session "
             "folder holding several).")],
    out: Annotated[Path, typer.Option(help="The HTML file to write.")] = Path("report.html"),
    model: Annotated[Path | None, typer.Option(
        help="A model of 'gaitscope classify train': adds the gait class and its "
             "scores (RGB-D results).")] = None,
    title: Annotated[str | None, typer.Option(help="Page title.")] = None,
    pdf: Annotated[Path | None, typer.Option(help="Also write the figures and tables "
                                                   "to this PDF.")] = None,
) -> None:
    """A self-contained clinical gait report (HTML, opens offline) of a result folder."""
    from gaitscope.report import write_pdf, write_report

    with console.status("building the report…"):
        files = [write_report(result_dir, out, model=model, title=title)]
        if pdf is not None:
            files.append(write_pdf(result_dir, pdf, model=model))
    _print_files(files)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``gaitscope`` console script.

    Usage errors and ``--help`` are handled by typer (exit 2 and 0); gaitscope's own
    errors become one line and exit 2; anything else one line and exit 1.
    """
    command = typer.main.get_command(app)
    try:
        command.main(args=argv, prog_name="gaitscope", standalone_mode=True)
    except GaitscopeError as exc:
        sys.stderr.write(f"gaitscope: error: {_one_line(str(exc))}\n")
        sys.exit(2)
    except Exception as exc:  # last resort: never a traceback for a user
        if os.environ.get("GAITSCOPE_DEBUG"):
            raise
        sys.stderr.write(f"gaitscope: internal error: {type(exc).__name__}: "
                         f"{_one_line(str(exc))} (set GAITSCOPE_DEBUG=1 for details)\n")
        sys.exit(1)


if __name__ == "__main__":  # pragma: no cover
    main()
