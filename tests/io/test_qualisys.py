"""Qualisys .qca.txt calibrations: hand-converted values, Pose2Sim's own output, writing,
consistency with the calibration TOML reader, and corrupted files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from gaitscope.data import Camera, CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io.calibration import read_calibration_toml, write_calibration_toml
from gaitscope.io.qualisys import read_qualisys_calibration, write_qualisys_calibration
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

# Three cameras: cam10 first in the file (natural sort puts cam2 first), cam1 a marker
# camera (dropped unless video_only=False).  Sub-pixel values are 64 × round numbers.
HAND = """\
<?xml version='1.0' encoding='ASCII'?>
<calibration source="hand.qca.txt" type="regular">
  <cameras>
    <camera active="1" avg-residual="0.3" model="Miqus Video" serial="cam10" viewrotation="0">
      <fov_video left="10" top="20" right="1289" bottom="739"/>
      <transform r11="0" r12="-1" r13="0" r21="1" r22="0" r23="0" r31="0" r32="0" r33="1"
                 x="0" y="0" z="2500"/>
      <intrinsic focalLengthU="64000" focalLengthV="64000" centerPointU="41600"
                 centerPointV="24320" radialDistortion1="0" radialDistortion2="0"
                 radialDistortion3="0" tangentalDistortion1="0" tangentalDistortion2="0"
                 skew="0"/>
    </camera>
    <camera active="1" avg-residual="0.2" model="Miqus M3" serial="cam1" viewrotation="0">
      <fov_video left="0" top="0" right="1823" bottom="1087"/>
      <transform r11="1" r12="0" r13="0" r21="0" r22="1" r23="0" r31="0" r32="0" r33="1"
                 x="0" y="-3000" z="1000"/>
      <intrinsic focalLengthU="96000" focalLengthV="96000" centerPointU="58368"
                 centerPointV="34816" radialDistortion1="0" radialDistortion2="0"
                 radialDistortion3="0" tangentalDistortion1="0" tangentalDistortion2="0"/>
    </camera>
    <camera active="1" avg-residual="0.4" model="none" serial="cam2" viewrotation="0">
      <fov_video left="0" top="0" right="639" bottom="479"/>
      <transform r11="1" r12="0" r13="0" r21="0" r22="1" r23="0" r31="0" r32="0" r33="1"
                 x="1000" y="2000" z="3000"/>
      <intrinsic focalLengthU="51200" focalLengthV="51264" centerPointU="20480"
                 centerPointV="15360" radialDistortion1="-6.4" radialDistortion2="1.28"
                 radialDistortion3="0.064" tangentalDistortion1="0.064"
                 tangentalDistortion2="-0.128" skew="0"/>
    </camera>
  </cameras>
</calibration>
"""

# The first two cameras of Pose2Sim 0.10.49's Demo_SinglePerson/calibration/Calib.qca.txt
# (a real Qualisys calibration), verbatim.
DEMO = """\
<?xml version='1.0' encoding='ASCII'?>
<calibration created="sometimes ago" source="calibration_qca_rotated.qca.txt" type="regular">
  <cameras>
    <camera active="1" avg-residual="0.402000" model="none" point-count="999999999" serial="cam01" viewrotation="0">
      <fov_video bottom="1919" left="0" right="1087" top="0"/>
      <transform r11="0.5536380477336265" r12="0.8046719867383512" r13="0.2144479094331626" r21="-0.4345300743838753" r22="0.05946489349975602" r23="0.8986921279821063" r31="0.7104002579937896" r32="-0.5907342212870501" r33="0.3825762057979294" x="1460.2323709212087" y="-1909.1590482454608" z="1896.5058524092062"/>
      <intrinsic centerPointU="34110.316406" centerPointV="60680.792969" focalLengthU="107599.671875" focalLengthV="107588.828125" focallength="9.314096596679686" radialDistortion1="-0.046183" radialDistortion2="0.139983" radialDistortion3="0.000000" sensorMaxU="69568" sensorMaxV="122816" sensorMinU="0.000000" sensorMinV="0.000000" skew="0.000000" tangentalDistortion1="0.000608" tangentalDistortion2="0.00069"/>
    </camera>
    <camera active="1" avg-residual="0.444749" model="none" point-count="999999999" serial="cam02" viewrotation="0">
      <fov_video bottom="1919" left="0" right="1087" top="0"/>
      <transform r11="-0.1966832217091926" r12="0.979523227309506" r13="-0.043011131806342306" r21="-0.31478107085300017" r22="-0.02153908797812718" r23="0.9489198834051846" r31="0.9285626460991909" r32="0.20017570994064315" r33="0.3125717476340885" x="2582.0136248568124" y="706.5662881637625" z="1690.9818366061595"/>
      <intrinsic centerPointU="34207.652344" centerPointV="61646.457031" focalLengthU="107118.695313" focalLengthV="107123.023438" focallength="9.272462063031563" radialDistortion1="-0.047847" radialDistortion2="0.136786" radialDistortion3="0.000000" sensorMaxU="69568" sensorMaxV="122816" sensorMinU="0.000000" sensorMinV="0.000000" skew="0.000000" tangentalDistortion1="0.000972" tangentalDistortion2="0.000291"/>
    </camera>
  </cameras>
