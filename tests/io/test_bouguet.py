"""Bouguet toolbox calibrations: seed 002 §5.2.2 stereo set, projection, round trips."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import scipy.io
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.data import Camera, CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io.bouguet import read_bouguet, read_bouguet_errors, write_bouguet
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

# Seed 002 §5.2.2: stereo calibration of the two webcams (Bouguet toolbox), T in mm.
# The seed gives no image size; 640 × 480 (the webcams' VGA mode) is assumed.
SEED = {
    "fc_left": [702.09311, 703.44209], "cc_left": [354.47879, 265.99827],
    "alpha_c_left": [0.0], "kc_left": [-0.19545, 0.52156, 0.00098, 0.00045, 0.0],
    "fc_right": [711.62122, 700.62694], "cc_right": [263.47144, 238.14992],
    "alpha_c_right": [0.0], "kc_right": [0.03456, -0.18577, 0.00441, -0.02036, 0.0],
    "om": [0.00333, 0.08814, -0.00716], "T": [470.68302, 1.62464, 66.34908],
    "nx": [640.0], "ny": [480.0],
}
SEED_ERRORS = {
    "fc_left": [22.01057, 22.55728], "cc_left": [15.46725, 10.58995], "alpha_c_left": [0.0],
    "kc_left": [0.04643, 0.16253, 0.00353, 0.00667, 0.0],
    "fc_right": [34.31793, 34.06319], "cc_right": [21.17618, 13.85938],
    "alpha_c_right": [0.0], "kc_right": [0.06859, 0.13765, 0.00453, 0.01325, 0.0],
}
# Points in the left-camera (world) frame, mm: all in front of both cameras.
POINTS_MM = [(100.0, 50.0, 1500.0), (-200.0, 100.0, 2000.0), (0.0, 0.0, 1000.0),
             (300.0, -150.0, 2500.0), (-150.0, -80.0, 1800.0)]


def _seed_text(variables=SEED, errors=SEED_ERRORS) -> str:
    """The seed set in the toolbox's ``Calib_Results.m`` layout, with the stereo names."""
    lines = ["% Intrinsic and Extrinsic Camera Parameters", "%", ""]
    for name, value in variables.items():
        body = " ; ".join(f"{x:.6f}" for x in value)
        lines += [f"%-- {name}:", f"{name} = [ {body} ];" if len(value) > 1 else
                  f"{name} = {value[0]:.6f};" if name not in ("nx", "ny") else
                  f"{name} = {int(value[0])};", ""]
        if name in errors:
            body = " ; ".join(f"{x:.6f}" for x in errors[name])
            lines += [f"{name}_error = [ {body} ];", ""]
    return "\n".join(lines)


@pytest.fixture
def seed_files(tmp_path):
    """The seed set written independently of gaitscope: as ``.m`` text and ``.mat``."""
    m = tmp_path / "Calib_Results_stereo.m"
    m.write_text(_seed_text())
    mat = tmp_path / "Calib_Results_stereo.mat"
    variables = {k: np.array(v, dtype=float).reshape(-1, 1) for k, v in SEED.items()}
    variables.update({f"{k}_error": np.array(v).reshape(-1, 1) for k, v in SEED_ERRORS.items()})
    variables["calib_name"] = "left"  # the toolbox keeps strings too: ignored
    scipy.io.savemat(mat, variables)
    return {".m": m, ".mat": mat}


def _rodrigues_by_hand(om):
    """R = cos θ I + sin θ [k]× + (1 − cos θ) k kᵀ, θ = |om|, k = om / θ (scalars)."""
    th = math.sqrt(om[0] ** 2 + om[1] ** 2 + om[2] ** 2)
    kx, ky, kz = om[0] / th, om[1] / th, om[2] / th
    c, s, v = math.cos(th), math.sin(th), 1 - math.cos(th)
    return [[c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s],
            [ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s],
            [kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v]]


