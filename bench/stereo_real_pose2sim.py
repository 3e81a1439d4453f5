"""A real multi-camera recording: Pose2Sim's demo, calibrated by Qualisys, triangulated.

Data (how it is obtained): the Pose2Sim 0.10.49 wheel from PyPI ships
``Pose2Sim/Demo_SinglePerson``: four synchronised 60 fps videos of one person
(``videos/cam01..04.mp4``), a real Qualisys calibration of those cameras
(``calibration/Calib.qca.txt``) and seven checkerboard images per camera
(``calibration/intrinsics/int_camXX_img``, 4 × 7 inner corners of 60 mm)::

    pip download pose2sim==0.10.49 --no-deps -d /tmp/p2s

There are no 2D keypoints in the wheel (Pose2Sim computes them with RTMPose, a model
download), so they are made here with MediaPipe Pose, whose model is inside its wheel,
in an environment of its own (it pulls ``opencv-contrib-python``)::

    python3 -m venv /tmp/mpvenv && /tmp/mpvenv/bin/pip install mediapipe==0.10.14

The peers are installed beside the project, never into ``.venv``::

    .venv/bin/pip install --no-deps --target /tmp/anipose aniposelib numba llvmlite \\
        tqdm jax jaxlib ml_dtypes opt_einsum
    .venv/bin/pip install --no-deps --target /tmp/p2starget \\
        /tmp/p2s/pose2sim-0.10.49-py3-none-any.whl rtoml anytree tqdm lxml \\
        matplotlib contourpy cycler kiwisolver fonttools pyparsing pillow

Run from the repository root (one command; the first run makes the MediaPipe
keypoints, ~15 s, and caches them under ``--cache``)::

    .venv/bin/python bench/stereo_real_pose2sim.py /tmp/p2s/pose2sim-0.10.49-py3-none-any.whl

It prints (a) the intrinsics our :class:`~gaitscope.camera.IntrinsicCalibration` finds
on the real checkerboard images against the Qualisys ones (converted as Pose2Sim does,
:func:`gaitscope.io.qualisys.read_qualisys_calibration`) and the RMS reprojection error
of each set of intrinsics on the detected corners (board pose fitted per view); and
(b) for the MediaPipe keypoints triangulated with the Qualisys calibration by
gaitscope's :func:`~gaitscope.camera.triangulate.triangulate`, aniposelib's
``CameraGroup.triangulate`` and Pose2Sim's own ``triangulation_from_best_cameras``
(imported from the installed wheel, run point by point as its ``triangulate_all``
does, with the demo's settings: likelihood ≥ 0.3, 15 px, 2 cameras): points
triangulated, reprojection errors, distances between the methods and points/s.
Demo_MultiPerson (several people) is in ``bench/association_real_pose2sim.py``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import cv2
import numpy as np

from gaitscope.camera import IntrinsicCalibration
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import Camera, CameraRig, Keypoints2D
from gaitscope.errors import CalibrationError
from gaitscope.io.openpose import read_openpose
from gaitscope.io.qualisys import read_qualisys_calibration

LIKELIHOOD_MIN = 0.3      # Pose2Sim demo: likelihood_threshold_triangulation
THRESHOLD_PX = 15.0       # Pose2Sim demo: reproj_error_threshold_triangulation
HELPER = Path(__file__).with_name("_mediapipe_keypoints.py")


def extract(wheel: Path, work: Path, demo: str = "Demo_SinglePerson") -> Path:
    """Extract ``Pose2Sim/<demo>/`` from the wheel (a zip) into ``work``."""
    prefix = f"Pose2Sim/{demo}/"
    with zipfile.ZipFile(wheel) as z:
        for m in z.namelist():
            if m.startswith(prefix) and not m.endswith("/"):
                z.extract(m, work)
    return work / prefix


def pct(a: float, b: float) -> str:
    return f"{100 * (a - b) / b:+7.2f} %" if b else "    n/a"


def pnp_rms(K: np.ndarray, dist: np.ndarray, views: list) -> float:
    """RMS reprojection (px) of board views, each board pose fitted by PnP."""
    sq, n = 0.0, 0
    for corners, obj in views:
        ok, r, t = cv2.solvePnP(obj, corners, K, dist)
        ok, r, t = cv2.solvePnP(obj, corners, K, dist, r, t, True,
                                cv2.SOLVEPNP_ITERATIVE)
        proj = cv2.projectPoints(obj, r, t, K, dist)[0].reshape(-1, 2)
        sq += float(((proj - corners) ** 2).sum())
        n += len(corners)
    return float(np.sqrt(sq / n))


def intrinsics(demo: Path, rig: CameraRig, raw_dist: dict) -> None:
    print("\n(a) intrinsics from the real checkerboard images vs the Qualisys calibration")
    for cam in rig:
        folder = demo / "calibration" / "intrinsics" / f"int_{cam.name}_img"
        files = sorted(folder.glob("*.jpg"))
        images = [cv2.imread(str(f)) for f in files]
        h, w = images[0].shape[:2]
        # Every view with a board, as Pose2Sim's calibration uses them: no blur check,
        # a view dropped only beyond 2 px.
        cal = IntrinsicCalibration(inner_corners=(4, 7), square_m=0.060, min_views=4,
                                   min_sharpness_ratio=0.0, max_view_error_px=2.0)
        boards = [cal.find_board(im) for im in images]
        found = sum(b is not None for b in boards)
        print(f"\n{cam.name}: {len(files)} images {w}×{h} (calibration {cam.size[0]}×"
              f"{cam.size[1]}), 4×7 board found in {found}")
        try:
            cal.calibrate(images, name=cam.name)
        except CalibrationError as exc:
            print(f"  calibration failed: {exc}")
            continue
        ours = cal.camera_
        u = cal.uncertainty_
        print(f"  views used {cal.used_views_.tolist()}, rejected {cal.rejected_views_}; "
              f"per-view RMS px {np.round(cal.per_view_error_px_, 3).tolist()}, "
              f"overall {cal.rms_px_:.3f} px")
        print(f"  {'':4s} {'ours':>11s} {'± 3σ':>9s} {'Qualisys':>11s} {'diff':>10s} "
              f"{'diff %':>9s}")
        rows = [("fx", ours.K[0, 0], cam.K[0, 0]), ("fy", ours.K[1, 1], cam.K[1, 1]),
                ("cx", ours.K[0, 2], cam.K[0, 2]), ("cy", ours.K[1, 2], cam.K[1, 2]),
                ("k1", ours.dist[0], cam.dist[0]), ("k2", ours.dist[1], cam.dist[1])]
        for name, a, b in rows:
            unit = "px" if name[0] in "fc" else ""
            print(f"  {name:4s} {a:11.5f} {u[name]:9.5f} {b:11.5f} {a - b:+8.4f}{unit:2s} "
                  f"{pct(a, b)}")
        k1r, k2r = raw_dist[cam.name][:2]
        print(f"  Qualisys k1, k2 before Pose2Sim's ÷64: {k1r:.6f}, {k2r:.6f}")
        views = [b for b in boards if b is not None]
        views = [(c.astype(np.float64), o.astype(np.float64)) for c, o in views]
        for label, K, d in (("ours", ours.K, ours.dist),
                            ("Qualisys, dist ÷64 (Pose2Sim)", cam.K, cam.dist),
                            ("Qualisys, dist not ÷64", cam.K, raw_dist[cam.name]),
                            ("Qualisys K, no distortion", cam.K, np.zeros(5))):
            print(f"  RMS on the {len(views)} boards, pose per view by PnP, {label:30s}: "
                  f"{pnp_rms(K, d, views):.3f} px")


def video_info(demo: Path) -> dict:
    """Video name → (frames, fps, (width, height)) of the demo's videos."""
    info = {}
    for v in sorted((demo / "videos").glob("cam*.mp4")):
        cap = cv2.VideoCapture(str(v))
        info[v.stem] = (int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), cap.get(cv2.CAP_PROP_FPS),
                        (int(cap.get(3)), int(cap.get(4))))
        cap.release()
    return info


