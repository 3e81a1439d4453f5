"""Plug-in-Gait-style model: against Vicon's stored PiG outputs, and the digital twin."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.io.c3d import read_c3d
from gaitscope.kinematics._pig_geometry import chord_centre
from gaitscope.kinematics.pig import JOINT_CENTRES, PIG_OUTPUTS, PlugInGait
from gaitscope.sim import walk as twin_walk
from gaitscope.skeleton import PIG_ANGLE_COMPONENTS, pig_label
from tests.conftest import shared_file

# Vicon's PROCESSING:{L,R}StaticPlantFlex / StaticRotOff (rad) as stored in the walks.
BTK_OFFSETS = {"l": (0.1974194347858429, 0.01782941073179245),
               "r": (0.20948314666748047, -0.018381284549832344)}
ZOO_OFFSETS = {"l": (0.19482389092445374, 0.05388475954532623),
               "r": (0.20963004231452942, 0.03750684857368469)}
GAITALYTICS_OFFSETS = {"l": (0.1812664, 0.05324144), "r": (0.12052231, -0.03139673)}

# PiG_Motion-FlatFoot-One: measured RMSE (deg) per output (rows PIG_OUTPUTS, cols X Y Z).
# Vicon processed this walk with an inter-ASIS distance of ~228.7 mm rather than the
# 227.04 mm it stored, hence the ~0.11 deg on the frontal plane of hip and knee.
ONE_MEASURED_DEG = np.array([
    [0.0, 0.0, 0.0], [0.0, 0.0, 0.0],
    [0.0027, 0.1122, 0.0177], [0.0036, 0.1105, 0.0228],
    [0.0114, 0.1009, 0.0373], [0.0142, 0.1050, 0.0275],
    [0.0170, 0.0027, 0.0950], [0.0358, 0.0022, 0.0265],
    [0.0163, 0.0031, 0.0785], [0.0344, 0.0090, 0.0281],
])
# The other walks reproduce Vicon to < 1e-4 deg on every component.
EXACT_BOUND_DEG = 0.001
# Regression bound: each component at most 0.01 deg above what was measured.
MARGIN_DEG = 0.01


def _trial(*parts: str):
    return read_c3d(shared_file("c3d", *parts))


def _rmse(ours, theirs) -> np.ndarray:
    out = np.empty((len(PIG_OUTPUTS), 3))
    for i, label in enumerate(PIG_OUTPUTS):
        for k, name in enumerate(PIG_ANGLE_COMPONENTS[label]):
            out[i, k] = np.sqrt(np.nanmean((ours[name] - theirs[name]) ** 2))
    return out


CASES = {  # walk: (static, marker diameter m, stored offsets, measured-or-None)
    "PiG_Motion-FlatFoot-Hole": (("btk", "PiG_Calibration-FlatFoot-Hole.c3d"), 0.016,
                                 BTK_OFFSETS, None),
    "PiG_Motion-FlatFoot-One": (("btk", "PiG_Calibration-FlatFoot-Hole.c3d"), 0.016,
                                BTK_OFFSETS, ONE_MEASURED_DEG),
    "HC002D06": (("biomechzoo", "HC002D02.c3d"), 0.010, ZOO_OFFSETS, None),
    "HC002D25": (("biomechzoo", "HC002D02.c3d"), 0.010, ZOO_OFFSETS, None),
    "test_small": (None, 0.014, GAITALYTICS_OFFSETS, None),
}
FOLDER = {"PiG_Motion-FlatFoot-Hole": "btk", "PiG_Motion-FlatFoot-One": "btk",
          "HC002D06": "biomechzoo", "HC002D25": "biomechzoo", "test_small": "gaitalytics"}


# HC002D25 turns (its heading is 37° off the lab axis Vicon reads it along): compared
# in Vicon's convention.  The straight walks lie within 0.6° of a lab axis, which the
# walk's own heading then is (kinematics.progression), so the default reproduces Vicon.
TURNING = {"HC002D25"}


@pytest.mark.parametrize("name", list(CASES))
def test_angles_match_vicon_plug_in_gait(name):
    static, diameter_m, offsets, measured = CASES[name]
    walk = _trial(FOLDER[name], f"{name}.c3d")
    model = PlugInGait(flat_foot=True, marker_diameter_m=diameter_m,
                       measurements=dict(walk.subject.parameters), foot_offsets_rad=offsets,
                       progression="lab" if name in TURNING else "walk")
    if static is not None:
        model.calibrate(_trial(*static))
    rmse = _rmse(model.angles(walk), walk.angles)
    bound = np.full_like(rmse, EXACT_BOUND_DEG) if measured is None else measured + MARGIN_DEG
    assert np.all(rmse <= bound), np.round(rmse, 4)


@pytest.mark.parametrize(("static", "walk_name", "diameter_m", "stored"), [
    (("btk", "PiG_Calibration-FlatFoot-Hole.c3d"), ("btk", "PiG_Motion-FlatFoot-Hole.c3d"),
     0.016, BTK_OFFSETS),
    (("biomechzoo", "HC002D02.c3d"), ("biomechzoo", "HC002D06.c3d"), 0.010, ZOO_OFFSETS),
])
def test_static_foot_offsets_match_vicon(static, walk_name, diameter_m, stored):
    walk = _trial(*walk_name)
    model = PlugInGait(flat_foot=True, marker_diameter_m=diameter_m,
                       measurements=dict(walk.subject.parameters))
    model.calibrate(_trial(*static))
    for s in "lr":  # measured: equal to 1e-5 rad
        assert model.plantar_flexion_offset_rad_[s] == pytest.approx(stored[s][0], abs=1e-4)
        assert model.rotation_offset_rad_[s] == pytest.approx(stored[s][1], abs=1e-4)


def test_inter_asis_from_static_markers_when_not_given():
    walk = _trial("btk", "PiG_Motion-FlatFoot-Hole.c3d")
    given = {k: v for k, v in walk.subject.parameters.items() if k != "inter_asis_m"}
    model = PlugInGait(flat_foot=True, measurements=given)
    model.calibrate(_trial("btk", "PiG_Calibration-FlatFoot-Hole.c3d"))
    # Vicon stored 227.043 mm, measured the same way on the static trial (227.052 mm).
    assert model.measurements_["inter_asis_m"] == pytest.approx(0.227043, abs=5e-5)


def test_joint_centres_match_vicon_femur_and_tibia_origins():
    walk = _trial("btk", "PiG_Motion-FlatFoot-Hole.c3d")
    centres = PlugInGait(marker_diameter_m=0.016).joint_centres(walk)
    assert centres.names == JOINT_CENTRES
    for side in "LR":  # Vicon's LFEO / LTIO are its knee and ankle centres; measured 1 µm
        for vicon, ours in (("FEO", "knee"), ("TIO", "ankle")):
            err = np.linalg.norm(walk.motion[f"{side}{vicon}"] - centres[f"{ours}_{side.lower()}"],
                                 axis=1)
            assert np.nanmax(err) < 1e-5


def test_thigh_length_on_real_walk_moves_only_with_the_knee_marker():
    # The hip centre is fixed in the pelvis and the knee centre follows KNE, so skin
    # motion changes the thigh length (Vicon's own centres, which ours equal to 1 µm,
    # do the same): measured 14-17 mm peak-to-peak, 3.6-5.2 mm SD on these walks.
    walk = _trial("btk", "PiG_Motion-FlatFoot-Hole.c3d")
    c = PlugInGait(marker_diameter_m=0.016).joint_centres(walk)
    for s in "lr":
        length = np.linalg.norm(c[f"hip_{s}"] - c[f"knee_{s}"], axis=1)
        assert np.ptp(length) < 0.020
        assert np.std(length) < 0.006


def test_progression_frame_follows_the_walk():
    walk = _trial("btk", "PiG_Motion-FlatFoot-Hole.c3d")  # walks towards lab −X
    frame = PlugInGait(marker_diameter_m=0.016).progression_frame(walk)
    np.testing.assert_allclose(frame, [[-1, 0, 0], [0, -1, 0], [0, 0, 1]], atol=1e-12)


# --- digital twin ---------------------------------------------------------------------
def _twin():
    """The twin with PiG labels, its measurements and its true hip centres (pelvis frame).

    Assumptions: the twin's markers are points (diameter 0) placed exactly at half the
    joint width (``subject.parameters``) from the joint centre along the flexion axis
    (KNE/ANK), and THI/TIB lie in the plane of the joint centres and the lateral marker,
    so the chord function is exact given the right hip centre.
    """
    trial = twin_walk()
    mo = trial.motion
    width = dict(trial.subject.parameters)
    labelled = trial.replace(motion=mo.rename({n: pig_label(n) for n in mo.names}))
    m = labelled.motion
    origin = (m["LASI"] + m["RASI"]) / 2
    y = m["LASI"] - m["RASI"]
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    back = origin - (m["LPSI"] + m["RPSI"]) / 2
    x = back - np.sum(back * y, axis=1, keepdims=True) * y
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    frame = np.stack([x, y, np.cross(x, y)], axis=-1)
    hips = np.stack([np.mean(np.einsum("fji,fj->fi", frame, mo[f"hip_{s}"] - origin), axis=0)
                     for s in "lr"])
    return labelled, mo, width, hips


def test_twin_knee_and_ankle_centres_with_true_hips():
    trial, truth, width, hips = _twin()
    model = PlugInGait(marker_diameter_m=0.0, hip_centres_pelvis_m=hips, measurements=width)
    centres = model.joint_centres(trial)
    for s in "lr":
        for joint in ("hip", "knee", "ankle"):  # tolerance 1 mm (idealised markers)
            err = np.linalg.norm(centres[f"{joint}_{s}"] - truth[f"{joint}_{s}"], axis=1)
            assert np.max(err) < 1e-3, (joint, s, np.max(err))
        thigh = np.linalg.norm(centres[f"hip_{s}"] - centres[f"knee_{s}"], axis=1)
        assert np.ptp(thigh) < 1e-3  # a rigid thigh: constant within 1 mm


def test_twin_with_davis_hips_and_knee_flexion():
    trial, truth, width, _ = _twin()
    model = PlugInGait(marker_diameter_m=0.0, measurements=width)
    centres = model.joint_centres(trial)
    angles = model.angles(trial)
    for s in "lr":
        # The Davis hip is 21 mm from the twin's; its direction error moves the knee
        # centre by at most 4.8 mm and the ankle centre by 1.4 mm (measured).
        for joint, tol_m in (("knee", 6e-3), ("ankle", 2e-3)):
            err = np.linalg.norm(centres[f"{joint}_{s}"] - truth[f"{joint}_{s}"], axis=1)
            assert np.max(err) < tol_m
        d = angles[f"knee_flexion_{s}"] - trial.angles[f"knee_flexion_{s}"]
        assert np.sqrt(np.mean(d**2)) < 0.6  # measured 0.44 deg


def test_chord_centre_right_angle_and_offset():
    hip = np.array([[0.0, 0.1, 0.9]])
    kne = np.array([[0.0, -0.05, 0.5]])
    thi = np.array([[0.03, -0.08, 0.7]])
    j = chord_centre(hip, thi, kne, 0.06)
    assert np.linalg.norm(j - kne) == pytest.approx(0.06)
    assert np.dot((hip - j)[0], (kne - j)[0]) == pytest.approx(0.0, abs=1e-12)
    assert j[0, 1] > kne[0, 1]  # medial of the (right-side-like) lateral marker


# --- validation ----------------------------------------------------------------------
def test_missing_marker_names_the_label():
    trial, _, width, _ = _twin()
    m = trial.motion
    keep = [n for n in m.names if n != "LKNE"]
    broken = trial.replace(motion=m.select(keep))
    model = PlugInGait(measurements=width)
    with pytest.raises(InvalidInput) as err:
        model.angles(broken)
    assert err.value.field == "LKNE"


def test_missing_measurement_names_the_field():
    trial, _, _, _ = _twin()
    with pytest.raises(InvalidInput) as err:
        PlugInGait().joint_centres(trial.replace(subject=None))
    assert err.value.field == "leg_length_l_m"


def test_canonical_marker_names_are_accepted():
    trial, truth, width, _ = _twin()
    meas = width
    canonical = trial.replace(motion=truth)
    a = PlugInGait(measurements=meas).angles(canonical)
    b = PlugInGait(measurements=meas).angles(trial)
    np.testing.assert_array_equal(a.deg, b.deg)


def test_static_without_a_visible_ankle_marker_cannot_calibrate():
    trial, _, width, _ = _twin()
    m = trial.motion
    pos = m.positions.copy()
    pos[:, m.index("RANK")] = np.nan
    with pytest.raises(CalibrationError):
        PlugInGait(measurements=width).calibrate(trial.replace(motion=replace(m, positions=pos)))
