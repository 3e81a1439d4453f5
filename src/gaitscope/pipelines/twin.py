"""Data sets from the digital twin: scenes and cohorts on disk, the batch's generated
trials, and seed 001's GT and EST recognition sets.

The stages never import :mod:`gaitscope.sim`; what builds data from the twin lives here
(and in the demo), so that the twin stays a tool of tests, benchmarks and demos:

- :func:`simulate` — one lab's scene written as the lab's own files
  (``gaitscope simulate --scene NAME``), and :func:`write_cohort` — seed 001's
  recognition cohort as named C3D files (``--scene cohort``);
- :func:`write_photos` — real-like checkerboard photos of a rig of portrait HD cameras
  (:func:`gaitscope.sim.photos.photo_lab`) as a calibration folder (``--scene photos``);
- :func:`cohort_walk` — one subject's walk and static trial of the twin cohort, generated
  where a batch runs it (``gaitscope batch analyze --twin N``);
- :func:`twin_datasets` — the GT and EST feature sets of the cohort (seed 001 §III.A);
  EST joints come from :func:`twin_est_motion`: the markerless multi-camera path (the
  twin's joints seen by a 2D detector model in four cameras, triangulated, low-passed).
"""

from __future__ import annotations

import inspect
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitscope import io
from gaitscope.camera.triangulate import triangulate
from gaitscope.data import CameraRig, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.filters import butterworth
from gaitscope.gait.events import ZeniEvents
from gaitscope.naming import subject_id, trial_name
from gaitscope.sim.cameras import diagonal_rig
from gaitscope.sim.cohort import cohort
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.patterns import PATTERNS
from gaitscope.sim.photos import photo_lab, write_photo_lab
from gaitscope.sim.scenes import SCENES, make_scene, write_scene
from gaitscope.sim.subject_walk import static_trial

if TYPE_CHECKING:                                 # the [ml] extra, imported on use
    from gaitscope.classify.dataset import GaitDataset

__all__ = ["PATTERNS", "SCENE_OPTIONS", "simulate", "write_cohort", "write_photos", "cohort_walk",
           "EST_PIPELINE", "twin_est_motion", "twin_datasets"]

SCENE_OPTIONS: dict[str, dict[str, Any]] = {
    "stereo": {"calibration_views": 12, "extrinsic_views": 10},
    "rgbd": {"survey_frames": 72},
}
"""What ``gaitscope simulate`` renders beyond a scene's defaults: the board views a
calibration needs, the empty room's frames a map needs."""


def simulate(scene: str, out: str | os.PathLike[str], *, seed: int = 0,
             pattern: str = "normal", dense_truth: bool = True, **options: Any
             ) -> tuple[Any, list[Path]]:
    """Render the lab ``scene`` (:data:`gaitscope.sim.scenes.SCENES`) and write its files
    into ``out``, with :data:`SCENE_OPTIONS` unless ``options`` say otherwise
    (``dense_truth``: also the per-pixel truth of RGB-D frames, ~1 MB a frame).

    Returns
    -------
    scene, files
        The :class:`~gaitscope.sim.Scene` (its truth) and the files written.
    """
    if scene not in SCENES:
        raise InvalidInput(f"unknown scene {scene!r}; known: {', '.join(SCENES)}, cohort",
                           source="simulate", field="scene")
    if "activity" in options and "activity" not in inspect.signature(SCENES[scene]).parameters:
        others = [n for n, f in SCENES.items() if "activity" in inspect.signature(f).parameters]
        raise InvalidInput(f"the {scene} scene shows a walk only; other activities in: "
                           f"{', '.join(others)}", source="simulate", field="activity")
    rendered = make_scene(scene, seed=seed, pattern=pattern,
                          **{**SCENE_OPTIONS.get(scene, {}), **options})
    return rendered, _written_aside(Path(out), lambda d: write_scene(rendered, d,
                                                                      dense_truth=dense_truth))


