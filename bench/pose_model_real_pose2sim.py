"""A real BODY_25B recording read by its true order, and as BODY_25 (a reader by count).

Data (how it is obtained): the Pose2Sim 0.3.6 source archive from PyPI ships
``Pose2Sim/Demo`` in Pose2Sim's former project layout: OpenPose BODY_25B JSON of four
synchronised 60 fps cameras filming one person (``pose-2d/cam1_json`` …, 100 frames),
the Qualisys calibration of those cameras (``calib-2d/Calib.qca.txt``) and
``User/Config.toml`` naming ``pose_model = 'BODY_25B'``::

    pip download pose2sim==0.3.6 --no-deps --no-binary :all: -d /tmp/p2s036
    tar xzf /tmp/p2s036/pose2sim-0.3.6.tar.gz -C /tmp/p2s036

Run from the repository root::

    .venv/bin/python bench/pose_model_real_pose2sim.py \\
        /tmp/p2s036/pose2sim-0.3.6/Pose2Sim/Demo

It prints (a) what :func:`gaitscope.io.pose2sim.read_pose2sim_project` reads of the
folder, (b) the pose model :func:`gaitscope.io.openpose.openpose_pose_model` tells
from the files alone (the Config's model set aside) and the share of the frames whose
anatomy fits each candidate, and (c) for the keypoints read as BODY_25B and as BODY_25,
triangulated with the demo's setting (15 px rejection): the reprojection error of each
named 3D joint against the 2D keypoint of the same name in the true order (px, median
and 95th percentile over cameras, frames and joints).  Read in the wrong order the
joints still triangulate (the same pixels), but each carries another joint's name.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitscope.camera.triangulate import triangulate
from gaitscope.io.openpose import load_openpose, openpose_pose_model, read_openpose
from gaitscope.io.pose2sim import read_pose2sim_project
from gaitscope.skeleton import POSE_MODEL_TITLES


def by_name_px(kp, truth, rig) -> np.ndarray:
    """Reprojection of each named triangulated joint against ``truth``'s keypoint of the
    same name: ``(n,)`` px over cameras, frames and the joints both name."""
    motion = triangulate(kp, rig, max_reprojection_px=15.0).motion
    common = [n for n in motion.names if n in truth.names]
    X = np.stack([motion[n] for n in common], axis=1)            # (frames, joints, 3)
    out = []
    for c, cam in enumerate(rig):
        uv = cam.project(X.reshape(-1, 3)).reshape(*X.shape[:2], 2)
        ref = truth.xy[c][:, [truth.names.index(n) for n in common]]
        e = np.linalg.norm(uv - ref, axis=-1)
        out.append(e[np.isfinite(e)])
    return np.concatenate(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("demo", type=Path, nargs="?",
                        default=Path("/tmp/p2s036/pose2sim-0.3.6/Pose2Sim/Demo"))
    args = parser.parse_args()
    if not args.demo.is_dir():
        sys.exit(f"{args.demo}: not found; see this script's docstring for the download")
    project = read_pose2sim_project(args.demo)
    rate = project.rate_hz or 60.0
    print(f"project: Config {', '.join(str(c) for c in project.config)}; pose model "
          f"{POSE_MODEL_TITLES.get(project.pose_model or '', '—')}; {rate:g} Hz; calibration "
          f"{project.calibration.name}; keypoints {', '.join(k.name for k in project.keypoints)}"
          f" matched {project.matched_by}")
    rec = load_openpose(project.keypoints)
    choice = openpose_pose_model(rec)
    print(f"told from the files: {choice.title} ({choice.how}); anatomy fits "
          + ", ".join(f"{POSE_MODEL_TITLES[m]} {100 * f:.0f} %" for m, f in choice.fit.items())
          + f" of {choice.checked} camera frames")
    print(f"  note: {choice.note}")
    rig = project.rig
    truth = replace(read_openpose(rec, rate_hz=rate, model="body25b"), camera_names=rig.names)
    print("\nreprojection by joint name against the true order (15 px rejection):")
    print(f"  {'read as':<10} {'median px':>10} {'95 % px':>9} {'joints':>7}")
    for model in ("body25b", "body25"):
        kp = replace(read_openpose(rec, rate_hz=rate, model=model), camera_names=rig.names)
        e = by_name_px(kp, truth, rig)
        n = len({n for n in kp.names if n in truth.names})
        print(f"  {POSE_MODEL_TITLES[model]:<10} {np.median(e):>10.1f} "
              f"{np.percentile(e, 95):>9.1f} {n:>7}")


if __name__ == "__main__":
    main()
