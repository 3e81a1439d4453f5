"""The seed 000 walkway: rendered plantar pressure and the monocular camera, against truth."""

import numpy as np
import pytest
from scipy import ndimage

from gaitscope.errors import InvalidInput
from gaitscope.io.pressure import read_pressure_ascii, write_pressure_ascii
from gaitscope.sim import walk
from gaitscope.sim.walkway import (
    Walkway,
    frame_corner_pixels,
    render_pressure,
    walkway_camera,
)

FULL = 0.999  # a footprint counts as on the sensors when this much of it is


@pytest.fixture(scope="module")
def trial():
    return walk(duration_s=4.0)


@pytest.fixture(scope="module")
def walkway(trial):
    """The seed's walkway placed under three consecutive footprints mid-walk.

    Its sensing area (1.747 m) just holds two step lengths and a foot, so the planted
    heels come from a first rendering's truth (lab positions do not depend on placement).
    """
    probe = Walkway()
    steps = render_pressure(trial, probe)[1].steps
    heels = np.array([probe.to_lab(st.heel_m) for st in steps])
    toes = np.array([probe.to_lab(st.m_m) for st in steps])
    i = len(steps) // 2 - 1
    x = (heels[i, 0] + heels[i + 2, 0] + steps[i + 2].foot_length_m) / 2
    return Walkway(centre_m=(x, np.r_[heels[:, 1], toes[:, 1]].mean()))


@pytest.fixture(scope="module")
def rendered(trial, walkway):
    pressure, truth = render_pressure(trial, walkway)
    assert sum(st.coverage >= FULL for st in truth.steps) >= 3
    return pressure, truth


def walk_line_y(trial, walkway):
    """Walkway y of the line between the left and right heels."""
    ev = trial.events
    y = [trial.motion[f"heel_{s.lower()}"][trial.motion.frame_at(t), 1] for t, s in
         zip(ev.time_s, ev.side, strict=True)]
    return float(np.mean(y)) - walkway.origin_m[1]


def test_layout_holds_the_seeds_9152_sensors_inside_the_frame():
    ww = Walkway()
    assert ww.n_sensors == 9152 and (ww.rows, ww.cols) == (208, 44)
    assert round(2.035 / 0.0084) * round(0.455 / 0.0084) == 13068  # a full frame: too many
    c = ww.sensel_centres_m()
    assert c.shape == (208, 44, 2)
    assert (c - 0.0042 >= -1e-12).all() and (c[..., 0] + 0.0042 <= 2.035 + 1e-12).all()
    assert (c[..., 1] + 0.0042 <= 0.455 + 1e-12).all()
    assert ww.sensing_offset_m == pytest.approx((0.1439, 0.0427), abs=1e-12)
    assert 184 < ww.rows and 35 < ww.cols  # seed 000 Table 4's largest M indices fit
    a, b, c_, d = ww.frame_corners_m("R")
    assert np.linalg.norm(a - b) == pytest.approx(0.455, abs=1e-12)
    assert np.linalg.norm(c_ - b) == pytest.approx(2.035, abs=1e-12)
    assert np.dot(a - b, c_ - b) == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(d - a, c_ - b) and b[1] < a[1]  # bc is the near (right, −y) edge
    with pytest.raises(InvalidInput):
        Walkway(rows=300)