def mediapipe_folders(demo: Path, cache: Path, mp_python: str, multi: bool = False
                      ) -> list[Path]:
    """One OpenPose JSON folder per video under ``cache``, made by the MediaPipe helper
    (in its own environment) unless every frame is there already."""
    videos = sorted((demo / "videos").glob("cam*.mp4"))
    info = video_info(demo)
    folders = [cache / v.stem for v in videos]
    if not all(f.is_dir() and len(list(f.glob("*_keypoints.json"))) == info[f.name][0]
               for f in folders):
        if not Path(mp_python).exists():
            sys.exit(f"{mp_python} not found: python3 -m venv /tmp/mpvenv && "
                     "/tmp/mpvenv/bin/pip install mediapipe==0.10.14")
        print(f"\nrunning MediaPipe Pose ({mp_python}) on {len(videos)} videos → {cache}")
        t = time.perf_counter()
        subprocess.run([mp_python, str(HELPER), str(cache), *map(str, videos),
                        *(["--multi"] if multi else [])], check=True,
                       env={**os.environ, "GLOG_minloglevel": "2"})
        print(f"  {time.perf_counter() - t:.1f} s")
    return folders


def keypoints(demo: Path, cache: Path, mp_python: str) -> tuple[Keypoints2D, dict]:
    """The single-person MediaPipe keypoints of the demo, and its video information."""
    info = video_info(demo)
    folders = mediapipe_folders(demo, cache, mp_python)
    rate = info[folders[0].name][1]
    return read_openpose(folders, rate_hz=rate, model="mediapipe33"), info


