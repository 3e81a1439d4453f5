"""Seed 000's vision–tactile skeleton on the walkway twin, and on the seed's own tables.

Part 1 — the twin (``walkway_lab``, seeds 0–2): the camera of seed 000 at its two
distances (Table 3: γ_b ≈ 86.17 → 2.33 m and 68.42 → 1.85 m), on the walker's right
and on the left.  The twin always walks lab +x from the same start; "left side" here is
the camera moved to the walker's left (``walkway_camera(side="L")``), the walker then
crossing the image right to left (the seed instead had the subject walk the other way;
geometrically the same).  Frames: the equal-load moments of each double support
(seed 000 §2.1.1, the widest step), exact keypoints (camera projection of the true
joints), M points = the twin's ``FootStep.m_m`` through eq. (6).  Printed: per bone the
mean and max |error| of the paper's method (``proximal="paper"``, eqs. 10–13 with
thigh / upper-arm slopes from the hip / shoulder keypoints) and of the
back-projected hip / shoulder keypoints (``proximal="keypoints"``), and the mean
left-right-averaged error (Table 8's statistic).

Part 2 — time per frame: one batched solve over 100 000 frames against a loop of
single-frame solves (the seed's LabVIEW took 6.7–57.2 µs per model, Table 5).

Part 3 — the seed's Tables 1, 3 and 4 through eqs. (6)–(9): shank K–A and forearm E–W
(hips and shoulders need H', S' slopes the seed does not tabulate).  Compared with
Tables 7–8.

Part 4 — beyond the paper: :class:`~gaitscope.tactile.bone_fit.PassBoneFit` over every
6th frame (100 Hz motion) of the pass, camera pose from the frame corners (no position
adjustment), M known at each step's pressure peak (±20 ms); with the adjusted camera
and, at 2.33 m, with one turned by N(0, 2°) about its centre (eq. (2) broken; at 1.85 m
the turned frame leaves the image), against seed 000's per-frame method on the same
misaligned camera (γ from eqs. 4–5 regardless).

Part 5 — the whole pipeline (``run_walkway``) on the twin's camera keypoints (BODY_25
projections, hidden where the body occludes them or outside the image), seeds 0–5, the
two distances and both sides, 30 and 60 fps: T1 error of the paper's moments alone and
after the stance refinement; bone-length errors of the paper's method and of the
least-squares pass fit (every 2nd frame, M in every planted-forefoot frame); fit time.

Part 6 — noisy keypoints: the simulated detector at 0.5 % and 1.5 % of body height
(σ), with the keypoints low-passed at 4 Hz and ``--smooth`` settings, seeds 0–5.

Run: ``.venv/bin/python bench/walkway_twin.py`` (``--part 5`` for one part)
"""

from __future__ import annotations

import time

import numpy as np

from gaitscope.sim import walkway as ww
from gaitscope.sim.scenes import walkway_lab
from gaitscope.tactile import bone_fit as bf
from gaitscope.tactile import skeleton as sk
from gaitscope.tactile import spatial as sp

P = 0.027
MIRROR = np.arange(12).reshape(6, 2)[:, ::-1].ravel()   # swap _r and _l
MIRROR3 = np.r_[MIRROR, 12, 13]


