"""Session files: a lab's steps in one TOML file, paths relative to it, every key checked;
a lab's example runs as it is on the twin's session of that lab."""

from __future__ import annotations

import json

import pytest

from gaitscope.errors import InvalidInput
from gaitscope.pipelines.labs import LABS
from gaitscope.pipelines.session import example, read_session, run_session, session_options
from gaitscope.pipelines.twin import simulate


def test_steps_in_order_with_paths_relative_to_the_file(tmp_path):
    (tmp_path / "lab").mkdir()
    f = tmp_path / "lab" / "s.toml"
    f.write_text('[calibrate]\nfolder = "calib"\nout = "rig.toml"\nsquare_mm = 25\n\n'
                 '[[mocap]]\ncalibration = "rig.toml"\nkeypoints = ["k/a", "k/b"]\n'
                 'rate_hz = 60\n\n[[mocap]]\ncalibration = "rig.toml"\ntracks = "t.npz"\n')
    steps = read_session(f)
    assert [s.setup.name for s in steps] == ["calibrate", "mocap", "mocap"]
    assert steps[0].inputs == {"folder": tmp_path / "lab" / "calib"}
    assert steps[0].out == tmp_path / "lab" / "rig.toml"
    assert steps[0].options == {"square_mm": 25}
    assert steps[1].inputs["keypoints"] == [tmp_path / "lab" / "k" / "a",
                                           tmp_path / "lab" / "k" / "b"]
    assert steps[2].out == tmp_path / "lab" / "mocap"           # the set-up's default
    assert "#2" in steps[2].where


@pytest.mark.parametrize("text,field", [
    ("[walk]\ntrial = 'w.c3d'\n", "walk"),                       # no such set-up
    ("[analyze]\ntrial = 'w.c3d'\ncutof_hz = 6\n", "cutof_hz"),  # no such key
    ("[analyze]\ntrial = 'w.c3d'\ncutoff_hz = 'six'\n", "cutoff_hz"),
    ("[analyze]\ntrial = 3\n", "trial"),
])
def test_bad_session_files_name_the_key(tmp_path, text, field):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(InvalidInput) as e:
        read_session(f)
    assert e.value.field == field and "s.toml" in str(e.value)
    f.write_text("[analyze\n")
    with pytest.raises(InvalidInput, match="not a valid TOML"):
        read_session(f)
    f.write_text("# nothing\n")
    with pytest.raises(InvalidInput, match="holds no step"):
        read_session(f)


def test_a_batch_takes_the_options_and_leaves_the_inputs(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[walkway]\npressure = "p.asf"\nside = "L"\nout = "o"\n')
    assert session_options(f, "walkway") == ({"side": "L"}, ["pressure", "out"])
    with pytest.raises(InvalidInput, match="one mocap step, found 0"):
        session_options(f, "mocap")


def test_every_labs_example_names_the_files_its_scene_writes():
    from gaitscope.pipelines import SETUPS

    for name, lab in LABS.items():
        steps = read_session_text(example(name))
        assert [s for s in steps] == [st.setup for st in lab.steps], name
        for st in lab.steps:
            assert set(st.inputs) <= {i.name for i in SETUPS[st.setup].inputs}
            assert set(st.options) <= set(SETUPS[st.setup].defaults)


def read_session_text(text: str) -> list[str]:
    import tomllib

    return list(tomllib.loads(text))


def test_the_walkway_labs_example_runs_on_its_simulated_session(tmp_path):
    _, files = simulate("walkway", tmp_path)
    (tmp_path / "session.toml").write_text(example("walkway"))
    (outcome,) = run_session(tmp_path / "session.toml")
    doc = json.loads((tmp_path / "walkway" / "bones.json").read_text())
    assert outcome.out == tmp_path / "walkway" and doc["t1_s"] == pytest.approx(0.137,
                                                                               abs=0.005)
    assert doc["bone_lengths_mm_least_squares"]["thigh"] > 300


def test_the_markerless_labs_example_runs_on_its_simulated_session(tmp_path):
    """Four synchronised cameras' OpenPose JSON: speed and cadence within 5 % of the
    twin's (measured 2.8 % and 0.5 % on the demo's scene)."""
    scene, _ = simulate("markerless", tmp_path, duration_s=3.0)
    (tmp_path / "session.toml").write_text(example("markerless"))
    (outcome,) = run_session(tmp_path / "session.toml")
    p = outcome.result.analysis.parameters
    assert p.speed_m_s == pytest.approx(scene.trial.meta["speed_m_s"], rel=0.05)
    assert p.cadence_steps_min == pytest.approx(scene.trial.meta["cadence_steps_min"], rel=0.05)
    quality = json.loads((tmp_path / "markerless" / "reconstruction.json").read_text())
    assert quality["offsets_ms"] == [0.0, 0.0, 0.0, 0.0]        # synchronised: not refined


def test_a_session_is_checked_whole_before_anything_runs(tmp_path):
    """Step 2 reads a file that nothing writes, or writes over a user's folder: the
    session stops before step 1 has written anything."""
    simulate("walkway", tmp_path)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.txt").write_text("x")
    good = example("walkway").replace('out = "walkway"', 'out = "w1"')
    for second, field in (('[[walkway]]\npressure = "nope.asf"\ncamera = "camera.toml"\n'
                           'corners = "frame_corners.json"\nkeypoints = "keypoints"\n',
                           "pressure"),
                          ('[[walkway]]\npressure = "pressure.asf"\ncamera = "camera.toml"\n'
                           'corners = "frame_corners.json"\nkeypoints = "keypoints"\n'
                           'out = "mine"\n', "out")):
        text = good.replace("[walkway]", "[[walkway]]") + "\n" + second
        (tmp_path / "s.toml").write_text(text)
        with pytest.raises(InvalidInput) as e:
            run_session(tmp_path / "s.toml")
        assert e.value.field == field and "[walkway] #2" in str(e.value)
        assert not (tmp_path / "w1").exists()


def test_a_calibrations_report_path_is_relative_to_the_session(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[calibrate]\nfolder = "calib"\nreport = "checks/rig.json"\n')
    (step,) = read_session(f)
    assert step.options["report"] == str(tmp_path / "checks" / "rig.json")