def _written_aside(out: Path, write: Callable[[Path], list[Path]]) -> list[Path]:
    """``write(folder)`` into a folder beside ``out``, then each file moved into ``out``:
    a failure (a full disk) leaves nothing of this scene in ``out``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        try:
            files = write(staging)
        except OSError as exc:
            raise InvalidInput(f"cannot write the scene ({exc.strerror or exc})",
                               source=out) from None
        out.mkdir(parents=True, exist_ok=True)
        moved = []
        for f in files:
            target = out / f.relative_to(staging)
            target.parent.mkdir(parents=True, exist_ok=True)
            if target.is_dir() and f.is_dir():
                shutil.rmtree(target)
            os.replace(f, target)
            moved.append(target)
        return moved
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def write_cohort(out: str | os.PathLike[str], n_subjects: int = 16, repeats: int = 8, *,
                 seed: int = 0, patterns: Sequence[str] = PATTERNS,
                 on_trial: Callable[[], None] | None = None) -> list[Path]:
    """Seed 001's cohort as C3D files (markers, true angles, events) named
    ``S01_normal_01.c3d`` … (:mod:`gaitscope.naming`), and each subject's static trial
    as ``static/S01_static_01.c3d`` (a lab records one per session: the Plug-in-Gait
    model measures the feet's offsets on it; in a folder of its own, so that a folder
    of walks stays one); returns the walks' files, then the statics'."""
    def write(folder: Path) -> list[Path]:
        files: list[Path] = []
        statics: list[Path] = []
        for item in cohort(n_subjects, patterns, repeats, seed=seed):
            sid = subject_id(item.subject)
            name = trial_name(sid, item.pattern, item.repeat)
            io.write(folder / f"{name}.c3d", item.trial)
            files.append(folder / f"{name}.c3d")
            static = folder / "static" / f"{trial_name(sid, 'static', 0)}.c3d"
            if item.body is not None and static not in statics:
                static.parent.mkdir(exist_ok=True)
                io.write(static, static_trial(item.body, rate_hz=item.trial.motion.rate_hz))
                statics.append(static)
            if on_trial is not None:
                on_trial()
        return files + statics

    return _written_aside(Path(out), write)


def write_photos(out: str | os.PathLike[str], *, seed: int = 0, **options: Any) -> list[Path]:
    """Real-like calibration photos (:func:`~gaitscope.sim.photos.photo_lab` with
    ``options``) written into ``out`` (:func:`~gaitscope.sim.photos.write_photo_lab`):
    ``calibration/`` for ``gaitscope calibrate`` (a 4 × 7 board of 60 mm squares), the
    true rig and each photo's truth beside it; returns the files."""
    lab = photo_lab(seed=seed, **options)
    return _written_aside(Path(out), lambda d: write_photo_lab(lab, d))


def cohort_walk(twin: Mapping[str, Any]) -> dict[str, Trial]:
    """One twin-cohort trial and the subject's static trial, for a batch.

    ``twin``: ``seed``, ``subject`` (index), ``pattern``, ``repeat``, and the design
    ``patterns`` and ``repeats``; subject ``s`` is the cohort of one subject seeded
    ``[seed, s]``, so any worker generates the same trial.  The cohort walks seed 001's
    room diagonally; the lab is turned about the vertical so the walk runs along +x, as
    in a gait lab (Plug-in Gait measures pelvis rotation and foot progression from the
    lab axis nearest the walk, so a diagonal walk would put its heading into both).

    Returns
    -------
    dict
        ``{"trial": walk, "static": static}``, as the analysis set-up reads them.
    """
    for item in cohort(1, twin["patterns"], twin["repeats"], seed=[twin["seed"],
                                                                 twin["subject"]]):
        if item.pattern == twin["pattern"] and item.repeat == twin["repeat"]:
            m = item.trial.motion
            pelvis = m.positions[:, m.index("mid_hip"), :2]
            ok = np.isfinite(pelvis).all(axis=1)
            d = pelvis[ok][-1] - pelvis[ok][0]
            c, s = np.cos(np.arctan2(d[1], d[0])), np.sin(np.arctan2(d[1], d[0]))
            R = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])   # about z, by −heading
            return {"trial": item.trial.replace(motion=m.transform(R, np.zeros(3))),
                    "static": static_trial(item.body, rate_hz=m.rate_hz)}
    raise InvalidInput("the twin cohort has no such trial", source="batch twin",
                       field="pattern")