def _project_by_hand(X, side):
    """Seed 002 eq. 4.4–4.6 (image plane in front of the lens) with Bouguet's kc, in mm.

    x_c = R X + T; x = x_c / z_c; r² = x² + y²; radial and tangential terms;
    u = fc1 (x_d + alpha_c y_d) + cc1, v = fc2 y_d + cc2.
    """
    fc1, fc2 = SEED[f"fc_{side}"]
    cc1, cc2 = SEED[f"cc_{side}"]
    alpha = SEED[f"alpha_c_{side}"][0]
    k1, k2, p1, p2, k3 = SEED[f"kc_{side}"]
    if side == "left":
        R, T = [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0.0, 0.0, 0.0]
    else:
        R, T = _rodrigues_by_hand(SEED["om"]), SEED["T"]
    xc = R[0][0] * X[0] + R[0][1] * X[1] + R[0][2] * X[2] + T[0]
    yc = R[1][0] * X[0] + R[1][1] * X[1] + R[1][2] * X[2] + T[1]
    zc = R[2][0] * X[0] + R[2][1] * X[1] + R[2][2] * X[2] + T[2]
    x, y = xc / zc, yc / zc
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
    xd = radial * x + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = radial * y + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return fc1 * (xd + alpha * yd) + cc1, fc2 * yd + cc2


@pytest.mark.parametrize("suffix", [".m", ".mat"])
def test_seed_stereo_projects_as_eq_4_4_to_4_6(seed_files, suffix):
    rig = read_bouguet(seed_files[suffix])  # T in mm → metres
    assert rig.names == ("left", "right") and rig[0].size == rig[1].size == (640, 480)
    X_m = np.array(POINTS_MM) / 1000.0
    for cam, side in zip(rig, ("left", "right"), strict=True):
        uv = cam.project(X_m)
        hand = np.array([_project_by_hand(X, side) for X in POINTS_MM])
        np.testing.assert_allclose(uv, hand, rtol=0, atol=1e-9)
        assert ((uv > 0) & (uv < [640, 480])).all()  # the points are in view
        ref, _ = cv2.projectPoints(X_m, cam.rvec, cam.t, cam.K, cam.dist)
        np.testing.assert_allclose(uv, ref.reshape(-1, 2), rtol=0, atol=1e-9)


def test_seed_values_and_convention(seed_files):
    left, right = read_bouguet(seed_files[".m"])
    np.testing.assert_array_equal(left.R, np.eye(3))
    np.testing.assert_array_equal(left.t, np.zeros(3))
    np.testing.assert_array_equal(right.K, [[711.62122, 0, 263.47144], [0, 700.62694, 238.14992],
                                            [0, 0, 1]])
    np.testing.assert_array_equal(right.dist, SEED["kc_right"])
    np.testing.assert_allclose(right.t, np.array(SEED["T"]) / 1000, rtol=1e-15)
    np.testing.assert_allclose(right.R, _rodrigues_by_hand(SEED["om"]), atol=1e-15)
    # X_R = R X_L + T: the right camera's centre sits at −Rᵀ T in the left frame
    np.testing.assert_allclose(right.center, -right.R.T @ right.t)
    assert np.linalg.norm(right.center) == pytest.approx(0.47536, abs=1e-4)  # baseline, m


@pytest.mark.parametrize("suffix", [".m", ".mat"])
def test_seed_uncertainties(seed_files, suffix):
    err = read_bouguet_errors(seed_files[suffix])
    assert set(err) == set(SEED_ERRORS)
    for k, v in SEED_ERRORS.items():
        np.testing.assert_array_equal(err[k], v)


