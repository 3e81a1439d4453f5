"""The ``gaitscope`` command line: a thin typer app over the library.

Every error gaitscope raises on purpose becomes one line on stderr and exit code 2;
nothing else ever prints a traceback (set ``GAITSCOPE_DEBUG=1`` to see one).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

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
    measure: Annotated[list[str] | None, typer.Option(
        "--measure", help="A subject measurement in millimetres overriding the file's, e.g. "
                          "--measure leg_length_l=940 --measure knee_width_r=105 "
                          "(leg_length, knee_width, ankle_width _l/_r, inter_asis, "
                          "asis_trochanter_l/_r).")] = None,
) -> None:
    """Joint angles, gait events, cycles, spatiotemporal parameters and GPS of a trial."""
    from gaitscope import io
    from gaitscope.data import Trial
    from gaitscope.pipelines.analyze import analyze_trial, write_analysis

    def as_trial(path: Path) -> Trial:
        obj = io.read(path)
        if isinstance(obj, Trial):
            return obj
        if type(obj).__name__ == "Motion":
            return Trial(obj)
        from gaitscope.errors import InvalidInput

        raise InvalidInput(f"holds a {type(obj).__name__}, not trajectories", source=path)

    measurements = _measurements(measure or [])
    with console.status("analysing…"):
        walk = as_trial(trial)
        calib = as_trial(static) if static is not None else None
        result = analyze_trial(walk, calib, flat_foot=flat_foot, cutoff_hz=cutoff_hz,
                               marker_diameter_m=None if marker_diameter_mm is None
                               else marker_diameter_mm / 1000.0, measurements=measurements)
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
    console.print("files written:")
    for f in files:
        console.print(f"  {f}")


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
    options = {"calibration_views": 10} if scene == "stereo" else {}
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
    console.print("files written:")
    for f in result.files:
        console.print(f"  {f}")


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