def test_single_support_force_is_body_weight_within_10_percent(trial, walkway, rendered):
    pressure, truth = rendered
    bw = truth.body_weight_n
    measured = pressure.force_n()
    on = {(st.side, k) for st in truth.steps if st.coverage >= FULL
          for k in np.flatnonzero((truth.times_s >= st.start_s) & (truth.times_s <= st.end_s))}
    single = [k for k in range(pressure.n_frames) if (truth.force_n[k] > 0).sum() == 1
              and ("LR"[int(np.argmax(truth.force_n[k]))], k) in on]
    assert len(single) >= 40
    assert np.abs(measured[single] / bw - 1).max() <= 0.10
    # the sensor integration loses nothing: measured = true force within 0.5 %
    assert np.abs(measured[single] / truth.force_n[single].sum(axis=1) - 1).max() <= 0.005
    for st in truth.steps:
        if st.complete:
            k = (truth.times_s >= st.start_s) & (truth.times_s <= st.end_s)
            assert 1.0 <= truth.force_n[k, "LR".index(st.side)].max() / bw <= 1.2
    assert np.allclose(truth.region_force_n.sum(axis=2), truth.force_n, rtol=1e-9, atol=1e-9)
    # the true COP is the centroid of the rendered pressure, within 1 mm
    xy = walkway.sensel_centres_m()
    for k in single:
        j = int(np.argmax(truth.force_n[k]))
        w = pressure.kpa[k]
        cop = (w[..., None] * xy).sum(axis=(0, 1)) / w.sum()
        assert np.linalg.norm(cop - truth.cop_m[k, j]) <= 1e-3


def test_each_steps_pressure_peak_is_within_one_sensor_of_m(walkway, rendered):
    pressure, truth = rendered
    centres = walkway.sensel_centres_m()
    checked = 0
    for st in truth.steps:
        if st.coverage < FULL:
            continue
        k = (truth.times_s >= st.start_s) & (truth.times_s <= st.end_s)
        peak = pressure.kpa[k].max(axis=0)
        near = np.linalg.norm(centres - st.m_m, axis=-1) < 0.15  # this footprint only
        r, c = np.unravel_index(np.argmax(np.where(near, peak, -1.0)), peak.shape)
        assert np.linalg.norm(centres[r, c] - st.m_m) <= walkway.pitch_m
        assert (st.peak_s - st.start_s) / (st.end_s - st.start_s) > 0.5  # late stance
        checked += 1
    assert checked >= 3


def test_footprints_lie_on_their_side_and_step_lengths_match_the_heels(trial, walkway,
                                                                       rendered):
    pressure, truth = rendered
    peak = pressure.kpa.max(axis=0)
    labels, _ = ndimage.label(peak > 5.0)
    centres = walkway.sensel_centres_m()
    line_y = walk_line_y(trial, walkway)
    heels_seen, heels_true = [], []
    for st in truth.steps:
        if st.coverage < FULL:
            continue
        r, c = np.unravel_index(np.argmin(np.linalg.norm(centres - st.m_m, axis=-1)), peak.shape)
        blob = labels == labels[r, c]
        w = np.where(blob, peak, 0.0)
        y = (w * centres[..., 1]).sum() / w.sum()
        assert (y > line_y) == (st.side == "L")
        x = centres[..., 0]
        rear = blob & (x < x[blob].min() + 0.35 * np.ptp(x[blob]))
        heels_seen.append((peak * rear * x).sum() / (peak * rear).sum())
        ev = trial.events
        t_hs = ev.time_s[(ev.kind == "heel_strike") & (ev.side == st.side)]
        t_hs = t_hs[np.argmin(np.abs(t_hs - st.start_s))]
        heels_true.append(trial.motion[f"heel_{st.side.lower()}"][trial.motion.frame_at(t_hs), 0])
    assert len(heels_seen) >= 3
    err = np.diff(heels_seen) - np.diff(heels_true)
    assert np.abs(err).max() <= 0.01, err


def test_equal_load_moments_fall_inside_double_support(trial, walkway, rendered):
    pressure, truth = rendered
    left = walkway.sensel_centres_m()[..., 1] > walk_line_y(trial, walkway)
    f_l = (pressure.kpa * left).sum(axis=(1, 2))
    f_r = (pressure.kpa * ~left).sum(axis=(1, 2))
    d = f_l - f_r
    t = truth.times_s
    full = [st for st in truth.steps if st.coverage >= FULL]
    found = 0
    for (t0, t1), t_eq in zip(truth.double_support_s, truth.equal_load_s, strict=True):
        assert t0 < t_eq < t1
        if sum(st.start_s <= t_eq <= st.end_s for st in full) < 2:
            continue  # a foot is (partly) off the sensors
        k = np.flatnonzero((np.sign(d[:-1]) != np.sign(d[1:])) & (t[:-1] >= t0 - 0.02)
                           & (t[1:] <= t1 + 0.02))
        assert len(k) == 1
        k = k[0]
        t_cross = t[k] + d[k] / (d[k] - d[k + 1]) * (t[k + 1] - t[k])
        assert t0 < t_cross < t1
        assert abs(t_cross - t_eq) <= 0.005
        found += 1
    assert found >= 2