def with_video_sizes(rig: CameraRig, info: dict, mode: str) -> CameraRig:
    """The rig for videos narrower than the calibration: ``mode`` "keep" (cropped on the
    right: K unchanged), "centre" (cropped equally both sides) or "scale" (resized)."""
    cams = []
    for cam in rig:
        w, h = info[cam.name][2]
        K = cam.K.copy()
        if (w, h) != cam.size:
            if mode == "centre":
                K[0, 2] -= (cam.size[0] - w) / 2
                K[1, 2] -= (cam.size[1] - h) / 2
            elif mode == "scale":
                K[0] *= w / cam.size[0]
                K[1] *= h / cam.size[1]
        cams.append(Camera(cam.name, (w, h), K, cam.dist, cam.R, cam.t))
    return CameraRig(tuple(cams))


def common_reprojection(rig: CameraRig, X: np.ndarray, uv: np.ndarray,
                        used: np.ndarray | None = None) -> np.ndarray:
    """Mean over the views with a detection (or the ``used (C, n)`` ones) of the pixel
    distance to the projection (lens included) of ``X (n, 3)``; ``uv (C, n, 2)``."""
    proj = np.stack([c.project(X) for c in rig])
    d = np.linalg.norm(proj - uv, axis=-1)
    if used is not None:
        d = np.where(used, d, np.nan)
    ok = np.isfinite(d).any(axis=0)
    out = np.full(d.shape[1], np.nan)
    out[ok] = np.nanmean(d[:, ok], axis=0)
    return out


def anipose(rig: CameraRig, uv: np.ndarray):
    try:
        from aniposelib.cameras import Camera as ACamera
        from aniposelib.cameras import CameraGroup
    except ImportError as exc:
        print(f"aniposelib: not importable ({exc}); see the module docstring")
        return None
    group = CameraGroup([ACamera(name=c.name, size=c.size, matrix=c.K, dist=c.dist,
                                 rvec=c.rvec, tvec=c.t) for c in rig])
    group.triangulate(uv.copy(), undistort=True)                      # JIT warm-up
    best, X = np.inf, None
    for _ in range(3):
        t = time.perf_counter()
        X = group.triangulate(uv.copy(), undistort=True)
        best = min(best, time.perf_counter() - t)
    return X, group.reprojection_error(X, uv, mean=True), best


def import_path(*paths: str) -> None:
    """Put the peers' ``--target`` folders on the path, after .venv (our numpy, cv2 win)."""
    for p in paths:
        if Path(p).is_dir() and p not in sys.path:
            sys.path.append(p)


