"""Multi-person association on a real recording: Pose2Sim's Demo_MultiPerson.

The same data source, calibration and environments as ``bench/stereo_real_pose2sim.py``
(see its docstring for the installs): the Pose2Sim 0.10.49 wheel's
``Demo_MultiPerson`` (four synchronised 60 fps videos of several people, the same
Qualisys calibration as the single-person demo).  MediaPipe Pose finds one person per
image, so ``bench/_mediapipe_keypoints.py --multi`` finds several by masking (find one,
grey out their box, search again) — a crude multi-person detector, for want of one
that ships its model.  Run from the repository root::

    .venv/bin/python bench/association_real_pose2sim.py /tmp/p2s/pose2sim-0.10.49-py3-none-any.whl

It prints the detections per camera, then for gaitscope's
:class:`~gaitscope.camera.associate.PersonAssociator` followed by
:func:`~gaitscope.camera.triangulate.triangulate` (15 px rejection) and for Pose2Sim's
own ``personAssociation.associate_all`` then ``triangulation.triangulate_all`` (run on
a project folder holding the same JSON files and Pose2Sim's conversion of the same
calibration, with the demo's Config.toml, ``interpolation = 'none'`` and
``fill_large_gaps_with = 'nan'`` so that only triangulated points are compared): the
people found, frames and points triangulated per person, the reprojection error
against the nearest detection of the same keypoint (px, lens included, the same
definition for both), the median distance between the matched people (mm) and the
seconds each took (Pose2Sim's include its file reading and writing).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from gaitscope.camera.associate import PersonAssociator
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import CameraRig, Keypoints2D
from gaitscope.io.openpose import read_openpose_people
from gaitscope.io.qualisys import read_qualisys_calibration
from gaitscope.io.trc import read_trc

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stereo_real_pose2sim import (  # noqa: E402
    LIKELIHOOD_MIN,
    THRESHOLD_PX,
    extract,
    import_path,
    mediapipe_folders,
    video_info,
)

# The pixel gates, twice PersonAssociator's defaults (its Notes: for a noisier detector
# or larger images) — MediaPipe on 1088 × 1920 images with f ≈ 1680 px.
GATES = {"max_epipolar_px": 40.0, "max_reprojection_px": 50.0, "max_track_px": 80.0}


def nearest_px(rig: CameraRig, X: np.ndarray, det: list, frames: np.ndarray,
               points: np.ndarray) -> str:
    """Distance (px) from the projection of ``X (frames, k, 3)`` (video frames
    ``frames``, keypoint indices ``points (k,)``) to the nearest detection of the same
    keypoint (likelihood ≥ 0.3) in each camera, over the triangulated points: its
    median, and the share of those views within 15 px (the views that agree)."""
    out = np.full((len(rig), len(frames), len(points)), np.nan)
    for c, cam in enumerate(rig):
        proj = cam.project(X)
        for i, f in enumerate(frames):
            d = det[c][f]
            if len(d) == 0:
                continue
            d = d[:, points]
            xy = np.where((np.nan_to_num(d[..., 2]) >= LIKELIHOOD_MIN)[..., None],
                          d[..., :2], np.nan)
            dist = np.linalg.norm(xy - proj[i][None], axis=-1)
            ok = np.isfinite(dist).any(axis=0)
            out[c, i, ok] = np.nanmin(dist[:, ok], axis=0)
    px = out[np.isfinite(out)]
    return (f"nearest-detection reprojection median {np.median(px):.2f} px, "
            f"{np.mean(px <= THRESHOLD_PX):.1%} of the views within {THRESHOLD_PX:g} px")


def ours(det: list, names: tuple, rig: CameraRig, rate: float):
    t = time.perf_counter()
    a = PersonAssociator(**GATES).fit(det, rig, rate_hz=rate, names=names)
    people = []
    for kp in a.persons_:
        conf = np.nan_to_num(kp.confidence)
        kp = Keypoints2D(np.where((conf >= LIKELIHOOD_MIN)[..., None], kp.xy, np.nan),
                         np.where(conf >= LIKELIHOOD_MIN, conf, np.nan), kp.names,
                         kp.rate_hz, kp.camera_names)
        people.append(triangulate(kp, rig, max_reprojection_px=THRESHOLD_PX)
                      .motion.positions)
    labels = np.concatenate([np.concatenate([lab for lab in cam if len(lab)])
                             for cam in a.labels_])
    return people, time.perf_counter() - t, float(np.mean(labels >= 0))


def pose2sim(demo: Path, folders: list[Path], work: Path):
    """Pose2Sim's association and triangulation on a project folder; returns
    ``[(first video frame, positions (frames, 25, 3) in the world frame)]``, the
    BLAZEPOSE keypoint indices ``(25,)`` and the seconds."""
    try:
        os.environ.setdefault("MPLBACKEND", "Agg")
        os.environ.setdefault("TQDM_DISABLE", "1")
        import rtoml
        from anytree import RenderTree
        from Pose2Sim.calibration import calib_qca_fun, toml_write
        from Pose2Sim.personAssociation import associate_all
        from Pose2Sim.skeletons import BLAZEPOSE
        from Pose2Sim.triangulation import triangulate_all
    except ImportError as exc:
        print(f"Pose2Sim: not importable ({exc}); see bench/stereo_real_pose2sim.py")
        return None
    proj = work / "p2s_project"
    (proj / "calibration").mkdir(parents=True)
    shutil.copy(demo / "Config.toml", proj / "Config.toml")
    _, C, S, D, K, R, T = calib_qca_fun(str(demo / "calibration" / "Calib.qca.txt"), 1)
    toml_write(str(proj / "calibration" / "Calib.toml"), C, S, D, K, R, T)
    for f in folders:
        shutil.copytree(f, proj / "pose" / f"{f.name}_json")
    cfg = rtoml.load(proj / "Config.toml")
    cfg["project"].update(project_dir=str(proj), multi_person=True, frame_range="all")
    cfg["pose"]["pose_model"] = "BLAZEPOSE"
    cfg["triangulation"].update(interpolation="none", fill_large_gaps_with="nan",
                                make_c3d=False)
    t = time.perf_counter()
    associate_all(cfg)
    triangulate_all(cfg)
    secs = time.perf_counter() - t
    ids = np.array([n.id for _, _, n in RenderTree(BLAZEPOSE) if n.id is not None])
    out = []
    for trc in sorted((proj / "pose-3d").glob("*.trc")):
        m = read_trc(trc)
        yup = m.positions                      # Pose2Sim writes Y-up: (Y, Z, X) of ours
        out.append((round(m.t0_s * m.rate_hz), yup[..., [2, 0, 1]]))
    return out, ids, secs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("wheel", type=Path, nargs="?",
                        default=Path("/tmp/p2s/pose2sim-0.10.49-py3-none-any.whl"))
    parser.add_argument("--cache", type=Path, default=Path("/tmp/p2s_mp_cache/multi"))
    parser.add_argument("--mp-python", default="/tmp/mpvenv/bin/python")
    parser.add_argument("--pose2sim-path", default="/tmp/p2starget")
    args = parser.parse_args()
    if not args.wheel.is_file():
        sys.exit(f"{args.wheel}: not found; pip download pose2sim==0.10.49 --no-deps -d /tmp/p2s")
    import_path(args.pose2sim_path)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        demo = extract(args.wheel, work, "Demo_MultiPerson")
        rig = read_qualisys_calibration(demo / "calibration" / "Calib.qca.txt")
        info = video_info(demo)
        folders = mediapipe_folders(demo, args.cache, args.mp_python, multi=True)
        det, names = read_openpose_people(folders, model="mediapipe33")
        rate = info[folders[0].name][1]
        print(f"Demo_MultiPerson: {len(det)} cameras, frames "
              f"{[info[f.name][0] for f in folders]} at {rate:g} fps")
        for f, cam in zip(folders, det, strict=True):
            counts = Counter(len(d) for d in cam)
            print(f"  {f.name}: frames with 0/1/2/3 people detected: "
                  f"{[counts.get(k, 0) for k in range(4)]}")
        mine, t_ours, share = ours(det, names, rig, rate)
        theirs = pose2sim(demo, folders, work)
        ids = np.arange(len(names)) if theirs is None else theirs[1]
        F = len(det[0])
        print(f"\ngaitscope PersonAssociator (gates {GATES}) + triangulate: {len(mine)} people, "
              f"{share:.1%} of the detections assigned, {t_ours:.2f} s; over the "
              f"{len(ids)} keypoints Pose2Sim's BLAZEPOSE skeleton keeps:")
        for p, X in enumerate(mine):
            ok = np.isfinite(X[:, ids, 0])
            print(f"  person {p}: {ok.any(1).sum()} frames, {ok.sum()} points; "
                  + nearest_px(rig, X[:, ids], det, np.arange(F), ids))
        if theirs is None:
            return
        people, ids, t_p2s = theirs
        print(f"\nPose2Sim associate_all + triangulate_all: {len(people)} people, "
              f"{t_p2s:.2f} s (ours ×{t_p2s / t_ours:.1f} faster)")
        for p, (f0, X) in enumerate(people):
            frames = np.arange(f0, f0 + len(X))
            ok = np.isfinite(X[..., 0])
            px = nearest_px(rig, X, det, frames, ids)
            d = [np.linalg.norm(Y[frames][:, ids] - X, axis=-1) for Y in mine]
            med = [np.nanmedian(e) if np.isfinite(e).any() else np.inf for e in d]
            q = int(np.argmin(med)) if med else -1
            both = np.isfinite(d[q]).sum() if med else 0
            print(f"  person P{p}: frames {frames[0]}–{frames[-1]}, {ok.any(1).sum()} frames, "
                  f"{ok.sum()} points; {px}; ours person {q}: median distance "
                  f"{1e3 * med[q]:.1f} mm over {both} points both triangulated")
            if med:
                Y = np.where(np.isfinite(d[q])[..., None], mine[q][frames][:, ids], np.nan)
                print(f"    ours person {q} on those points: "
                      + nearest_px(rig, Y, det, frames, ids))


if __name__ == "__main__":
    main()