def twin_frames(seed: int, distance_m: float, side: str, misalignment_deg: float = 0.0):
    """Image points (n, 12, 2), M points (n, 2, 3) and true joints (n, 14, 3), O1;
    labels swapped to near/far order when the camera is on the left."""
    scene = walkway_lab(seed=seed)
    walkway, truth, motion = (scene.sensors["walkway"], scene.sensors["pressure_truth"],
                              scene.trial.motion)
    cam = ww.walkway_camera(walkway, distance_m=distance_m, side=side,
                            misalignment_deg=misalignment_deg, rng=np.random.default_rng(5))
    corners = sp.image_coordinates(cam, ww.frame_corner_pixels(cam, walkway), focal_m=P)
    g = sp.frame_gammas(corners)
    idx = [int(np.argmin(abs(motion.times_s - t))) for t in truth.equal_load_s]
    lab = np.stack([motion[n][idx] for n in sk.JOINTS_2D], 1)
    m = []
    for t in motion.times_s[idx]:
        on = {s.side: s.m_m for s in truth.steps if s.start_s <= t <= s.end_s}
        m.append([on["R"], on["L"]])
    m = np.array(m)
    if side == "L":
        m = np.array([walkway.frame_length_m, walkway.frame_width_m]) - m
    m_o1 = sp.walkway_to_camera(m, corners, g, focal_m=P)
    image = sp.image_coordinates(cam, cam.project(lab), focal_m=P)
    true = sp.lab_to_o1(cam, np.concatenate([lab, lab[:, 0:2].mean(1, keepdims=True),
                                             lab[:, 6:8].mean(1, keepdims=True)], 1))
    if side == "L":
        image, m_o1, true = image[:, MIRROR], m_o1[:, ::-1], true[:, MIRROR3]
    return image, m_o1, true, g


def lengths(joints):
    ix = {n: k for k, n in enumerate(sk.JOINTS_3D)}
    return {b: np.linalg.norm(joints[:, ix[a]] - joints[:, ix[c]], axis=-1)
            for b, (a, c) in sk.BONES.items()}


def part1() -> None:
    print("Part 1 — twin, exact keypoints, equal-load frames; bone-length error, mm")
    print(f"{'':24s}{'':10s}" + "".join(f"{b:>16s}" for b in sk.BONES))
    both = {}
    for dist in (2.33, 1.85):
        for side in ("R", "L"):
            frames = [twin_frames(s, dist, side) for s in range(3)]
            image = np.concatenate([f[0] for f in frames])
            m = np.concatenate([f[1] for f in frames])
            true = lengths(np.concatenate([f[2] for f in frames]))
            g = frames[0][3]
            for proximal in ("paper", "keypoints"):
                est = sk.WalkwaySkeleton(P, proximal=proximal).solve(image, m).bone_lengths_m_
                err = {b: (est[b] - true[b]) * 1e3 for b in sk.BONES}
                both.setdefault((dist, proximal), []).append(err)
                label = f"d={dist} m {side} (γb {g[1]:.2f})"
                print(f"{label:24s}{proximal:10s}" + "".join(
                    f"{np.nanmean(np.abs(e)):7.1f}/{np.nanmax(np.abs(e)):7.1f} "
                    for e in err.values()) + f"  [{len(image)} frames, "
                    f"{np.isnan(est['thigh']).sum()} NaN]")
    print("  (mean/max |error| per bone; seed 000: within ±5 mm, goal ±2 mm)")
    print("Mean over frames of the (right camera + left camera)/2 error (Table 8's "
          "statistic), mm; % of the true mean length")
    for (dist, proximal), (er, el) in both.items():
        print(f"  d={dist} m {proximal:10s}" + "".join(
            f"{b}: {np.nanmean((er[b] + el[b]) / 2):+6.1f} " for b in sk.BONES))


