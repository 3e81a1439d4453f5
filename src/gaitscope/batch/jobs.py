"""Batch jobs: what one trial of a cohort is, how trials are found on disk, and their hash.

A :class:`TrialJob` names one trial (``trial_id``, subject, condition), the pipeline to
run, its input files by role and the pipeline's options.  :func:`discover_trials`
finds the jobs of a folder for a pipeline:

- ``analyze`` — every ``.c3d`` / ``.trc`` file below the folder (a ``.trc`` beside a
  ``.c3d`` of the same stem is the same trial and is left out).  Files whose name holds
  ``static`` are static calibration trials, not walks: each walk gets the static trial
  of its subject (first by name) as its ``static`` input.
- ``mocap`` — every folder holding ``calibration.toml`` and ``markers.npz`` (or
  ``tracks.npz``), with ``drop.npz`` when there (``gaitscope simulate --scene stereo``).
- ``rgbd`` — every folder holding ``rgb/``, ``depth/``, ``camera.toml`` and
  ``keypoints/`` (OpenPose JSON), with ``map.npz`` or ``map_frames/`` (+ ``poses.txt``)
  when there (``--scene rgbd``).
- ``walkway`` — every folder holding ``pressure.asf``, ``camera.toml``,
  ``frame_corners.json`` and ``keypoints/`` (``--scene walkway`` writes no 2D joints:
  add the camera's OpenPose folder as ``keypoints/``).

Subject and condition come from the name (:func:`gaitscope.classify.dataset.
parse_trial_name`, ``S01_normal_01``) of the file (``analyze``) or the trial folder,
else from the folders below the input folder (``SUBJECT/CONDITION/...``).

:func:`twin_jobs` makes jobs that generate a digital-twin subject's trial on the worker
itself (no input files), for scale tests.  :func:`job_hash` is the content hash that
decides whether a trial's outputs are up to date.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaitscope.errors import InvalidInput

__all__ = ["TrialJob", "PIPELINES", "PIPELINE_OPTIONS", "discover_trials", "twin_jobs",
           "job_hash"]

PIPELINE_OPTIONS: dict[str, dict[str, Any]] = {
    "analyze": {"cutoff_hz": None, "flat_foot": False, "marker_diameter_m": None,
                "detect_events": True},
    "mocap": {"cutoff_hz": 6.0, "level": True, "max_reprojection_px": 3.0},
    "rgbd": {"rate_hz": 30.0, "depth_scale": 1000.0, "mask": True},
    "walkway": {"rate_hz": 30.0, "side": "R"},
}
"""Options each pipeline takes in a batch, with their defaults (JSON values)."""

PIPELINES = tuple(PIPELINE_OPTIONS)
"""Pipelines :func:`discover_trials` knows."""

_SOURCE = "batch"
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class TrialJob:
    """One trial of a batch.

    Attributes
    ----------
    trial_id
        Unique within the batch, safe as a folder name (the results go to
        ``out/<trial_id>/``).
    pipeline
        One of :data:`PIPELINES`.
    subject, condition
        From the file or folder names (module notes); ``""`` when unknown.
    inputs
        Role → path (``{"trial": …, "static": …}`` for ``analyze``; see module notes).
    options
        The pipeline's options, every key of :data:`PIPELINE_OPTIONS` filled in.
    twin
        For digital-twin jobs, the cohort coordinates the worker generates the trial
        from (``seed``, ``subject``, ``pattern``, ``repeat``, ``patterns``, ``repeats``);
        ``None`` for trials on disk.
    """

    trial_id: str
    pipeline: str
    subject: str = ""
    condition: str = ""
    inputs: Mapping[str, str] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)
    twin: Mapping[str, Any] | None = None

    @property
    def source(self) -> str:
        """The file (or folder) a failure is reported against."""
        if self.twin is not None:
            return f"twin:{self.trial_id}"
        for role in ("trial", "tracks", "pressure", "color"):
            if role in self.inputs:
                return str(self.inputs[role])
        return next(iter(self.inputs.values()), self.trial_id)


def _options(pipeline: str, options: Mapping[str, Any]) -> dict[str, Any]:
    if pipeline not in PIPELINE_OPTIONS:
        raise InvalidInput(f"unknown pipeline {pipeline!r}; known: {', '.join(PIPELINES)}",
                           source=_SOURCE, field="pipeline")
    defaults = PIPELINE_OPTIONS[pipeline]
    unknown = sorted(set(options) - set(defaults))
    if unknown:
        raise InvalidInput(f"unknown option(s) {', '.join(unknown)} for {pipeline}; known: "
                           f"{', '.join(defaults)}", source=_SOURCE, field="options")
    out = {**defaults, **options}
    try:
        json.dumps(out, sort_keys=True)
    except TypeError as e:
        raise InvalidInput(f"options must be JSON values ({e})", source=_SOURCE,
                           field="options") from None
    return out


def _names(path: Path, root: Path) -> tuple[str, str]:
    """(subject, condition) of a trial file or folder below ``root``."""
    from gaitscope.classify.dataset import parse_trial_name

    try:
        subject, condition, _ = parse_trial_name(path)
        return subject, condition
    except InvalidInput:
        pass
    rel = path.relative_to(root)
    folders = rel.parts[:-1] if path.is_file() else rel.parts
    if not folders:
        return (path.stem if path.is_file() else path.name), ""
    return folders[0], folders[1] if len(folders) > 1 else ""


def _trial_id(path: Path, root: Path) -> str:
    rel = path.relative_to(root)
    parts = [*rel.parts[:-1], Path(rel.parts[-1]).stem] if path.is_file() else list(rel.parts)
    if not parts:
        parts = [root.name or "trial"]
    return "__".join(_UNSAFE.sub("-", p) for p in parts)


def _excluded(path: Path, exclude: Sequence[Path]) -> bool:
    return any(path == e or e in path.parents for e in exclude)


def _trial_files(root: Path, exclude: Sequence[Path]) -> tuple[list[Path], list[Path]]:
    """(walking trials, static trials) below ``root``."""
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower()
                   in (".c3d", ".trc") and not _excluded(p.resolve(), exclude))
    c3d_stems = {(p.parent, p.stem) for p in files if p.suffix.lower() == ".c3d"}
    files = [p for p in files if p.suffix.lower() == ".c3d" or (p.parent, p.stem)
             not in c3d_stems]
    static = [p for p in files if "static" in p.stem.lower()]
    return [p for p in files if p not in static], static


def _folders(root: Path, exclude: Sequence[Path], required: Sequence[str]) -> list[Path]:
    candidates = [root, *sorted(p for p in root.rglob("*") if p.is_dir())]
    return [d for d in candidates if not _excluded(d.resolve(), exclude)
            and all((d / r).exists() for r in required)]


def discover_trials(input_dir: str | os.PathLike[str], pipeline: str = "analyze", *,
                    exclude: Sequence[str | os.PathLike[str]] = (),
                    **options: Any) -> list[TrialJob]:
    """The trials of a folder for ``pipeline`` (module notes), sorted by ``trial_id``.

    Parameters
    ----------
    input_dir
        Folder to search (recursively).
    pipeline
        ``"analyze"``, ``"mocap"``, ``"rgbd"`` or ``"walkway"``.
    exclude
        Folders to leave out (e.g. the batch's output folder, when it lies inside).
    **options
        The pipeline's options (:data:`PIPELINE_OPTIONS`).

    Raises
    ------
    InvalidInput
        The folder does not exist, holds no trial, or an option is unknown.
    """
    opts = _options(pipeline, options)
    root = Path(input_dir)
    if not root.is_dir():
        raise InvalidInput("not a folder", source=root, field="input_dir")
    skip = [Path(e).resolve() for e in exclude]
    jobs: list[TrialJob] = []
    if pipeline == "analyze":
        walks, statics = _trial_files(root, skip)
        static_of: dict[str, str] = {}
        for s in statics:
            static_of.setdefault(_names(s, root)[0], str(s))
        for f in walks:
            subject, condition = _names(f, root)
            inputs = {"trial": str(f)}
            if subject in static_of:
                inputs["static"] = static_of[subject]
            jobs.append(TrialJob(_trial_id(f, root), pipeline, subject, condition, inputs,
                                 opts))
    else:
        layouts = {"mocap": ("calibration.toml",), "rgbd": ("rgb", "depth", "camera.toml",
                                                           "keypoints"),
                   "walkway": ("pressure.asf", "camera.toml", "frame_corners.json",
                               "keypoints")}
        for d in _folders(root, skip, layouts[pipeline]):
            inputs = {name.split(".")[0]: str(d / name) for name in layouts[pipeline]}
            if pipeline == "mocap":
                tracks = next((d / n for n in ("markers.npz", "tracks.npz")
                               if (d / n).is_file()), None)
                if tracks is None:
                    continue
                inputs = {"calibration": str(d / "calibration.toml"), "tracks": str(tracks)}
                if (d / "drop.npz").is_file():
                    inputs["drop"] = str(d / "drop.npz")
            elif pipeline == "rgbd":
                inputs["color"] = inputs.pop("rgb")
                if (d / "map.npz").is_file():
                    inputs["map"] = str(d / "map.npz")
                elif (d / "map_frames" / "poses.txt").is_file():
                    inputs["map_frames"] = str(d / "map_frames")
            subject, condition = _names(d, root)
            jobs.append(TrialJob(_trial_id(d, root), pipeline, subject, condition, inputs,
                                 opts))
    if not jobs:
        raise InvalidInput(f"no {pipeline} trials found (see gaitscope.batch.jobs for the "
                           "layouts)", source=root, field="input_dir")
    ids = [j.trial_id for j in jobs]
    if len(set(ids)) != len(ids):                     # pragma: no cover - ids are paths
        raise InvalidInput("two trials map to one id", source=root, field="trial_id")
    return sorted(jobs, key=lambda j: j.trial_id)


def twin_jobs(n_subjects: int, *, seed: int = 0, patterns: Sequence[str] = ("normal",),
              repeats: int = 1, **options: Any) -> list[TrialJob]:
    """``analyze`` jobs whose trials the digital twin generates on the worker.

    Subject ``s`` is :func:`gaitscope.sim.cohort.cohort` with one subject, these
    ``patterns`` and ``repeats``, seeded ``[seed, s]``: the same job always gives the
    same trial, whichever worker runs it.  A worker generating repeat ``k`` of pattern
    ``p`` also draws (and discards) the subject's trials before it, so keep
    ``len(patterns) * repeats`` small; subjects scale freely.

    Parameters
    ----------
    n_subjects
        Subjects (e.g. 200 for a scale test).
    seed, patterns, repeats
        Cohort design (default: one normal walk per subject).
    **options
        ``analyze`` options.
    """
    from gaitscope.sim.patterns import PATTERNS

    unknown = [p for p in patterns if p not in PATTERNS]
    if n_subjects < 1 or repeats < 1 or unknown or not patterns:
        raise InvalidInput(f"need n_subjects >= 1, repeats >= 1 and patterns from {PATTERNS}",
                           source=_SOURCE, field="twin")
    opts = _options("analyze", options)
    width = max(2, len(str(n_subjects)))
    jobs = []
    for s in range(n_subjects):
        subject = f"S{s + 1:0{width}d}"
        for p in patterns:
            for r in range(repeats):
                twin = {"seed": int(seed), "subject": s, "pattern": p, "repeat": r,
                        "patterns": list(patterns), "repeats": int(repeats)}
                jobs.append(TrialJob(f"{subject}_{p}_{r + 1:02d}", "analyze", subject, p, {},
                                     opts, twin))
    return jobs


def _feed_path(h: Any, role: str, path: Path) -> None:
    """Feed ``path``'s bytes to ``h``: a file as ``role, size, bytes`` (the size keeps file
    boundaries unambiguous), a folder file by file under ``role/relative/name``."""
    if path.is_dir():
        for f in sorted(q for q in path.rglob("*") if q.is_file()):
            _feed_path(h, f"{role}/{f.relative_to(path).as_posix()}", f)
        return
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            h.update(f"\0{role}\0{size}\0".encode())
            n = 0
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
                n += len(chunk)
    except OSError as e:
        raise InvalidInput(f"cannot read ({e.strerror or e})", source=path,
                           field=role) from None
    if n != size:
        raise InvalidInput(f"changed while it was read ({size} bytes, then {n})",
                           source=path, field=role)


def job_hash(job: TrialJob) -> str:
    """Content hash that decides whether a trial's outputs are up to date.

    Hashed: the input files' bytes (folders file by file, with their relative names),
    the input roles, pipeline, options, twin coordinates and the gaitscope version.
    Not hashed: paths, file times, ``trial_id``, subject and condition (they come from
    the paths) — moving or touching a cohort folder keeps its results valid.

    Parameters
    ----------
    job
        The trial.

    Returns
    -------
    str
        SHA-256, 64 hex digits.

    Raises
    ------
    InvalidInput
        When an input cannot be read (naming the file and its role).
    """
    from gaitscope import __version__

    h = hashlib.sha256()
    h.update(json.dumps({"version": __version__, "pipeline": job.pipeline,
                         "options": dict(job.options),
                         "twin": None if job.twin is None else dict(job.twin),
                         "roles": sorted(job.inputs)}, sort_keys=True).encode())
    for role in sorted(job.inputs):
        _feed_path(h, role, Path(job.inputs[role]))
    return h.hexdigest()