def test_console_report_form_is_read(tmp_path):
    # The seed prints the toolbox's console report: "name = [ … ] ± [ … ]".
    path = tmp_path / "report.m"
    path.write_text(
        "Focal length:    fc_left = [ 702.09311 703.44209 ] ± [ 22.01057 22.55728 ]\n"
        "Principal point: cc_left = [ 354.47879 265.99827 ] +/- [ 15.46725 10.58995 ]\n"
        "Skew:   alpha_c_left = [ 0.00000 ] ± [ 0.00000 ] => angle of pixel axes = 90.0 deg\n"
        "Distortion: kc_left = [ -0.19545 0.52156 0.00098 0.00045 0.00000 ] ± "
        "[ 0.04643 0.16253 0.00353 0.00667 0.00000 ]\n"
        "fc_right = [ 711.62122 700.62694 ]\ncc_right = [ 263.47144 238.14992 ]\n"
        "kc_right = [ 0.03456 -0.18577 0.00441 -0.02036 0.00000 ]\n"
        "Rotation vector: om = [ 0.00333 0.08814 -0.00716 ]\n"
        "Translation vector: T = [ 470.68302 1.62464 66.34908 ]\n", encoding="utf-8")
    rig = read_bouguet(path, size=(640, 480))
    np.testing.assert_array_equal(rig["left"].K[:2, 2], SEED["cc_left"])
    np.testing.assert_array_equal(rig["right"].dist, SEED["kc_right"])
    assert read_bouguet_errors(path)["cc_left"].tolist() == SEED_ERRORS["cc_left"]


CALIB_RESULTS_M = """\
% Intrinsic and Extrinsic Camera Parameters
%
% This script file can be directly executed under Matlab to recover the camera intrinsic and extrinsic parameters.

%-- Focal length:
fc = [ 657.643747845561506 ; 658.041127600232585 ];

%-- Principal point:
cc = [ 303.192392394826754 ; 242.555660143265328 ];

%-- Skew coefficient:
alpha_c = 0.000000000000000;

%-- Distortion coefficients:
kc = [ -0.256098158881069 ; 0.130887313444893 ; -0.000191177536109 ; 0.000038483262494 ; 0.000000000000000 ];

%-- Focal length uncertainty:
fc_error = [ 0.402428214743973 ; 0.430564421569780 ];

%-- Image size:
nx = 640;
ny = 480;

n_ima = 20;\t\t\t\t\t\t% Number of calibration images
est_dist = [ 1 ; 1 ; 1 ; 1 ; 0 ];\t% Estimation indicator of the distortion coefficients

%-- Image #1:
omc_1 = [ 1.654720e+00 ; 1.651630e+00 ; -6.697971e-01 ];
Tc_1  = [ -1.778479e+02 ; -8.365803e+01 ; 8.532221e+02 ];
omc_2 = [ NaN ; NaN ; NaN ];
"""  # noqa: E501


def test_single_camera_calib_results(tmp_path):
    path = tmp_path / "Calib_Results.m"
    path.write_text(CALIB_RESULTS_M)
    (cam,) = read_bouguet(path)
    assert cam.name == "camera" and cam.size == (640, 480)
    assert cam.K[0, 0] == 657.643747845561506 and cam.K[1, 2] == 242.555660143265328
    assert cam.dist[0] == -0.256098158881069
    np.testing.assert_array_equal(cam.R, np.eye(3))
    assert read_bouguet_errors(path)["fc"].tolist() == [0.402428214743973, 0.430564421569780]
    assert read_bouguet(path, names=["cam1"]).names == ("cam1",)
    write_bouguet(tmp_path / "one.mat", CameraRig((cam,)), errors=read_bouguet_errors(path))
    back = read_bouguet(tmp_path / "one.mat")[0]
    np.testing.assert_array_equal(back.K, cam.K)
    np.testing.assert_array_equal(back.dist, cam.dist)
    assert scipy.io.loadmat(tmp_path / "one.mat")["KK"].shape == (3, 3)


def test_matlab_spellings(tmp_path):
    path = tmp_path / "spell.m"
    path.write_text("fc = [ 657.5 ...\n  658.25 ];  % continued on the next line\n"
                    "cc = [303.5, 242.5];\nkc = [-0.25 0.125 0 0];\nnx = 640; ny = 480;\n"
                    "fc = [ 6.575e2 ; 6.5825D2 ];\n")  # later assignments win, as in Matlab
    (cam,) = read_bouguet(path)
    assert (cam.K[0, 0], cam.K[1, 1], cam.K[0, 1]) == (657.5, 658.25, 0.0)
    np.testing.assert_array_equal(cam.dist, [-0.25, 0.125, 0, 0, 0])