</calibration>
"""  # noqa: E501

# What Pose2Sim 0.10.49 itself makes of DEMO: Pose2Sim.calibration.calib_qca_fun then
# toml_write, run once on DEMO with Pose2Sim installed in /tmp (see
# bench/stereo_real_pose2sim.py); its output pasted here verbatim.
DEMO_POSE2SIM_TOML = """\
[cam01]
name = "cam01"
size = [ 1088.0, 1920.0]
matrix = [ [ 1681.244873046875, 0.0, 532.97369384375], [ 0.0, 1681.075439453125, 948.137390140625], [ 0.0, 0.0, 1.0]]
distortions = [ -0.000721609375, 0.002187234375, 9.5e-06, 1.078125e-05]
rotation = [ 1.6882754799999993, 1.0483220499999997, -0.41955852000000016]
translation = [ 0.3211048899999996, 0.9563320600000009, 2.8907130499999996]
fisheye = false

[cam02]
name = "cam02"
size = [ 1088.0, 1920.0]
matrix = [ [ 1673.729614265625, 0.0, 534.494567875], [ 0.0, 1673.79724121875, 963.225891109375], [ 0.0, 0.0, 1.0]]
distortions = [ -0.000747609375, 0.00213728125, 1.51875e-05, 4.546875e-06]
rotation = [ 1.34975875, 1.5963809099999993, -1.1983285799999999]
translation = [ -0.11152829000000014, 0.7766184800000001, 3.0675519599999994]
fisheye = false