def test_motion_only_input_times_stances_from_floor_contact(trial, walkway, rendered):
    pressure, truth = rendered
    m = trial.motion
    again, t2 = render_pressure(m, walkway, body_mass_kg=trial.subject.mass_kg)
    assert len(t2.steps) == len(truth.steps)
    for a, b in zip(truth.steps, t2.steps, strict=True):
        assert a.side == b.side
        assert np.linalg.norm(a.heel_m - b.heel_m) <= 1e-3
        assert np.linalg.norm(a.m_m - b.m_m) <= 1e-3
        if not b.complete:
            continue
        s = b.side.lower()
        low = np.fmin(m[f"heel_{s}"][:, 2], m[f"toe_{s}"][:, 2])
        for t in (b.start_s, b.end_s):  # the lowest sole point crosses 10 mm
            assert np.interp(t, m.times_s, low) == pytest.approx(low.min() + 0.010, abs=1e-4)
    assert again.force_n().sum() == pytest.approx(pressure.force_n().sum(), rel=0.05)


def test_same_seed_gives_identical_noisy_output(trial, walkway):
    kw = dict(noise_kpa=3.0, threshold_kpa=5.0)
    a, _ = render_pressure(trial, walkway, rng=np.random.default_rng(11), **kw)
    b, _ = render_pressure(trial, walkway, rng=np.random.default_rng(11), **kw)
    c, _ = render_pressure(trial, walkway, rng=np.random.default_rng(12), **kw)
    assert np.array_equal(a.kpa, b.kpa) and not np.array_equal(a.kpa, c.kpa)
    assert a.kpa.min() == 0.0 and not ((a.kpa > 0) & (a.kpa < 5.0)).any()
    heavy, _ = render_pressure(trial, walkway, body_mass_kg=160.0)
    assert heavy.kpa.max() == walkway.max_kpa  # saturation, seed 000 §3
    with pytest.raises(InvalidInput):
        render_pressure(trial, walkway, noise_kpa=1.0)
    with pytest.raises(InvalidInput):
        render_pressure(trial.motion, walkway)  # no mass
    with pytest.raises(InvalidInput):
        render_pressure(trial.motion.select(["heel_l", "heel_r"]), walkway, body_mass_kg=70)


def test_pressure_round_trips_through_the_tekscan_ascii_format(tmp_path, rendered):
    pressure, truth = rendered
    k = pressure.frame_at(truth.steps[3].peak_s)
    part = pressure.slice_frames(k - 5, k + 5)
    path = tmp_path / "walk.txt"
    write_pressure_ascii(path, part)
    back = read_pressure_ascii(path)
    assert back.kpa.shape == part.kpa.shape == (10, 208, 44)
    assert np.allclose(back.kpa, part.kpa, rtol=1e-10, atol=1e-9)
    assert back.rate_hz == pytest.approx(50.0, rel=1e-12)
    assert back.pitch_m == pytest.approx((0.0084, 0.0084), rel=1e-12)
    assert back.t0_s == pytest.approx(part.t0_s, abs=1e-9)


# -- the camera: seed 000 §2.1.2, eq. (2)–(6), written out by hand ------------------------