def _same(a: CameraRig, b: CameraRig, r_atol: float = 0.0) -> None:
    assert a.names == b.names
    for p, q in zip(a, b, strict=True):
        assert p.size == q.size
        np.testing.assert_array_equal(p.K, q.K)
        np.testing.assert_array_equal(p.dist, q.dist)
        np.testing.assert_array_equal(p.t, q.t)
        np.testing.assert_allclose(p.R, q.R, rtol=0, atol=r_atol)


def test_round_trips_m_mat_rig(seed_files, tmp_path):
    rig = read_bouguet(seed_files[".m"])
    errors = read_bouguet_errors(seed_files[".m"])
    _same(rig, read_bouguet(seed_files[".mat"]))
    write_bouguet(tmp_path / "a.mat", rig, errors=errors)
    from_mat = read_bouguet(tmp_path / "a.mat")
    write_bouguet(tmp_path / "b.m", from_mat, errors=read_bouguet_errors(tmp_path / "a.mat"))
    from_m = read_bouguet(tmp_path / "b.m")
    # intrinsics, T, size and uncertainties exact; R through its Rodrigues vector om
    _same(rig, from_mat, r_atol=1e-14)
    _same(rig, from_m, r_atol=1e-14)
    for path in (tmp_path / "a.mat", tmp_path / "b.m"):
        back = read_bouguet_errors(path)
        assert {k: v.tolist() for k, v in back.items()} == SEED_ERRORS
    written = scipy.io.loadmat(tmp_path / "a.mat")
    np.testing.assert_allclose(written["om"].ravel(), SEED["om"], rtol=1e-13)
    np.testing.assert_array_equal(written["T"].ravel(), SEED["T"])
    np.testing.assert_array_equal(written["KK_right"], rig[1].K)
    assert written["fc_left"].shape == (2, 1)  # column vectors, as Matlab's toolbox


def test_skew_and_relative_pose_are_written(tmp_path):
    rng = np.random.default_rng(4)
    K = np.array([[800.0, 800.0 * 0.002, 320.0], [0, 790.0, 240.0], [0, 0, 1]])
    R0 = cv2.Rodrigues(rng.normal(0, 0.5, 3))[0]
    R1 = cv2.Rodrigues(rng.normal(0, 0.5, 3))[0]
    rig = CameraRig((Camera("a", (640, 480), K, [0.1, -0.2, 1e-3, -2e-3, 0.05], R0,
                            [0.1, 0.2, 1.5]),
                     Camera("b", (640, 480), K, np.zeros(5), R1, [-0.4, 0.2, 1.6])))
    for suffix in (".m", ".mat"):
        write_bouguet(tmp_path / f"rel{suffix}", rig, length_unit="m")
        back = read_bouguet(tmp_path / f"rel{suffix}", length_unit="m", names=("a", "b"))
        np.testing.assert_allclose(back[0].K, K, rtol=1e-15)
        # the same pixels, with the world moved to the first camera
        X = rng.normal([0, 0, 0], 0.3, (10, 3))
        X_left = rig[0].to_camera(X)
        np.testing.assert_allclose(back.project(X_left), rig.project(X), atol=1e-9)


def test_image_size(tmp_path):
    no_size = {k: v for k, v in SEED.items() if k not in ("nx", "ny")}
    path = tmp_path / "nosize.m"
    path.write_text(_seed_text(no_size))
    with pytest.raises(InvalidInput, match="size=") as info:
        read_bouguet(path)
    assert str(path) in str(info.value)
    assert read_bouguet(path, size=(1280, 720))[1].size == (1280, 720)
    full = tmp_path / "full.m"
    full.write_text(_seed_text())
    assert read_bouguet(full, size=(640, 480))[0].size == (640, 480)
    with pytest.raises(InvalidInput, match="file says"):
        read_bouguet(full, size=(1280, 720))


