"""gaitscope's Plug-in-Gait-style model against the PiG outputs stored in Vicon C3D files.

For every (static, walk) pair of ``../shared/data/c3d`` the model is calibrated on the
static trial (flat foot) and run on the walk with the subject measurements of the
walk's ``PROCESSING`` group; the RMSE (degrees) of each X / Y / Z component of the ten
angle outputs against Vicon's stored values is printed, with the static foot offsets
measured next to those Vicon stored.  gaitalytics' ``test_small`` has no static trial:
its stored ``StaticPlantFlex`` / ``StaticRotOff`` are used.  The marker diameter is
``PROCESSING:MarkerDiameter`` where stored (biomechzoo: 10 mm); the BTK files store
none and match 16 mm (their knee and ankle centres are 1 mm more medial with 14 mm),
gaitalytics matches the 14 mm default.  PiG_Motion-FlatFoot-One's ~0.11 deg on the
frontal plane of hip and knee goes away with an inter-ASIS distance of 228.7 mm instead
of the 227.04 mm stored (Vicon seems to have processed it with another value).  The
last line of each pair is the worst component with the default 14 mm, for scale.

Vicon reads pelvis and foot progression along the lab axis nearest the walk; gaitscope
reads them in the walk's own heading, which is that lab axis when the heading lies
within 3° of it (kinematics.progression).  The comparison runs in Vicon's convention
(``progression="lab"``); each pair also prints its worst component with gaitscope's
default: the same on the four straight walks (within 0.6° of a lab axis), different by
design on HC002D25, a turning walk whose heading is 37° off the axis Vicon read it
along.  Runs in a few seconds.

    .venv/bin/python bench/pig_vs_vicon.py
"""

from __future__ import annotations

import time
from pathlib import Path

import ezc3d
import numpy as np

from gaitscope.io.c3d import read_c3d
from gaitscope.kinematics.pig import PIG_OUTPUTS, PlugInGait
from gaitscope.skeleton import PIG_ANGLE_COMPONENTS

C3D = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "c3d"
BTK_STATIC = "btk/PiG_Calibration-FlatFoot-Hole.c3d"
ZOO_STATIC = "biomechzoo/HC002D02.c3d"
PAIRS = (  # (static or None, walk, marker diameter in metres)
    (BTK_STATIC, "btk/PiG_Motion-FlatFoot-Hole.c3d", 0.016),
    (BTK_STATIC, "btk/PiG_Motion-FlatFoot-One.c3d", 0.016),
    (ZOO_STATIC, "biomechzoo/HC002D06.c3d", 0.010),
    (ZOO_STATIC, "biomechzoo/HC002D25.c3d", 0.010),
    (None, "gaitalytics/test_small.c3d", 0.014),
)


def stored_foot_offsets(path: Path) -> dict[str, tuple[float, float]]:
    """Vicon's ``PROCESSING:{L,R}StaticPlantFlex`` / ``StaticRotOff`` (radians) of a file."""
    proc = ezc3d.c3d(str(path))["parameters"]["PROCESSING"]
    value = lambda key: float(np.ravel(proc[key]["value"])[0])  # noqa: E731
    return {s.lower(): (value(f"{s}StaticPlantFlex"), value(f"{s}StaticRotOff")) for s in "LR"}


def rmse_table(model: PlugInGait, walk) -> np.ndarray:
    """RMSE (degrees) against the stored outputs, shape ``(10, 3)`` in PIG_OUTPUTS order."""
    ours = model.angles(walk)
    out = np.full((len(PIG_OUTPUTS), 3), np.nan)
    for i, label in enumerate(PIG_OUTPUTS):
        for k, name in enumerate(PIG_ANGLE_COMPONENTS[label]):
            d = ours[name] - walk.angles[name]
            out[i, k] = np.sqrt(np.nanmean(d**2))
    return out


def main() -> None:
    t_start = time.perf_counter()
    if not C3D.is_dir():
        print(f"no data at {C3D}")
        return
    worst = []
    for static_name, walk_name, diameter_m in PAIRS:
        walk = read_c3d(C3D / walk_name)
        stored = stored_foot_offsets(C3D / walk_name)
        kw = dict(flat_foot=True, measurements=dict(walk.subject.parameters),
                  foot_offsets_rad=stored)
        model = PlugInGait(marker_diameter_m=diameter_m, progression="lab", **kw)
        default = PlugInGait(marker_diameter_m=0.014, progression="lab", **kw)
        heading = PlugInGait(marker_diameter_m=diameter_m, **kw)
        print(f"\n{walk_name}  (static: {static_name or 'none, stored offsets'}; "
              f"markers {diameter_m * 1e3:.0f} mm)")
        if static_name is not None:
            static = read_c3d(C3D / static_name)
            model.calibrate(static)
            default.calibrate(static)
            heading.calibrate(static)
            for s in "lr":
                plantar = model.plantar_flexion_offset_rad_[s]
                rotation = model.rotation_offset_rad_[s]
                print(f"  foot offsets {s}: plantar flexion {plantar:+.5f} (Vicon "
                      f"{stored[s][0]:+.5f}) rad, rotation {rotation:+.5f} (Vicon "
                      f"{stored[s][1]:+.5f}) rad")
        table = rmse_table(model, walk)
        print(f"  {'RMSE deg':<22}{'X':>8}{'Y':>8}{'Z':>8}")
        for label, row in zip(PIG_OUTPUTS, table, strict=True):
            print(f"  {label:<22}" + "".join(f"{v:8.3f}" for v in row))
        worst.append(np.nanmax(table))
        print(f"  worst {np.nanmax(table):.3f} deg; with 14 mm markers "
              f"{np.nanmax(rmse_table(default, walk)):.3f} deg")
        own = rmse_table(heading, walk)
        print(f"  in the walk's own heading (default; {heading.progression_.method}, "
              f"{heading.progression_.heading_deg:.1f}°): worst {np.nanmax(own):.3f} deg")
    print(f"\nworst component over all pairs: {max(worst):.3f} deg "
          f"(goal < 0.25); {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