def image_plane_m(camera, uv, focal_m):
    """Pixels → the seed's image-plane coordinates (x', y'), metres.

    Seed 000 eq. (3), (X, Y, Z) = −γ (x, y, p): the image plane lies at z = +p and the
    object at Z < 0, so O1-xyz is X = x_cv, Y = −y_cv (up), Z = −z_cv (OpenCV camera
    axes x right, y down, z forward); then x' = −p x_n and y' = p y_n.
    """
    x_n = (uv[:, 0] - camera.K[0, 2]) / camera.K[0, 0]
    y_n = (uv[:, 1] - camera.K[1, 2]) / camera.K[1, 1]
    return np.stack([-focal_m * x_n, focal_m * y_n], axis=-1)


def o1_to_lab(camera, xyz):
    """Seed O1-xyz points (…, 3) → lab points."""
    x_cv = xyz * np.array([1.0, -1.0, -1.0])
    return (x_cv - camera.t) @ camera.R


@pytest.mark.parametrize("side", ["R", "L"])
@pytest.mark.parametrize("distance_m", [2.33, 1.85])  # seed 000 Table 3, distances 1 and 2
def test_camera_image_satisfies_eq2_and_gammas_recover_the_corners(walkway, rendered, side,
                                                                   distance_m):
    p = 0.027
    cam = walkway_camera(walkway, distance_m=distance_m, side=side, focal_mm=27.0)
    xa, xb, xc, xd = image_plane_m(cam, frame_corner_pixels(cam, walkway), p)
    ratios = [xa[1] / xa[0], xb[1] / xb[0], -xc[1] / xc[0], -xd[1] / xd[0]]  # eq. (2)
    assert np.ptp(ratios) <= 1e-9
    assert abs(xb[1] - xc[1]) <= 1e-12 and abs(xb[0] + xc[0]) <= 1e-12  # mirror about y'
    L, W = walkway.frame_length_m, walkway.frame_width_m
    g_b = g_c = L / (xb[0] - xc[0])            # eq. (4)
    g_a = g_b * xb[0] / xa[0]                  # eq. (5)
    assert g_b * p == pytest.approx(distance_m, abs=1e-12)
    rec = {k: -g * np.array([x[0], x[1], p])   # eq. (3)
           for k, g, x in (("a", g_a, xa), ("b", g_b, xb), ("c", g_c, xc))}
    true = dict(zip("abcd", walkway.frame_corners_m(side), strict=True))
    for k, xyz in rec.items():
        assert np.linalg.norm(o1_to_lab(cam, xyz) - true[k]) <= 1e-9
    assert np.linalg.norm(rec["a"] - rec["b"]) == pytest.approx(W, abs=1e-9)
    # eq. (6), read with eq. (3)'s minus: sensor position (i along ba, j along bc) in cs units
    _, truth = rendered
    cs = walkway.pitch_m
    for st in truth.steps[:4]:
        x_w, y_w = st.m_m if side == "R" else (L - st.m_m[0], W - st.m_m[1])
        i, j = y_w / cs, x_w / cs
        pb, pa, pc = (-rec[k] for k in "bac")
        m_o1 = -(pb + i * (pa - pb) * cs / W + j * (pc - pb) * cs / L)
        assert np.linalg.norm(o1_to_lab(cam, m_o1) - walkway.to_lab(st.m_m)) <= 1e-9


def test_misaligned_camera_is_reproducible_and_breaks_eq2(walkway):
    a = walkway_camera(walkway, misalignment_deg=0.5, rng=np.random.default_rng(3))
    b = walkway_camera(walkway, misalignment_deg=0.5, rng=np.random.default_rng(3))
    assert np.array_equal(a.R, b.R) and np.array_equal(a.t, b.t)
    assert np.allclose(a.center, walkway_camera(walkway).center, atol=1e-12)
    x = image_plane_m(a, frame_corner_pixels(a, walkway), 0.027)
    ratios = [x[0, 1] / x[0, 0], x[1, 1] / x[1, 0], -x[2, 1] / x[2, 0], -x[3, 1] / x[3, 0]]
    assert np.ptp(ratios) > 1e-4
    with pytest.raises(InvalidInput):
        walkway_camera(walkway, misalignment_deg=0.5)
    with pytest.raises(InvalidInput):
        walkway_camera(walkway, distance_m=0.3)  # the frame does not fit in the image
