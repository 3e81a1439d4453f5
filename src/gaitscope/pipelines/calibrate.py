"""Calibrating a camera rig: a folder of board and rod images → calibration TOML + report.

The folder's layout and the calibration itself are :mod:`gaitscope.camera.rig`'s
(intrinsics per camera, bundle-adjusted extrinsics, the rod's world frame and scale
check, seed 002 §5.1).  This set-up writes the rig as calibration TOML (Pose2Sim /
anipose layout) and its checks as a JSON report beside it (``<name>_report.json``),
which ``gaitscope mocap`` carries into its own report.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gaitscope import io
from gaitscope.camera.rig import RigCalibration, calibrate_folder, rig_report
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_path
from gaitscope.pipelines.setup import (
    Input,
    Option,
    Output,
    Setup,
    Summary,
    SummaryTable,
    default_of,
)
from gaitscope.results import write_calibration_report
from gaitscope.results.layout import calibration_report_path

__all__ = ["write_calibration", "parse_pair", "parse_floats", "SETUP"]


def write_calibration(result: RigCalibration, toml_path: str | os.PathLike[str],
                      report_path: str | os.PathLike[str] | None = None) -> list[Path]:
    """Write the rig as calibration TOML and its report as JSON (default beside it:
    ``<name>_report.json``); returns the files.  The report is staged first, so a
    failure leaves neither file."""
    toml_path = Path(toml_path)
    report = Path(report_path) if report_path is not None \
        else calibration_report_path(toml_path)
    for folder in {toml_path.parent, report.parent}:
        folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(report) as tmp:
        write_calibration_report(toml_path, rig_report(result), tmp)
        io.write(toml_path, result.rig)
    return [toml_path, report]


def parse_pair(text: str, option: str) -> tuple[int, int]:
    """``"9x6"`` → ``(9, 6)``."""
    try:
        a, b = (int(v) for v in text.lower().replace("×", "x").split("x"))
    except ValueError:
        raise InvalidInput(f"expected COLUMNSxROWS, got {text!r}", source="calibrate",
                           field=option) from None
    return a, b


def parse_floats(text: str, option: str) -> list[float]:
    """``"0,250,500"`` → ``[0.0, 250.0, 500.0]``."""
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InvalidInput(f"expected comma-separated numbers, got {text!r}",
                           source="calibrate", field=option) from None


def _read(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> Path:
    return inputs["folder"]


def _compute(folder: Path, options: Mapping[str, Any]) -> RigCalibration:
    spacing = [v / 1000.0 for v in parse_floats(options["rod_mm"], "rod_mm")]
    return calibrate_folder(folder, board=options["board"],
                            inner_corners=parse_pair(options["inner_corners"],
                                                     "inner_corners"),
                            square_m=options["square_mm"] / 1000.0, rod_spacing_m=spacing,
                            scale=options["scale"])


def _write(result: RigCalibration, out: Path, options: Mapping[str, Any]) -> list[Path]:
    return write_calibration(result, out, options["report"])


def _summary(result: RigCalibration, inputs: Mapping[str, Any]) -> Summary:
    report = rig_report(result)
    table = SummaryTable(f"{inputs['folder']} — {len(result.rig)} camera(s)",
                         ("camera", "views", "soft", "RMS px", "focal px", "± 3σ %",
                          "coverage", "position m"))
    for name, rep in report["cameras"].items():
        table.rows.append((name, f"{rep['views_used']}/{rep['views_found']}",
                           str(len(rep["views_soft"])), f"{rep['rms_px']:.3f}",
                           f"{rep['parameters']['fx']:.1f}",
                           f"{rep['focal_uncertainty_pct']:.2f}",
                           f"{100 * rep['coverage']:.0f} %",
                           ", ".join(f"{v:.2f}" for v in rep["position_m"])))
    out = Summary([table], notes=list(report["warnings"]))
    if "extrinsic" in report:
        ex = report["extrinsic"]
        out.lines.append(f"extrinsics: {ex['rms_px']:.3f} px RMS after bundle adjustment "
                         f"({ex['initial_rms_px']:.3f} px before); shared views "
                         + ", ".join(f"{k} {v}" for k, v in ex["shared_views"].items()))
    if "rod" in report:
        rod = report["rod"]
        out.lines.append(f"rod: world frame at its first marker; its length agrees with the "
                         f"board to {100 * abs(1 / rod['scale_ratio'] - 1):.2f} % "
                         f"(residual {rod['residual_rms_mm']:.2f} mm RMS)")
    return out


_INNER = default_of(calibrate_folder, "inner_corners")

SETUP = Setup(
    name="calibrate",
    help="Calibrate a camera rig: intrinsics, extrinsics (bundle-adjusted), rod world frame.",
    inputs=(
        Input("folder", "Calibration folder: intrinsic/<camera>/ (images, or "
              "intrinsic/<camera>.mp4), extrinsic/<camera>/ (synchronised board views, same "
              "file name = same moment), optional rod/<camera>.png.", kind="folder",
              required=True, argument=True),
    ),
    options=(
        Option("board", "Calibration board.", default_of(calibrate_folder, "board"), str,
               choices=("checkerboard", "charuco")),
        Option("inner_corners", "Inner corners of the board, COLUMNSxROWS.",
               f"{_INNER[0]}x{_INNER[1]}", str),
        Option("square_mm", "Side of a board square, mm.",
               1000.0 * default_of(calibrate_folder, "square_m"), bounds=(0.0, 1000.0)),
        Option("rod_mm", "Rod marker positions from its first, mm, comma-separated.",
               ",".join(f"{1000 * v:g}" for v in default_of(calibrate_folder,
                                                             "rod_spacing_m")), str),
        Option("scale", "Metric scale from the 'board' (the rod is a check) or the 'rod'.",
               default_of(calibrate_folder, "scale"), str, choices=("board", "rod")),
        Option("report", "Report JSON (default: <out>_report.json).", None, str, path=True),
    ),
    output=Output(Path("calibration.toml"), "Calibration TOML to write (Pose2Sim/anipose "
                  "layout); the report goes beside it.", folder=False, suffixes=(".toml",)),
    kind=None,
    read=_read,
    compute=_compute,
    write=_write,
    summary=_summary,
    status="calibrating…",
)
"""Calibrating a camera rig."""