@pytest.mark.parametrize("missing", ["kc_right", "om", "T", "cc_left", "ny"])
def test_missing_variable_is_named(tmp_path, missing):
    path = tmp_path / "miss.m"
    path.write_text(_seed_text({k: v for k, v in SEED.items() if k != missing}))
    with pytest.raises(InvalidInput) as info:
        read_bouguet(path)
    assert str(path) in str(info.value) and missing in str(info.value)


@pytest.mark.parametrize(("old", "new", "field"), [
    ("om = [ 0.003330 ;", "om = [ x ;", "om"),
    ("T = [ 470.683020 ; 1.624640 ; 66.349080 ];", "T = [ 470.683020 ; 1.624640 ];", "T"),
    ("fc_left = [ 702.093110", "fc_left = [ -702.093110", "fc_left"),
    ("nx = 640;", "nx = 640.5;", "nx"),
    ("kc_left = [ -0.195450", "kc_left = [ Inf", "kc_left"),
    ("fc_right = [", "fc_right = fc_left; % [", "fc_right"),
])
def test_malformed_variable_is_named(tmp_path, old, new, field):
    text = _seed_text()
    assert old in text
    path = tmp_path / "bad.m"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(InvalidInput) as info:
        read_bouguet(path)
    assert str(path) in str(info.value) and field in str(info.value)


def test_refusals(tmp_path, seed_files):
    with pytest.raises(InvalidInput, match="neither fc"):
        (tmp_path / "empty.m").write_text("% nothing here\nx = 3;\n")
        read_bouguet(tmp_path / "empty.m")
    (tmp_path / "v73.mat").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(600))
    with pytest.raises(InvalidInput) as info:
        read_bouguet(tmp_path / "v73.mat")
    assert "v73.mat" in str(info.value)
    rig = read_bouguet(seed_files[".m"])
    three = CameraRig((*rig, Camera("c", (640, 480), rig[0].K, rig[0].dist, np.eye(3),
                                    np.ones(3))))
    for bad_rig, suffix in ((three, ".m"), (rig, ".txt")):
        with pytest.raises(InvalidInput):
            write_bouguet(tmp_path / f"out{suffix}", bad_rig)
    with pytest.raises(InvalidInput, match="unknown parameter"):
        write_bouguet(tmp_path / "out.m", rig, errors={"fc": [1.0, 1.0]})
    with pytest.raises(InvalidInput, match="expected"):
        write_bouguet(tmp_path / "out.m", rig, errors={"om": [1.0]})
    assert not (tmp_path / "out.m").exists()


@fuzz_settings
@given(data=mutated(_seed_text().encode()))
def test_fuzz_mutated_text(data):
    only_invalid_input(read_bouguet, data, ".m")


def _seed_mat_bytes(compressed: bool = False) -> bytes:
    import io

    buf = io.BytesIO()
    scipy.io.savemat(buf, {k: np.array(v).reshape(-1, 1) for k, v in SEED.items()},
                     do_compression=compressed)
    return buf.getvalue()


def test_compressed_mat_as_matlab_saves_it(tmp_path, seed_files):
    path = tmp_path / "compressed.mat"
    path.write_bytes(_seed_mat_bytes(compressed=True))
    _same(read_bouguet(path), read_bouguet(seed_files[".mat"]))


@fuzz_settings
@given(data=st.one_of(mutated(_seed_mat_bytes()), mutated(_seed_mat_bytes(compressed=True))))
def test_fuzz_mutated_mat(data):
    only_invalid_input(read_bouguet, data, ".mat")


@fuzz_settings
@given(data=st.binary(max_size=512), suffix=st.sampled_from([".m", ".mat"]))
def test_fuzz_random(data, suffix):
    only_invalid_input(read_bouguet, data, suffix)