[metadata]
adjusted = false
error = 0.0
"""  # noqa: E501

TOL = 1e-9


@pytest.fixture
def hand(tmp_path):
    p = tmp_path / "hand.qca.txt"
    p.write_text(HAND)
    return p


def test_hand_values(hand):
    rig = read_qualisys_calibration(hand, divide_distortion=True)
    assert rig.names == ("cam2", "cam10")           # natural order; marker camera dropped
    c2, c10 = rig
    assert c2.size == (640, 480)
    np.testing.assert_allclose(c2.K, [[800, 0, 320], [0, 801, 240], [0, 0, 1]], atol=TOL)
    np.testing.assert_allclose(c2.dist, [-0.1, 0.02, 0.001, -0.002, 0.001], atol=TOL)
    np.testing.assert_allclose(c2.R, np.diag([1, -1, -1]), atol=TOL)
    np.testing.assert_allclose(c2.t, [-1, 2, 3], atol=TOL)
    np.testing.assert_allclose(c2.center, [1, 2, 3], atol=TOL)   # x, y, z mm → m
    assert c10.size == (1280, 720)
    # cx = 41600 / 64 − left 10 = 640, cy = 24320 / 64 − top 20 = 360
    np.testing.assert_allclose(c10.K, [[1000, 0, 640], [0, 1000, 360], [0, 0, 1]], atol=TOL)
    np.testing.assert_allclose(c10.R, [[0, -1, 0], [-1, 0, 0], [0, 0, -1]], atol=TOL)
    np.testing.assert_allclose(c10.t, [0, 0, 2.5], atol=TOL)


def test_hand_projection(hand):
    """A point 3 m below cam2 is on its axis; one 0.3 m aside goes through the lens
    model by hand: x = 0.1, y = 0 → (399.87216008, 240.00801) px."""
    c2 = read_qualisys_calibration(hand, divide_distortion=True)["cam2"]
    np.testing.assert_allclose(c2.project(np.array([1.0, 2.0, 0.0])), [320, 240], atol=TOL)
    np.testing.assert_allclose(c2.project(np.array([1.3, 2.0, 0.0])),
                               [399.87216008, 240.00801], atol=1e-8)


def test_binning_and_marker_cameras(hand):
    rig = read_qualisys_calibration(hand, binning_factor=2, video_only=False,
                                    divide_distortion=True)
    assert rig.names == ("cam1", "cam2", "cam10")
    c2, c10 = rig["cam2"], rig["cam10"]
    assert c2.size == (320, 240) and c10.size == (640, 360)
    np.testing.assert_allclose(c2.K, [[400, 0, 160], [0, 400.5, 120], [0, 0, 1]], atol=TOL)
    np.testing.assert_allclose(c2.dist, [-0.05, 0.01, 0.0005, -0.001, 0.0005], atol=TOL)
    # Pose2Sim subtracts the fov offset after binning: 41600 / 128 − 10 = 315
    np.testing.assert_allclose(c10.K[:2, 2], [315, 170], atol=TOL)
    np.testing.assert_allclose(c10.t, [0, 0, 2.5], atol=TOL)    # extrinsics unchanged


def test_distortion_as_stored(hand):
    rig = read_qualisys_calibration(hand, binning_factor=2, divide_distortion=False)
    np.testing.assert_allclose(rig["cam2"].dist, [-6.4, 1.28, 0.064, -0.128, 0.064], atol=TOL)
    np.testing.assert_allclose(rig["cam2"].K[0, 0], 400, atol=TOL)   # K still ÷ 64 · 2


def test_demo_matches_pose2sim(tmp_path):
    """The real demo cameras give what Pose2Sim's own conversion gives."""
    q = tmp_path / "demo.qca.txt"
    q.write_text(DEMO)
    t = tmp_path / "p2s.toml"
    t.write_text(DEMO_POSE2SIM_TOML)
    ours, theirs = read_qualisys_calibration(q, divide_distortion=True), read_calibration_toml(t)
    assert ours.names == theirs.names == ("cam01", "cam02")
    for a, b in zip(ours, theirs, strict=True):
        assert a.size == b.size == (1088, 1920)
        np.testing.assert_allclose(a.K, b.K, atol=TOL, rtol=0)
        np.testing.assert_allclose(a.dist, b.dist, atol=1e-15, rtol=0)
        np.testing.assert_allclose(a.R, b.R, atol=1e-12, rtol=0)
        np.testing.assert_allclose(a.t, b.t, atol=1e-12, rtol=0)


def test_toml_round_trip(hand, tmp_path):
    """Qualisys → Pose2Sim TOML → back: the same cameras."""
    rig = read_qualisys_calibration(hand)
    path = tmp_path / "rig.toml"
    write_calibration_toml(path, rig)
    back = read_calibration_toml(path)
    for a, b in zip(rig, back, strict=True):
        assert a.name == b.name and a.size == b.size
        for f in ("K", "dist", "R", "t"):
            np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=1e-12, rtol=0)


@pytest.mark.parametrize(("binning", "divide"), [(1, True), (2, True), (2, False)])
def test_write_read_round_trip(tmp_path, binning, divide):
    g = np.random.default_rng(0)
    cams = []
    for i in range(3):
        K = np.array([[900 + 10 * i, 0, 330.5], [0, 905.25, 250.75], [0, 0, 1]])
        cams.append(Camera.from_rvec(f"cam{i + 1}", (640, 480), K,
                                     g.normal(0, 0.01, 5), g.normal(0, 1, 3),
                                     g.normal(0, 2, 3)))
    rig = CameraRig(tuple(cams))
    path = tmp_path / "out.qca.txt"
    write_qualisys_calibration(path, rig, binning_factor=binning, divide_distortion=divide)
    back = read_qualisys_calibration(path, binning_factor=binning, divide_distortion=divide)
    assert back.names == rig.names
    for a, b in zip(rig, back, strict=True):
        assert a.size == b.size
        np.testing.assert_allclose(b.K, a.K, rtol=1e-14, atol=1e-12)
        np.testing.assert_allclose(b.dist, a.dist, rtol=1e-14, atol=1e-18)
        np.testing.assert_allclose(b.R, a.R, atol=1e-14)
        np.testing.assert_allclose(b.t, a.t, atol=1e-13)