def pose2sim(qca: Path, work: Path, x: np.ndarray, y: np.ndarray, lik: np.ndarray,
             undistort: bool):
    """Pose2Sim's own conversion and per-point triangulation, as its triangulate_all.

    ``x, y, lik (C, n)`` raw detections; returns X (n, 3), its error (n,), seconds and
    the views used (C, n)."""
    try:
        os.environ.setdefault("MPLBACKEND", "Agg")
        from Pose2Sim.calibration import calib_qca_fun, toml_write
        from Pose2Sim.common import computeP, retrieve_calib_params
        from Pose2Sim.triangulation import triangulation_from_best_cameras
    except ImportError as exc:
        print(f"Pose2Sim: not importable ({exc}); see the module docstring")
        return None
    calib = work / "Calib_qualisys.toml"
    if not calib.exists():
        _, C, S, D, K, R, T = calib_qca_fun(str(qca), 1)
        toml_write(str(calib), C, S, D, K, R, T)
    P = computeP(calib, undistort=undistort)          # rtoml reads a str as TOML text
    params = retrieve_calib_params(calib)
    config = {"triangulation": {"reproj_error_threshold_triangulation": THRESHOLD_PX,
                                "min_cameras_for_triangulation": 2,
                                "handle_LR_swap": False, "undistort_points": undistort}}
    x, y, lik = x.copy(), y.copy(), lik.copy()
    t = time.perf_counter()
    if undistort:
        for c in range(x.shape[0]):
            pts = np.stack([x[c], y[c]], -1).reshape(-1, 1, 2).astype("float32")
            und = cv2.undistortPoints(pts, params["K"][c], params["dist"][c], None,
                                      params["optim_K"][c]).reshape(-1, 2)
            x[c], y[c] = und[:, 0], und[:, 1]
    with np.errstate(invalid="ignore"):
        low = lik < LIKELIHOOD_MIN
    x[low], y[low], lik[low] = np.nan, np.nan, np.nan
    n = x.shape[1]
    X, err = np.full((n, 3), np.nan), np.full(n, np.nan)
    used = np.zeros((x.shape[0], n), dtype=bool)
    for p in range(n):
        coords = np.array((x[:, p], y[:, p], lik[:, p]))
        Q, e, _, off = triangulation_from_best_cameras(config, coords, coords, P, params)
        X[p], err[p] = Q, e
        if np.isfinite(Q).all():
            used[:, p] = True
            used[np.asarray(off, dtype=int), p] = False
    return X, err, time.perf_counter() - t, used


def shifted(kp: Keypoints2D, offsets: dict[int, int]) -> Keypoints2D:
    """``kp`` with camera ``c``'s frame ``f + offsets[c]`` put at frame ``f`` (frames
    where any camera has none are dropped)."""
    F = kp.n_frames
    lo = max([0, *(-d for d in offsets.values())])
    hi = F - max([0, *offsets.values()])
    xy, conf = kp.xy[:, lo:hi].copy(), kp.confidence[:, lo:hi].copy()
    for c, d in offsets.items():
        xy[c], conf[c] = kp.xy[c, lo + d:hi + d], kp.confidence[c, lo + d:hi + d]
    return Keypoints2D(xy, conf, kp.names, kp.rate_hz, kp.camera_names)


def sync_check(kp: Keypoints2D, rig: CameraRig, shifts: range = range(-8, 9)
               ) -> dict[int, int]:
    """Median reprojection (px, no rejection) of each camera paired with the first one,
    its keypoints shifted by ``d`` frames: lowest at ``d = 0`` when the videos are in
    step.  Returns the best ``d`` per camera."""
    print(f"  synchronisation: median reprojection px of the pair ({kp.camera_names[0]}, "
          f"camera) with the camera shifted by d = {shifts.start} … {shifts.stop - 1} "
          "frames (no rejection)")
    best = {}
    for c in range(1, kp.n_cameras):
        pair = (kp.camera_names[0], kp.camera_names[c])
        meds = []
        for d in shifts:
            k = shifted(kp, {c: d})
            k = Keypoints2D(k.xy[[0, c]], k.confidence[[0, c]], k.names, k.rate_hz, pair)
            meds.append(np.nanmedian(triangulate(k, rig.select(pair)).reprojection_px))
        best[c] = list(shifts)[int(np.argmin(meds))]
        print(f"    {pair[1]}: " + " ".join(f"{m:5.1f}" for m in meds)
              + f"   → best d = {best[c]:+d}")
    return best