def part2() -> None:
    image, m, _, _ = twin_frames(0, 2.33, "R")
    n = 100_000
    reps = -(-n // len(image))
    big_i, big_m = np.tile(image, (reps, 1, 1))[:n], np.tile(m, (reps, 1, 1))[:n]
    solver = sk.WalkwaySkeleton(P)
    solver.solve(big_i[:10], big_m[:10])
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        solver.solve(big_i, big_m)
        runs.append((time.perf_counter() - t0) / n)
    batched = min(runs)
    k = 2000
    t0 = time.perf_counter()
    for f in range(k):
        solver.solve(big_i[f:f + 1], big_m[f:f + 1])
    single = (time.perf_counter() - t0) / k
    print(f"\nPart 2 — solve time: batched {batched * 1e6:.3f} µs/frame over {n} frames "
          f"(best of 5, median {np.median(runs) * 1e6:.3f}); "
          f"one frame per call {single * 1e6:.1f} µs (ratio {single / batched:.0f}×); "
          "seed 000 Table 5: 6.7–57.2 µs")


# seed 000 Tables 1–2 (image mm): E_R, E_L, W_R, W_L, K_R, K_L, A_R, A_L; (x, y) per
# sample: right d1, left d1, right d2, left d2
_T12 = np.array([
    [[-7.452460, -4.890322], [-3.477000, -3.979388], [-9.523121, -2.909576],
     [-3.189796, -1.928369], [-4.066684, 2.602730], [-5.590436, 2.630228],
     [2.491428, 5.981522], [-6.074492, 6.126433]],
    [[8.665001, -4.305875], [4.968015, -3.970222], [8.779359, -1.313805],
     [3.652465, -1.858532], [6.189723, 2.878149], [7.462935, 2.692209],
     [6.050922, 6.682509], [8.922524, 5.957952]],
    [[-9.393923, -5.157884], [-4.884211, -4.140013], [-11.307887, -2.329494],
     [-4.996387, -1.505420], [-6.001164, 2.927471], [-7.078833, 3.306336],
     [-2.813114, 7.449841], [-7.410994, 8.184436]],
    [[9.780644, -4.500109], [5.889861, -4.672082], [9.250757, -1.227818],
     [4.033948, -1.868571], [7.081452, 3.507117], [8.652780, 3.024806],
     [7.230291, 8.588617], [10.706854, 7.593006]]]) * 1e-3
_GAMMA = {1: (101.15897, 86.169681), 2: (84.90186, 68.420524)}    # Table 3: γ_a, γ_b
# Table 4 as read (OCR "Q" read as 9): per sample (along, across) of two M points;
# only the across index i enters z (eq. 6 with a, b at the frame's far / near edge)
_T4_ACROSS = np.array([[9, 29], [9, 33], [11, 35], [11, 34]], float)
_T78 = {"shank": ((None, None, 335.326, 347.36), (342.731, 341.343), 345.0),
        "forearm": ((None, None, 239.084, 260.097), (251.997, 249.5905), 249.0)}


def part3() -> None:
    print("\nPart 3 — seed 000 Tables 1, 3, 4 through eqs. (6)–(9), mm (p = 27 mm, "
          "O2 origin on the first sensor, i·8.4 mm from b)")
    for fix in (False, True):
        t = _T12.copy()
        if fix:
            t[0, 6, 0] *= -1   # Table 1: A_R x of 'right side of distance 1' lost its minus
        out = {"shank": [], "forearm": []}
        for s in range(4):
            ga, gb = _GAMMA[1 if s < 2 else 2]
            i = _T4_ACROSS[s] * 0.0084
            z_m = -P * (gb + i / 0.455 * (ga - gb))       # eq. (6), Z only
            z5 = sk.plane5_depth(np.array([0, 0, z_m[0]]), np.array([0, 0, z_m[1]]))
            for bone, (a, b) in (("shank", (4, 6)), ("forearm", (0, 2))):
                lr = np.linalg.norm(t[s, a:a + 2] - t[s, b:b + 2], axis=-1)
                z_r, _ = sk.pair_plane_depths(z5, lr[0], lr[1])
                out[bone].append(float(-z_r / P * lr[0]) * 1e3)
        print(f"  Table 1 A_R x {'−2.49 (sign restored)' if fix else '+2.49 (as printed)'}:")
        for bone, vals in out.items():
            t7, t8, truth = _T78[bone]
            print(f"    {bone:8s} samples R1 L1 R2 L2: "
                  + " ".join(f"{v:7.1f}" for v in vals)
                  + f" | Table 7 (d2 R, L): {t7[2]:.1f} {t7[3]:.1f}"
                  f" | means d1 {np.mean(vals[:2]):.1f} d2 {np.mean(vals[2:]):.1f}"
                  f" vs Table 8 {t8[0]:.1f} {t8[1]:.1f}, measured {truth:.0f}")


def pass_fit(seed: int, distance_m: float, side: str, misalignment_deg: float):
    """PassBoneFit on one pass: (errors mm by LENGTH_NAMES, sd mm, seconds)."""
    scene = walkway_lab(seed=seed)
    motion, truth, walkway = (scene.trial.motion, scene.sensors["pressure_truth"],
                              scene.sensors["walkway"])
    cam = ww.walkway_camera(walkway, distance_m=distance_m, side=side,
                            misalignment_deg=misalignment_deg, rng=np.random.default_rng(5))
    idx = np.arange(0, motion.n_frames, 6)
    t = motion.times_s[idx]
    lab = np.stack([motion[n][idx] for n in sk.JOINTS_2D], 1)
    m = np.full((len(idx), 2, 3), np.nan)
    size = np.array([walkway.frame_length_m, walkway.frame_width_m])
    for s in truth.steps:
        xy = s.m_m if side == "R" else size - s.m_m     # O2 turns with the camera
        m[np.abs(t - s.peak_s) < 0.021, "RL".index(s.side)] = [*xy, 0.0]
    rays, centre = bf.walkway_rays(cam, ww.frame_corner_pixels(cam, walkway),
                                   cam.project(lab))
    t0 = time.perf_counter()
    fit = bf.PassBoneFit().fit(rays, centre, m)
    dt = time.perf_counter() - t0
    ix = {n: k for k, n in enumerate(sk.JOINTS_2D)}
    true = {b: np.linalg.norm(lab[:, ix[a]] - lab[:, ix[c]], axis=-1).mean()
            for b, (a, c) in sk.BONES.items() if b != "trunk"}
    true["trunk"] = np.linalg.norm(lab[:, 0:2].mean(1) - lab[:, 6:8].mean(1), axis=-1).mean()
    true["foot"] = np.linalg.norm(motion["ankle_r"] - motion["toe_r"], axis=-1).mean()
    err = np.array([fit.lengths_m_[k] - true[n] for k, n in enumerate(bf.LENGTH_NAMES)])
    return err * 1e3, fit.lengths_sd_m_ * 1e3, dt, len(idx)


def part4() -> None:
    print("\nPart 4 — least squares over the pass (PassBoneFit), error ± sd, mm")
    print(f"{'':28s}" + "".join(f"{n:>15s}" for n in bf.LENGTH_NAMES))
    for mis, dists in ((0.0, (2.33, 1.85)), (2.0, (2.33,))):
        for dist in dists:
            for side in ("R", "L"):
                err, sd, dt, n = pass_fit(0, dist, side, mis)
                print(f"d={dist} {side} mis={mis:.0f}° ({n} fr, {dt:.1f} s)"
                      + "".join(f"  {e:+6.1f}±{u:4.1f}" for e, u in zip(err, sd, strict=True)))
        if mis:
            image, m, true, _ = twin_frames(0, 2.33, "R", misalignment_deg=mis)
            for proximal in ("paper", "keypoints"):
                est = sk.WalkwaySkeleton(P, proximal=proximal).solve(image, m).bone_lengths_m_
                tl = lengths(true)
                print(f"  seed 000 per frame, d=2.33 R mis={mis:.0f}°, {proximal}: median error "
                      + " ".join(f"{b} {np.nanmedian(est[b] - tl[b]) * 1e3:+.1f}"
                                 for b in sk.BONES))


def _pipeline_case(seed: int, distance_m: float, side: str, fps: float, noise: float = 0.0,
                   smooth: bool = False):
    """(T1 error paper, refined; {bone: (paper, lsq) error mm}; fit seconds)."""
    import dataclasses

    from gaitscope.data import Motion
    from gaitscope.filters import butterworth
    from gaitscope.pipelines.walkway import run_walkway
    from gaitscope.sim.cameras import smooth_at
    from gaitscope.sim.detector import detect_keypoints

    scene = walkway_lab(seed=seed)
    walkway, motion = scene.sensors["walkway"], scene.trial.motion
    cam = ww.walkway_camera(walkway, distance_m=distance_m, side=side)
    start = 0.137
    t = start + np.arange(int((motion.times_s[-1] - start) * fps)) / fps
    clean = {} if noise else {"dropout_fraction": 0.0, "swap_fraction": 0.0}
    kp, _ = detect_keypoints(Motion(smooth_at(motion, t), motion.names, fps), cam,
                             model="body25", rng=np.random.default_rng([seed, 3]),
                             noise_frac=noise, **clean)
    if smooth:
        kp = dataclasses.replace(kp, xy=butterworth(kp.xy[0], fps, cutoff_hz=4.0)[None])
    args = (scene.sensors["pressure"], kp, cam, ww.frame_corner_pixels(cam, walkway))
    cut = {"smooth": smooth}
    paper = run_walkway(*args, side=side, refine_clock=False, fit_pass=False, **cut)
    t0 = time.perf_counter()
    res = run_walkway(*args, side=side, **cut)
    dt = time.perf_counter() - t0
    s = "r" if side == "R" else "l"     # the near side's bones (what the paper reports)
    pairs = {"thigh": ("hip", "knee"), "shank": ("knee", "ankle"), "foot": ("ankle", "toe"),
             "upper_arm": ("shoulder", "elbow"), "forearm": ("elbow", "wrist")}
    err = {}
    for bone, (a, b) in pairs.items():
        true = np.linalg.norm(motion[f"{a}_{s}"] - motion[f"{b}_{s}"], axis=1).mean()
        pe = res.paper_lengths_m.get(bone, np.nan)
        le = (res.fit_lengths_m or {}).get(bone, np.nan)
        err[bone] = ((pe - true) * 1e3, (le - true) * 1e3)
    return (paper.t1_s - start) * 1e3, (res.t1_s - start) * 1e3, err, dt


def _summary(rows, label):
    t_paper = np.array([r[0] for r in rows])
    t_ref = np.array([r[1] for r in rows])
    bones = rows[0][2].keys()
    txt = (f"{label:30s} T1 paper {np.median(t_paper):+5.1f} [{t_paper.min():+5.1f}, "
           f"{t_paper.max():+5.1f}] refined {np.median(np.abs(t_ref)):4.1f} |max| "
           f"{np.abs(t_ref).max():5.1f} ms |")
    for b in bones:
        pe = np.array([r[2][b][0] for r in rows])
        le = np.array([r[2][b][1] for r in rows])
        txt += (f" {b} {np.nanmedian(np.abs(pe)):5.1f}/{np.nanmedian(np.abs(le)):4.1f}"
                f" (max {np.nanmax(np.abs(le)):5.1f})" if np.isfinite(pe).any() else
                f" {b} —/{np.nanmedian(np.abs(le)):4.1f} (max {np.nanmax(np.abs(le)):5.1f})")
    return txt + f" | fit+run {np.median([r[3] for r in rows]):.2f} s"


def part5() -> None:
    print("\nPart 5 — run_walkway on the twin camera's keypoints, seeds 0–5; T1 error "
          "(ms) and |bone error| median paper/least squares (mm)")
    for dist in (2.33, 1.85):
        for side in ("R", "L"):
            for fps in (30.0, 60.0):
                rows = [_pipeline_case(seed, dist, side, fps) for seed in range(6)]
                print(_summary(rows, f"d={dist} {side} {fps:.0f} fps"))


def part6() -> None:
    print("\nPart 6 — noisy detector keypoints, d=2.33 R 30 fps, seeds 0–5")
    for noise in (0.005, 0.015):
        for smooth in (False, True):
            rows = [_pipeline_case(seed, 2.33, "R", 30.0, noise, smooth) for seed in range(6)]
            print(_summary(rows, f"σ={100 * noise:.1f}% H {'smoothed' if smooth else 'raw'}"))


if __name__ == "__main__":
    import sys

    parts = {"1": part1, "2": part2, "3": part3, "4": part4, "5": part5, "6": part6}
    chosen = sys.argv[sys.argv.index("--part") + 1:] if "--part" in sys.argv else parts
    for k in chosen:
        parts[k]()
