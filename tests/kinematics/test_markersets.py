"""Other labs' marker sets on the digital twin and on OpenSim's example, and lab maps."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope import io
from gaitscope.data import Motion
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.markersets import fit_marker_set, read_marker_set
from gaitscope.pipelines.analyze import analyze_trial
from gaitscope.sim import walk as twin_walk
from gaitscope.sim.subject_walk import static_trial
from tests.conftest import shared_file


@pytest.fixture(scope="module")
def twin():
    walk = twin_walk(duration_s=3.0)
    return walk, static_trial(rate_hz=walk.motion.rate_hz)


def _with_medial(motion: Motion) -> Motion:
    """The twin with medial knee and ankle markers: each lateral one mirrored through
    its joint centre (so the mid-point is the true centre)."""
    add = {f"{j}_med_{s}": 2 * motion[f"{j}_{s}"] - motion[f"{j}_lat_{s}"]
           for j in ("knee", "ankle") for s in "lr"}
    return motion.with_points(np.stack(list(add.values()), axis=1), list(add))


def _named(motion: Motion, names: dict[str, str]) -> Motion:
    """``motion`` with only the points of ``names``, renamed."""
    keep = [n for n in motion.names if n in names]
    return motion.select(keep).rename({n: names[n] for n in keep})


HELEN_HAYES = {"asis_l": "L.ASIS", "asis_r": "R.ASIS", "sacrum": "V.Sacral",
               **{f"{c}_{s}": f"{s.upper()}.{h}" for s in "lr" for c, h in (
                   ("thigh_wand", "Thigh"), ("knee_lat", "Knee"), ("tibia_wand", "Shank"),
                   ("ankle_lat", "Ankle"), ("heel", "Heel"), ("toe", "Toe"))}}


def test_helen_hayes_names_give_the_same_angles_as_plug_in_gait(twin):
    walk, _ = twin
    ours = analyze_trial(walk, marker_diameter_m=0.0)
    hh = walk.replace(motion=_named(walk.motion, HELEN_HAYES))
    theirs = analyze_trial(hh, marker_diameter_m=0.0)
    assert theirs.marker_set["key"] == "helen_hayes" and theirs.model == "plug-in-gait"
    np.testing.assert_allclose(theirs.trial.angles.deg, ours.trial.angles.deg, atol=1e-9)


def _opensim(motion: Motion, *, static: bool) -> Motion:
    """The twin as OpenSim's example names it: thigh and shank clusters (the joint
    centres and wands stand in for cluster markers: rigid with the segment), medial and
    lateral knee and ankle markers in the static only."""
    names = {"asis_l": "L.ASIS", "asis_r": "R.ASIS", "sacrum": "V.Sacral"}
    for s in "lr":
        S = s.upper()
        names.update({f"hip_{s}": f"{S}.Thigh.Upper", f"thigh_wand_{s}": f"{S}.Thigh.Front",
                      f"knee_{s}": f"{S}.Thigh.Rear", f"tibia_wand_{s}": f"{S}.Shank.Front",
                      f"ankle_{s}": f"{S}.Shank.Rear", f"heel_{s}": f"{S}.Heel",
                      f"toe_{s}": f"{S}.Toe.Tip"})
        if static:
            names.update({f"knee_lat_{s}": f"{S}.Knee.Lat", f"knee_med_{s}": f"{S}.Knee.Med",
                          f"ankle_lat_{s}": f"{S}.Ankle.Lat",
                          f"ankle_med_{s}": f"{S}.Ankle.Med"})
    m = _with_medial(motion)
    m = m.with_points(np.stack([m[f"knee_{s}"] for s in "lr"], axis=1),
                      ["shank_upper_l", "shank_upper_r"])
    names.update({"shank_upper_l": "L.Shank.Upper", "shank_upper_r": "R.Shank.Upper"})
    return _named(m, names)


def test_opensim_names_rebuild_the_knee_and_ankle_from_the_static(twin):
    walk, static = twin
    w = walk.replace(motion=_opensim(walk.motion, static=False))
    s = static.replace(motion=_opensim(static.motion, static=True))
    result = analyze_trial(w, s, marker_diameter_m=0.0)
    assert result.model == "plug-in-gait (medial knee and ankle markers, rebuilt from the " \
                           "static)"                           # the twin knows leg length
    assert set(result.marker_set["rebuilt_from_static"]) == {
        f"{s}{t}" for s in "LR" for t in ("KNE", "KNM", "ANK", "MED")}
    for s in "lr":
        # the mid-point of the rebuilt markers is the true knee centre, so knee flexion
        # is off only by the thigh axis through the Davis hip (21 mm from the twin's):
        # measured 0.87° (L), 0.96° (R) RMSE
        d = result.trial.angles[f"knee_flexion_{s}"] - walk.angles[f"knee_flexion_{s}"]
        assert np.sqrt(np.nanmean(d**2)) < 1.2
        rebuilt = result.trial.motion[f"{s.upper()}KNM"]
        truth = 2 * walk.motion[f"knee_{s}"] - walk.motion[f"knee_lat_{s}"]
        assert np.nanmax(np.linalg.norm(rebuilt - truth, axis=1)) < 1e-9


def test_without_the_static_one_error_lists_what_is_missing(twin):
    walk, _ = twin
    w = walk.replace(motion=_opensim(walk.motion, static=False), meta={"source": "w.trc"})
    with pytest.raises(InvalidInput) as e:
        analyze_trial(w)
    assert e.value.field == "markers" and e.value.source == "w.trc"
    text = str(e.value)
    assert "OpenSim" in text and "R.Knee.Lat (right knee, lateral)" in text
    assert "static" in text and "--markers" in text


def test_qualisys_names_behind_a_prefix(twin):
    walk, _ = twin
    names = {"asis_l": "Q_WaistLFront", "asis_r": "Q_WaistRFront", "psis_l": "Q_WaistLBack",
             "psis_r": "Q_WaistRBack"}
    for s in "lr":
        S = s.upper()
        names.update({f"knee_lat_{s}": f"Q_{S}KneeOut", f"knee_med_{s}": f"Q_{S}KneeIn",
                      f"ankle_lat_{s}": f"Q_{S}AnkleOut", f"ankle_med_{s}": f"Q_{S}AnkleIn",
                      f"heel_{s}": f"Q_{S}HeelBack", f"toe_{s}": f"Q_{S}Forefoot2"})
    q = walk.replace(motion=_named(_with_medial(walk.motion), names))
    fit = fit_marker_set(q)
    assert fit.key == "qualisys" and fit.complete and fit.found["LKNM"] == "Q_LKneeIn"


def test_a_lab_map_file(twin, tmp_path):
    walk, _ = twin
    names = {k: f"LAB_{v.replace('.', '_')}" for k, v in HELEN_HAYES.items()}
    lab = walk.replace(motion=_named(walk.motion, names))
    lines = ['name = "our lab"', "[markers]"]
    lines += [f'{pig} = "{names[ours]}"' for pig, ours in (
        ("LASI", "asis_l"), ("RASI", "asis_r"), ("SACR", "sacrum"))]
    lines += [f'{s}{t} = "{names[f"{c}_{s.lower()}"]}"' for s in "LR" for t, c in (
        ("THI", "thigh_wand"), ("KNE", "knee_lat"), ("TIB", "tibia_wand"),
        ("ANK", "ankle_lat"), ("HEE", "heel"), ("TOE", "toe"))]
    (tmp_path / "map.toml").write_text("\n".join(lines))
    ms = read_marker_set(tmp_path / "map.toml")
    result = analyze_trial(lab, marker_diameter_m=0.0, markers=ms)
    assert result.marker_set["name"] == "our lab"
    ours = analyze_trial(walk, marker_diameter_m=0.0)
    np.testing.assert_allclose(result.trial.angles.deg, ours.trial.angles.deg, atol=1e-9)


@pytest.mark.parametrize(("text", "field"), [
    ("[markers]\nLASI = 'a'\nLFOO = 'b'\n", "markers.LFOO"),
    ("[markers]\nLASI = 3\n", "markers.LASI"),
    ("[markers]\nLASI = 'a'\n[clusters]\nthigh_l = ['a', 'b']\n", "clusters.thigh_l"),
    ("[markers\nLASI = 'a'\n", "markers"),
    ("colour = 'red'\n", "colour"),
])
def test_a_bad_map_names_the_file_and_the_key(tmp_path, text, field):
    (tmp_path / "map.toml").write_text(text)
    with pytest.raises(InvalidInput) as e:
        read_marker_set(tmp_path / "map.toml")
    assert e.value.field == field and str(tmp_path / "map.toml") in str(e.value.source)


def test_opensim_example_runs_with_its_static():
    walk = io.read_trial(shared_file("opensim", "subject01_walk1.trc"))
    static = io.read_trial(shared_file("opensim", "subject01_static.trc"))
    result = analyze_trial(walk, static)
    assert result.model == "plug-in-gait (medial knee and ankle markers, rebuilt from the " \
                           "static, Harrington hip centres)"
    assert result.progression["method"] == "facing"          # a treadmill: 2 cm of travel
    assert result.measurements["inter_asis_m"]["source"] == "markers"
    # knee and hip range of motion against OpenSim's inverse kinematics of this walk
    # (subject01_walk1_ik.mot): measured knee 73.4/77.9° vs 71.3/72.3°, hip 40.0/45.4°
    # vs 44.2/43.2° (R/L); the models differ (OpenSim's is scaled to the static)
    ik = io.read(shared_file("opensim", "subject01_walk1_ik.mot"))
    a = result.trial.angles
    for ours, theirs in (("knee_flexion", "knee_angle"), ("hip_flexion", "hip_flexion")):
        for s in "lr":
            rom = np.nanmax(a[f"{ours}_{s}"]) - np.nanmin(a[f"{ours}_{s}"])
            assert abs(rom - np.ptp(ik[f"{theirs}_{s}"])) < 7.0