def triangulation(kp: Keypoints2D, rig: CameraRig, info: dict, qca: Path, work: Path) -> None:
    C, F, N = kp.xy.shape[:3]
    print(f"\n(b) MediaPipe keypoints triangulated with the Qualisys calibration: {C} cameras, "
          f"{F} frames, {N} points")
    for name, (frames, fps, size) in info.items():
        print(f"  {name}: {frames} video frames at {fps:g} fps, {size[0]}×{size[1]}")
    conf = np.nan_to_num(kp.confidence)
    xy = np.where((conf >= LIKELIHOOD_MIN)[..., None], kp.xy, np.nan)
    kept = Keypoints2D(xy, np.where(conf >= LIKELIHOOD_MIN, conf, np.nan), kp.names,
                       kp.rate_hz, kp.camera_names)
    n = F * N
    uv = xy.reshape(C, n, 2)
    views = np.isfinite(uv[..., 0]).sum(axis=0)
    print(f"  views with likelihood ≥ {LIKELIHOOD_MIN}: {np.isfinite(uv[..., 0]).mean():.1%};"
          f" points seen by ≥ 2 cameras: {(views >= 2).sum()} of {n}")

    offsets = sync_check(kept, rig)
    for label, k in (("frames as given", kept), (f"shifted by {offsets}", shifted(kept, offsets))):
        r = triangulate(k, rig, max_reprojection_px=THRESHOLD_PX)
        r0 = triangulate(k, rig)
        print(f"    gaitscope, {label}: 15 px rejection: median reprojection "
              f"{np.nanmedian(r.reprojection_px):.2f} px, 95th percentile "
              f"{np.nanpercentile(r.reprojection_px, 95):.2f} px, "
              f"{r.n_cameras[r.n_cameras > 0].mean():.2f} views per point; no rejection: "
              f"median {np.nanmedian(r0.reprojection_px):.2f} px")
    print("  video narrower than the calibration (cam01, cam02: 1080 vs 1088 px): "
          "median reprojection px of gaitscope's triangulation per assumption:")
    for mode in ("keep", "centre", "scale"):
        r = triangulate(kept, with_video_sizes(rig, info, mode), max_reprojection_px=THRESHOLD_PX)
        print(f"    {mode:7s} {np.nanmedian(r.reprojection_px):.3f} px")
    rig = with_video_sizes(rig, info, "keep")
    raw = CameraRig(tuple(Camera(c.name, c.size, c.K, c.dist * 64, c.R, c.t) for c in rig))
    for label, r_ in (("Qualisys distortion ÷64 (Pose2Sim)", rig),
                      ("Qualisys distortion not ÷64", raw)):
        r = triangulate(kept, r_, max_reprojection_px=THRESHOLD_PX)
        print(f"  {label:36s}: median reprojection {np.nanmedian(r.reprojection_px):.3f} px, "
              f"95th percentile {np.nanpercentile(r.reprojection_px, 95):.3f} px")

    rows, results = [], {}
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        res = triangulate(kept, rig, max_reprojection_px=THRESHOLD_PX)
        best = min(best, time.perf_counter() - t)
    X = res.motion.positions.reshape(n, 3)
    results["gaitscope"] = X
    rows.append(("gaitscope triangulate (15 px rejection)", X,
                 res.reprojection_px.reshape(n), best, res.cameras_used.reshape(C, n)))
    plain = triangulate(kept, rig)
    t = time.perf_counter()
    plain = triangulate(kept, rig)
    results["gaitscope, no rejection"] = plain.motion.positions.reshape(n, 3)
    rows.append(("gaitscope triangulate (no rejection)", results["gaitscope, no rejection"],
                 plain.reprojection_px.reshape(n), time.perf_counter() - t,
                 plain.cameras_used.reshape(C, n)))
    t = time.perf_counter()
    flat = triangulate(kept, rig, confidence_weighting=False)
    results["gaitscope, no rejection, unweighted"] = flat.motion.positions.reshape(n, 3)
    rows.append(("gaitscope triangulate (no rejection, unweighted)",
                 results["gaitscope, no rejection, unweighted"],
                 flat.reprojection_px.reshape(n), time.perf_counter() - t,
                 flat.cameras_used.reshape(C, n)))
    a = anipose(rig, uv)
    if a is not None:
        results["aniposelib"] = a[0]
        rows.append(("aniposelib CameraGroup.triangulate", a[0], a[1], a[2],
                     np.isfinite(uv[..., 0])))
    for undistort in (False, True):
        p = pose2sim(qca, work, kp.xy[..., 0].reshape(C, n), kp.xy[..., 1].reshape(C, n),
                     kp.confidence.reshape(C, n), undistort)
        if p is None:
            break
        label = f"Pose2Sim triangulation (undistort_points={str(undistort).lower()})"
        results[label] = p[0]
        rows.append((label, p[0], p[1], p[2], p[3]))

    print(f"\n  {'method':52s} {'points':>6s} {'views':>5s} {'own px':>13s} "
          f"{'used px':>13s} {'all px':>13s} {'Δ ours mm':>9s} {'points/s':>9s} "
          f"{'ours ×':>6s}")
    print(f"  {'':52s} {'':6s} {'':5s}" + " {:>5s} {:>7s}".format("med", "p95") * 3
          + f" {'median':>9s}")
    ours = results["gaitscope"]
    rate0 = n / rows[0][3]
    for label, Xm, own, secs, used in rows:
        ok = np.isfinite(Xm).all(axis=1)
        com = common_reprojection(rig, Xm, uv)[ok]
        use = common_reprojection(rig, Xm, uv, used)[ok]
        both = ok & np.isfinite(ours).all(axis=1)
        d = np.linalg.norm(Xm[both] - ours[both], axis=1) * 1e3
        own_ok = own[ok & np.isfinite(own)]
        cells = "".join(f" {np.median(v):5.2f} {np.percentile(v, 95):7.2f}"
                        for v in (own_ok, use, com))
        print(f"  {label:52s} {ok.sum():6d} {used[:, ok].sum(0).mean():5.2f}{cells} "
              f"{np.median(d):9.2f} {n / secs:9.0f} {rate0 * secs / n:6.1f}")
    print("  views: mean views used per point.  own px: each method's own error "
          "(gaitscope: RMS over the views used; aniposelib: mean over the views; Pose2Sim: "
          "mean over the views used, without lens distortion).  used px / all px: mean "
          "distance to the projection with lens distortion over the views used / over every "
          "view with likelihood ≥ 0.3, the same definition for all.  Δ ours: median "
          "distance to the first row's points.  ours ×: the first row's points/s over this "
          "row's (each gaitscope call timed once after a warm-up or best of 3; aniposelib "
          "best of 3 after its JIT warm-up; Pose2Sim once).")
    names = [k for k in results if k != "gaitscope"]
    for i, a_ in enumerate(names):
        for b_ in names[i + 1:]:
            both = np.isfinite(results[a_]).all(1) & np.isfinite(results[b_]).all(1)
            d = np.linalg.norm(results[a_][both] - results[b_][both], axis=1) * 1e3
            print(f"  median distance {a_} ↔ {b_}: {np.median(d):.2f} mm")
    if "Pose2Sim triangulation (undistort_points=false)" in results:
        ref = read_qualisys_calibration(qca)
        from gaitscope.io.calibration import read_calibration_toml
        theirs = read_calibration_toml(work / "Calib_qualisys.toml")
        dk = max(np.abs(a.K - b.K).max() for a, b in zip(ref, theirs, strict=True))
        dr = max(np.abs(a.R - b.R).max() for a, b in zip(ref, theirs, strict=True))
        dt = max(np.abs(a.t - b.t).max() for a, b in zip(ref, theirs, strict=True))
        print(f"  our .qca.txt reader vs Pose2Sim's calib_qca_fun: max |ΔK| {dk:.1e} px, "
              f"|ΔR| {dr:.1e}, |Δt| {dt:.1e} m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("wheel", type=Path, nargs="?",
                        default=Path("/tmp/p2s/pose2sim-0.10.49-py3-none-any.whl"))
    parser.add_argument("--cache", type=Path, default=Path("/tmp/p2s_mp_cache/single"))
    parser.add_argument("--mp-python", default="/tmp/mpvenv/bin/python")
    parser.add_argument("--anipose-path", default="/tmp/anipose")
    parser.add_argument("--pose2sim-path", default="/tmp/p2starget")
    parser.add_argument("--skip-intrinsics", action="store_true")
    args = parser.parse_args()
    if not args.wheel.is_file():
        sys.exit(f"{args.wheel}: not found; pip download pose2sim==0.10.49 --no-deps -d /tmp/p2s")
    import_path(args.anipose_path, args.pose2sim_path)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        demo = extract(args.wheel, work)
        qca = demo / "calibration" / "Calib.qca.txt"
        rig = read_qualisys_calibration(qca)
        print(f"Qualisys calibration {qca.name}: {rig}")
        for c in rig:
            print(f"  {c.name} {c.size[0]}×{c.size[1]} f=({c.K[0, 0]:.2f}, {c.K[1, 1]:.2f}) "
                  f"c=({c.K[0, 2]:.2f}, {c.K[1, 2]:.2f}) dist={np.round(c.dist, 7).tolist()} "
                  f"centre={np.round(c.center, 3).tolist()} m")
        raw = {c.name: c.dist * 64 for c in rig}
        if not args.skip_intrinsics:
            intrinsics(demo, rig, raw)
        kp, info = keypoints(demo, args.cache, args.mp_python)
        triangulation(kp, rig, info, qca, work)


if __name__ == "__main__":
    main()
