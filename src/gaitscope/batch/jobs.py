"""Batch jobs: what one trial of a cohort is, how trials are found on disk, and their hash.

A :class:`TrialJob` names one trial (``trial_id``, subject, condition), the set-up to
run (:data:`gaitscope.pipelines.SETUPS`), its input files by role and the set-up's
options.  :func:`discover_trials` finds the jobs of a folder for a set-up, by the
set-up's own discovery (:meth:`gaitscope.pipelines.setup.Setup.find_trials`):

- ``analyze`` — every ``.c3d`` / ``.trc`` file below the folder (a ``.trc`` beside a
  ``.c3d`` of the same stem is the same trial and is left out).  Files whose name holds
  ``static`` are static calibration trials, not walks: each walk gets the static trial
  of its subject (first by name) as its ``static`` input.
- ``mocap`` — every folder holding ``calibration.toml`` and ``markers.npz`` (or
  ``tracks.npz``), with ``drop.npz`` when there (``gaitscope simulate --scene stereo``),
  or ``keypoints/<camera>/`` OpenPose folders (``--scene markerless``).
- ``rgbd`` — every folder holding ``rgb/``, ``depth/``, ``camera.toml`` and
  ``keypoints/`` (OpenPose JSON), with ``map.npz`` or ``map_frames/`` (+ ``poses.txt``)
  when there (``--scene rgbd``).
- ``walkway`` — every folder holding ``pressure.asf``, ``camera.toml``,
  ``frame_corners.json`` and ``keypoints/`` (``--scene walkway``).

Trial ids are the trials' paths below the folder, made safe and unique
(:func:`gaitscope.naming.trial_ids`: ``P7/barefoot/walk 3.trc`` → ``P7__barefoot__walk-3``;
a short hash of the path where two would be the same).  Subject and condition come from
the name (:func:`gaitscope.naming.subject_of`,
``S01_normal_01``) of the file (``analyze``) or the trial folder, else from the
folders below the input folder (``SUBJECT/CONDITION/...``).

:func:`twin_jobs` makes jobs that generate a digital-twin subject's trial on the worker
itself (no input files), for scale tests.  :func:`job_hash` is the content hash that
decides whether a trial's outputs are up to date.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaitscope.errors import InvalidInput
from gaitscope.naming import subject_id, subject_of, trial_ids, trial_name
from gaitscope.pipelines import BATCH_SETUPS, SETUPS
from gaitscope.pipelines.twin import PATTERNS
from gaitscope.results.layout import COHORT_CSV, COHORT_PARQUET, FAILURES_CSV

__all__ = ["TrialJob", "discover_trials", "twin_jobs", "job_hash", "batch_options"]

_SOURCE = "batch"
_OWN_FILES = (COHORT_CSV, COHORT_PARQUET, FAILURES_CSV)
"""What a batch writes beside its trials' folders: no trial id takes these names."""


@dataclass(frozen=True)
class TrialJob:
    """One trial of a batch.

    Attributes
    ----------
    trial_id
        Unique within the batch (also ignoring case) and safe as a folder name
        (:func:`gaitscope.naming.is_safe_id`; the results go to ``out/<trial_id>/``).
    pipeline
        The set-up to run (one of :data:`gaitscope.pipelines.BATCH_SETUPS`).
    subject, condition
        From the file or folder names (module notes); ``""`` when unknown.
    inputs
        Role → path, or a list of paths (module notes).
    options
        The set-up's options, every one filled in.
    twin
        For digital-twin jobs, the cohort coordinates the worker generates the trial
        from (``seed``, ``subject``, ``pattern``, ``repeat``, ``patterns``, ``repeats``:
        :func:`gaitscope.pipelines.twin.cohort_walk`); ``None`` for trials on disk.
    """

    trial_id: str
    pipeline: str
    subject: str = ""
    condition: str = ""
    inputs: Mapping[str, str | list[str]] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)
    twin: Mapping[str, Any] | None = None

    @property
    def source(self) -> str:
        """The file (or folder) a failure is reported against."""
        if self.twin is not None:
            return f"twin:{self.trial_id}"
        for role in ("trial", "tracks", "pressure", "color", "keypoints"):
            if role in self.inputs:
                v = self.inputs[role]
                return str(v[0] if isinstance(v, list) else v)
        return str(next(iter(self.inputs.values()), self.trial_id))