EST_PIPELINE = ("markerless multi-camera: sim.detector body25 (default noise) × 4 cameras "
                "(stereo_rig, 90° arc, 5 m) → triangulate (≤ 3 px) → Butterworth 6 Hz")
"""One line naming the pipeline that produces EST features (written into results)."""


def twin_est_motion(trial: Trial, *, rng: np.random.Generator, rig: CameraRig | None = None,
                    model: str = "body25", max_reprojection_px: float = 3.0,
                    cutoff_hz: float = 6.0) -> Motion:
    """EST joints of a twin trial: detector model → triangulation → filter.

    Parameters
    ----------
    trial
        A twin trial whose ``motion`` holds the true canonical joints, lab frame.
    rng
        Source of the detector's randomness.
    rig
        Cameras (default :func:`~gaitscope.sim.cameras.diagonal_rig`).
    model
        Keypoint model of the detector (``"body25"`` has heels and big toes).
    max_reprojection_px
        Outlier-view rejection of :func:`~gaitscope.camera.triangulate.triangulate`.
    cutoff_hz
        Zero-lag Butterworth cut-off; gaps (NaN) are kept, not bridged.

    Returns
    -------
    Motion
        Estimated joints ``(frames, points, 3)``, metres, lab frame (+z up), NaN where
        a point was seen by fewer than two cameras.
    """
    if not isinstance(trial, Trial):
        raise InvalidInput(f"expected a Trial, got {type(trial).__name__}",
                           source="twin_est_motion", field="trial")
    rig = diagonal_rig() if rig is None else rig
    keypoints, _ = detect_keypoints(trial.motion, rig, model=model, rng=rng)
    tri = triangulate(keypoints, rig, max_reprojection_px=max_reprojection_px)
    return butterworth(tri.motion, cutoff_hz=cutoff_hz)


def twin_datasets(n_subjects: int = 16, patterns: Sequence[str] | None = None,
                  repeats: int = 8, *, seed: int = 0, est: bool = True,
                  on_item: Callable[[], None] | None = None
                  ) -> tuple[GaitDataset, GaitDataset | None]:
    """GT and EST data sets of the twin's recognition cohort (seed 001 §III.A).

    Parameters
    ----------
    n_subjects, patterns, repeats
        Cohort design (default 16 × the six patterns × 8).
    seed
        Seed of the cohort; the detector of trial ``k`` draws from
        ``default_rng([seed, k])``.
    est
        Also build the EST set (:func:`twin_est_motion`, events detected on it by
        :class:`~gaitscope.gait.events.ZeniEvents`).
    on_item
        Called after each trial.

    Returns
    -------
    gt, est
        GT: true joints and true events; ``est`` is None when not asked for.
    """
    from gaitscope.classify.dataset import build_dataset  # the [ml] extra: on use

    rig = diagonal_rig()
    gt_items, est_items = [], []
    for k, item in enumerate(cohort(n_subjects, patterns or PATTERNS, repeats, seed=seed)):
        t, sub = item.trial, subject_id(item.subject)
        name = trial_name(sub, item.pattern, item.repeat)
        gt_items.append((t.motion, t.events, item.pattern, sub, name))
        if est:
            m = twin_est_motion(t, rng=np.random.default_rng([seed, k]), rig=rig)
            est_items.append((m, ZeniEvents().detect(m).events_, item.pattern, sub, name))
        if on_item is not None:
            on_item()
    gt = build_dataset(gt_items, source="GT (twin truth: true joints, true events)")
    e = build_dataset(est_items, source=f"EST ({EST_PIPELINE}; Zeni events)") if est else None
    return gt, e