def _broken(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


BROKEN = {
    "missing intrinsic": (_broken(HAND, '<intrinsic focalLengthU="51200"', '<other a="1"'),
                          "cameras/camera[3]/intrinsic"),
    "non-numeric": (_broken(HAND, 'focalLengthV="51264"', 'focalLengthV="abc"'),
                    "cameras/camera[3]/intrinsic@focalLengthV"),
    "missing attribute": (_broken(HAND, 'r33="1"\n                 x="1000"', 'x="1000"'),
                          "cameras/camera[3]/transform@r33"),
    "nan": (_broken(HAND, 'x="1000"', 'x="nan"'), "cameras/camera[3]/transform@x"),
    "not a rotation": (_broken(HAND, 'r33="1"\n                 x="1000"',
                               'r33="1.5"\n                 x="1000"'),
                       "cameras/camera[3]/transform"),
    "mirror": (_broken(HAND, 'r31="0" r32="0" r33="1"\n                 x="1000"',
                       'r31="0" r32="0" r33="-1"\n                 x="1000"'),
               "cameras/camera[3]/transform"),
    "missing fov": (_broken(HAND, '<fov_video left="0" top="0" right="639"', '<fov left="0"'),
                    "cameras/camera[3]/fov_video"),
    "zero focal": (_broken(HAND, 'focalLengthU="51200"', 'focalLengthU="0"'),
                   "cameras/camera[3]/intrinsic"),
    "view rotation": (_broken(HAND, 'serial="cam2" viewrotation="0"',
                              'serial="cam2" viewrotation="90"'),
                      "cameras/camera[3]@viewrotation"),
    "no serial": (_broken(HAND, 'serial="cam2"', 'serial=""'), "cameras/camera[3]@serial"),
    "duplicate serial": (_broken(HAND, 'serial="cam10"', 'serial="cam2"'),
                         "cameras/camera[3]@serial"),
    "not XML": ("Calibration,fx,fy\n1,2,3\n", "xml"),
    "truncated": (HAND[:len(HAND) // 2], "xml"),
    "wrong root": ("<cameras><camera/></cameras>", "calibration"),
    "no camera": ("<calibration><cameras/></calibration>", "cameras"),
    "no video camera": (HAND.replace('model="none"', 'model="Miqus M3"')
                        .replace('model="Miqus Video"', 'model="Oqus 7+"'), "cameras"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_corrupted(tmp_path, case):
    text, field = BROKEN[case]
    path = tmp_path / "bad.qca.txt"
    path.write_text(text)
    with pytest.raises(InvalidInput) as err:
        read_qualisys_calibration(path)
    assert err.value.source == str(path)
    assert err.value.field == field, str(err.value)


def test_view_rotation_ignored_like_pose2sim(tmp_path):
    path = tmp_path / "rot.qca.txt"
    path.write_text(BROKEN["view rotation"][0])
    rig = read_qualisys_calibration(path, ignore_viewrotation=True)
    np.testing.assert_allclose(rig["cam2"].K[0, 0], 800, atol=TOL)


@pytest.mark.parametrize("binning", [0, 1.5, True, "2"])
def test_bad_binning(hand, binning):
    with pytest.raises(InvalidInput) as err:
        read_qualisys_calibration(hand, binning_factor=binning)
    assert err.value.field == "binning_factor" and err.value.source == str(hand)


def test_missing_file(tmp_path):
    with pytest.raises(InvalidInput) as err:
        read_qualisys_calibration(tmp_path / "none.qca.txt")
    assert "none.qca.txt" in str(err.value)


def test_write_refuses_skew(tmp_path):
    K = np.array([[800, 2.0, 320], [0, 800, 240], [0, 0, 1]])
    rig = CameraRig((Camera("c", (640, 480), K, np.zeros(5), np.eye(3), np.zeros(3)),))
    with pytest.raises(InvalidInput) as err:
        write_qualisys_calibration(tmp_path / "s.qca.txt", rig)
    assert err.value.field == "c.K"
    assert not (tmp_path / "s.qca.txt").exists()


@fuzz_settings
@given(data=mutated(HAND.encode()))
def test_fuzz_mutated(data):
    only_invalid_input(read_qualisys_calibration, data, ".qca.txt")