def batch_options(pipeline: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """Every option of ``pipeline``'s set-up a batch takes, checked, at its default where
    not given (plain JSON values, for the job's hash)."""
    if pipeline not in BATCH_SETUPS:
        raise InvalidInput(f"unknown set-up {pipeline!r} for a batch; known: "
                           f"{', '.join(BATCH_SETUPS)}", source=_SOURCE, field="pipeline")
    setup = SETUPS[pipeline]
    refused = sorted(k for k in options if k in setup.defaults and not setup.option(k).batch)
    if refused:
        raise InvalidInput(f"a batch does not take {', '.join(refused)}", source=_SOURCE,
                           field=refused[0])
    full = setup.check_options(options, _SOURCE)
    return {k: list(v) if isinstance(v, tuple) else v for k, v in full.items()
            if setup.option(k).batch}


def _plain(value: Any) -> str | list[str]:
    return [str(v) for v in value] if isinstance(value, list) else str(value)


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
        The set-up's options.

    Raises
    ------
    InvalidInput
        The folder does not exist, holds no trial, or an option is unknown.
    """
    opts = batch_options(pipeline, options)
    root = Path(input_dir)
    if not root.is_dir():
        raise InvalidInput("not a folder", source=root, field="input_dir")
    found = SETUPS[pipeline].find_trials(root, [Path(e) for e in exclude])
    if not found:
        raise InvalidInput(f"no {pipeline} trials found (see gaitscope batch {pipeline} "
                           "--help for the layout)", source=root, field="input_dir")
    rels = [path.relative_to(root) for path, _ in found]
    ids = trial_ids([r if r.parts else Path(root.absolute().name or "trial") for r in rels],
                    drop_suffix=all(path.is_file() for path, _ in found),
                    reserved=_OWN_FILES)
    jobs = [TrialJob(trial_id, pipeline, *subject_of(path, root),
                     {k: _plain(v) for k, v in inputs.items()}, opts)
            for trial_id, (path, inputs) in zip(ids, found, strict=True)]
    return sorted(jobs, key=lambda j: j.trial_id)


MAX_TWIN_TRIALS = 100_000
"""A twin cohort of more trials is refused before any job is made (a million jobs take
gigabytes before the first runs; 100 000 is a hundred times seed 001's cohort)."""
MAX_TWIN_REPEATS = 100
"""Repeats per pattern (a worker draws every earlier repeat of its subject)."""


def twin_jobs(n_subjects: int, *, seed: int = 0, patterns: Sequence[str] = ("normal",),
              repeats: int = 1, **options: Any) -> list[TrialJob]:
    """``analyze`` jobs whose trials the digital twin generates on the worker.

    Subject ``s`` is the twin cohort of one subject with these ``patterns`` and
    ``repeats``, seeded ``[seed, s]`` (:func:`gaitscope.pipelines.twin.cohort_walk`): the
    same job always gives the same trial, whichever worker runs it.  A worker generating
    repeat ``k`` of pattern ``p`` also draws (and discards) the subject's trials before
    it, so keep ``len(patterns) * repeats`` small; subjects scale freely.

    Parameters
    ----------
    n_subjects
        Subjects (e.g. 200 for a scale test).
    seed, patterns, repeats
        Cohort design (default: one normal walk per subject).
    **options
        ``analyze`` options.
    """
    unknown = [p for p in patterns if p not in PATTERNS]
    if n_subjects < 1 or repeats < 1 or unknown or not patterns:
        raise InvalidInput(f"need n_subjects >= 1, repeats >= 1 and patterns from {PATTERNS}",
                           source=_SOURCE, field="twin")
    if n_subjects * len(patterns) * repeats > MAX_TWIN_TRIALS or repeats > MAX_TWIN_REPEATS:
        raise InvalidInput(f"{n_subjects} subjects × {len(patterns)} patterns × {repeats} "
                           f"repeats is more than a twin cohort needs (at most "
                           f"{MAX_TWIN_TRIALS} trials, {MAX_TWIN_REPEATS} repeats; raise "
                           "gaitscope.batch.jobs.MAX_TWIN_TRIALS for more)", source=_SOURCE,
                           field="twin")
    opts = batch_options("analyze", options)
    width = max(2, len(str(n_subjects)))
    jobs = []
    for s in range(n_subjects):
        subject = subject_id(s, width=width)
        for p in patterns:
            for r in range(repeats):
                twin = {"seed": int(seed), "subject": s, "pattern": p, "repeat": r,
                        "patterns": list(patterns), "repeats": int(repeats)}
                jobs.append(TrialJob(trial_name(subject, p, r), "analyze", subject, p, {},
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
        value = job.inputs[role]
        for k, path in enumerate(value if isinstance(value, list) else [value]):
            _feed_path(h, role if not isinstance(value, list) else f"{role}[{k}]", Path(path))
    return h.hexdigest()
