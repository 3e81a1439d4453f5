"""Multi-person association on the twin: identities and joints against the truth.

Three simulated people walk through a 3- or 4-camera rig of seed 002's lab
(:func:`gaitscope.sim.cameras.stereo_rig`, 90° arc, 3 m, 640×480, f ≈ 700 px): one
along +x on the walkway line, one along −x 0.8 m farther (crossing the others), one
along +x 0.7 m nearer and 0.6 m ahead.  Each is seen by the detector model
(:func:`gaitscope.sim.detector.detect_keypoints`, COCO-17, default noise, dropouts and
left/right swaps) with its own generator; per camera and frame the people are stacked
and shuffled.  In a second variant the third person is only detected in frames
20–69 (enters and leaves); in a third the first two walk side by side along +x, 0.6 m
apart in depth (overlapping in the images), the third along −x 0.3 m nearer.

Printed per rig and seed: persons found / true; identity accuracy (the share of the
assigned detections given the right identity); the share of all detections assigned,
beside the share that a cross-camera match could find (the person has ≥
``min_points`` confident keypoints in common with their own detection in another
camera; tracks also keep single views near their prediction); per person the MPJPE of
:func:`gaitscope.camera.triangulate` on the associated keypoints, as a ratio to the
MPJPE of the same triangulation on the person's own (truth-associated) detections,
the peer measured in the same run; the association's time per frame, and its ratio
to the time :func:`~gaitscope.camera.triangulate` takes for the truth-associated
persons.

Run: ``.venv/bin/python bench/association_twin.py``
"""

from __future__ import annotations

import sys
import time

import numpy as np

from gaitscope.camera.associate import PersonAssociator, merge_detections
from gaitscope.camera.triangulate import triangulate
from gaitscope.sim.anthropometry import random_body
from gaitscope.sim.cameras import stereo_rig
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.patterns import random_style
from gaitscope.sim.subject_walk import simulate_walk

RATE_HZ = 25.0
PEOPLE = (((0.3, 0.0), 0.0), ((4.0, 0.8), np.pi), ((0.9, -0.7), 0.0))
SIDE_BY_SIDE = (((0.3, 0.0), 0.0), ((0.3, 0.6), 0.0), ((4.0, -0.3), np.pi))


def scene(seed: int, n_cameras: int, n_frames: int, span: tuple[int, int] | None = None,
          people=PEOPLE):
    """Rig, true motions and single-person detections of the three walkers."""
    rng = np.random.default_rng(seed)
    rig = stereo_rig(n_cameras=n_cameras, rng=rng)
    motions, kps = [], []
    for k, (start, heading) in enumerate(people):
        body = random_body(rng, subject_id=f"S{k}")
        trial = simulate_walk(body, "normal", random_style(rng, "normal"),
                              duration_s=(n_frames - 1) / RATE_HZ, rate_hz=RATE_HZ,
                              heading_rad=heading, start_xy=start,
                              start_phase=float(rng.uniform()), rng=rng)
        kp, _ = detect_keypoints(trial.motion, rig, rng=np.random.default_rng([seed, k]),
                                 height_m=body.subject.height_m)
        if span is not None and k == 2:
            xy = kp.xy.copy()
            xy[:, :span[0]] = xy[:, span[1]:] = np.nan
            kp = type(kp)(xy, kp.confidence, kp.names, kp.rate_hz, kp.camera_names)
        motions.append(trial.motion)
        kps.append(kp)
    return rig, motions, kps


def mpjpe_m(kp, motion, rig) -> float:
    m = triangulate(kp, rig).motion
    names = [n for n in m.names if n in motion.names]
    return float(np.nanmean(np.linalg.norm(m.select(names).positions
                                           - motion.select(names).positions, axis=-1)))


def score(assoc: PersonAssociator, sources, kps, min_points: int):
    """Confusion ``(true, found + 1)`` over all detections (last column: unassigned),
    and the number of assignable detections per true person."""
    n_true = len(kps)
    table = np.zeros((n_true, assoc.n_persons_ + 1), dtype=int)
    for rows, labels in zip(sources, assoc.labels_, strict=True):
        for src, lab in zip(rows, labels, strict=True):
            np.add.at(table, (src, lab), 1)
    assignable = np.zeros(n_true, dtype=int)
    for s, kp in enumerate(kps):
        good = kp.confidence >= 0.2                                    # (C, F, P)
        shared = np.einsum("cfp,dfp->cdf", good.astype(int), good.astype(int))
        np.einsum("ccf->cf", shared)[:] = 0
        ok = (shared >= min_points).any(axis=1)
        assignable[s] = (ok & np.isfinite(kp.xy[..., 0]).any(axis=-1)).sum()
    return table, assignable


def main() -> int:
    n_frames = 100
    for n_cameras in (3, 4):
        for variant, span, people in (("all in view", None, PEOPLE),
                                      ("P2 frames 20-69", (20, 70), PEOPLE),
                                      ("P0, P1 side by side 0.6 m", None, SIDE_BY_SIDE)):
            for seed in range(3):
                rig, motions, kps = scene(seed, n_cameras, n_frames, span, people)
                dets, sources = merge_detections(kps, rng=np.random.default_rng(seed + 1000))
                assoc = PersonAssociator()
                t0 = time.perf_counter()
                assoc.fit(dets, rig, rate_hz=RATE_HZ)
                ms = (time.perf_counter() - t0) / n_frames * 1e3
                table, assignable = score(assoc, sources, kps, assoc.min_points)
                best = table[:, :-1].argmax(axis=1) if assoc.n_persons_ else np.zeros(3, int)
                right = table[np.arange(len(kps)), best].sum() if assoc.n_persons_ else 0
                t0 = time.perf_counter()
                for kp in kps:
                    triangulate(kp, rig)
                tri_ms = (time.perf_counter() - t0) / n_frames * 1e3
                ratios = []
                for s, kp in enumerate(kps):
                    ours = mpjpe_m(assoc.persons_[best[s]], motions[s], rig)
                    peer = mpjpe_m(kp, motions[s], rig)
                    ratios.append(f"{ours * 1e3:.0f}/{peer * 1e3:.0f} mm ({ours / peer:.3f})")
                assigned = table[:, :-1].sum()
                print(f"{n_cameras} cams, {variant}, seed {seed}: persons {assoc.n_persons_}/"
                      f"{len(kps)}; identity {right / max(assigned, 1) * 100:.2f} % of "
                      f"{assigned} assigned; assigned {assigned / table.sum() * 100:.1f} % of "
                      f"{table.sum()} detections ({assignable.sum() / table.sum() * 100:.1f} % "
                      f"cross-camera matchable); MPJPE ours/truth-associated: "
                      f"{', '.join(ratios)}; {ms:.1f} ms/frame ({ms / tri_ms:.0f}× the "
                      f"triangulation of the {len(kps)} persons)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
