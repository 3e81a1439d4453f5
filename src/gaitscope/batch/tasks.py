"""What a worker does with one :class:`~gaitscope.batch.jobs.TrialJob`.

:func:`run_job` checks ``out/<trial_id>/batch.json``: when its hash equals the job's
(:func:`~gaitscope.batch.jobs.job_hash`) the trial is skipped.  Otherwise it claims the
trial (:mod:`gaitscope.batch.claims`): a trial another batch is computing is left to
it (``"busy"``), and one published meanwhile is skipped.  Then the set-up
runs (:func:`run_pipeline`: the set-up's own read, compute and write, as on the command
line) into a result folder built aside, ``batch.json`` (hash, status, summary row,
time) is added, and the folder is published onto ``out/<trial_id>/``
(:class:`~gaitscope.results.ResultFolder`: an older result is replaced whole).  A
failing trial leaves no folder behind and an older result untouched.

The claim is removed once the folder is published or the trial failed.

A run killed mid-trial can leave a staging or replaced folder behind
(``.<trial_id>.tmp-…``, ``.<trial_id>.old-…``); :func:`remove_stale` removes them,
except those of a trial another batch holds a fresh claim on.
:func:`~gaitscope.batch.runner.run_batch` calls it once before and once after the
batch — never :func:`run_job` itself, which could otherwise delete the folder of
another attempt of the same trial still running (Dask may run a task twice when it
wrongly thinks a worker lost).

A worker returns a small :class:`TrialOutcome` (the summary row), never arrays.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaitscope.batch.claims import claim_path, claim_state, claim_trial, describe
from gaitscope.batch.jobs import TrialJob, job_hash
from gaitscope.errors import GaitscopeError, InvalidInput
from gaitscope.naming import is_safe_id
from gaitscope.pipelines import SETUPS
from gaitscope.pipelines.twin import cohort_walk
from gaitscope.results import ResultFolder
from gaitscope.results.files import read_batch_record, write_batch_record
from gaitscope.results.folder import REPLACED, STAGING

__all__ = ["TrialOutcome", "run_job", "run_pipeline", "remove_stale", "one_line"]


@dataclass(frozen=True)
class TrialOutcome:
    """What became of one trial.

    Attributes
    ----------
    trial_id, source
        The job's id and the file (or folder) it read.
    status
        ``"done"``, ``"skipped"`` (outputs up to date), ``"busy"`` (being computed by
        another batch: left to it) or ``"failed"``.
    row
        The cohort-table row (:mod:`gaitscope.results.cohort`); empty when failed or
        busy.
    error
        One line (``"InvalidInput: file.c3d: …"``) when failed; who computes the trial
        when busy (``"process 4242 on lab-pc since 14:03:07 UTC"``).
    elapsed_s
        Time of the run (0 when skipped).
    """

    trial_id: str
    source: str
    status: str
    row: dict[str, Any] = field(default_factory=dict)
    error: str = ""
    elapsed_s: float = 0.0


def one_line(exc: BaseException) -> str:
    """``"Type: message"`` on one line."""
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def run_pipeline(job: TrialJob, folder: ResultFolder) -> dict[str, Any]:
    """Run ``job``'s set-up and write its results into ``folder``.

    Returns
    -------
    dict
        The set-up's cohort columns and ``flags`` (list of str).
    """
    setup = SETUPS.get(job.pipeline)
    if setup is None or setup.row is None:
        raise InvalidInput(f"unknown set-up {job.pipeline!r}", source="batch",
                           field="pipeline")
    options = setup.check_options(job.options, "batch")
    if job.twin is not None:
        data = cohort_walk(job.twin)
    else:
        data = setup.read(setup.check_inputs(job.inputs, job.source), options)
    result = setup.compute(data, options)
    setup.write(result, folder, options)
    row, flags = setup.row(result)
    return {**row, "flags": flags}


def remove_stale(out_dir: str | os.PathLike[str], trial_ids: Iterable[str]) -> list[Path]:
    """Remove the staging and replaced folders of ``trial_ids`` that an interrupted run
    left in ``out_dir`` (``.<trial_id>.tmp-*``, ``.<trial_id>.old-*``).

    Call it only while no attempt of these trials runs in this batch (module notes);
    another batch's attempts are protected by their claims.

    Parameters
    ----------
    out_dir
        The batch's output folder.
    trial_ids
        The trials whose leftovers to remove (others' are kept).

    Returns
    -------
    list of Path
        The folders removed.
    """
    out = Path(out_dir)
    ids = set(trial_ids)
    if not out.is_dir():
        return []
    removed = []
    for p in sorted(out.iterdir()):               # listed before the claims are read
        for mark in (STAGING, REPLACED):
            head, sep, _ = p.name.rpartition(mark)
            if sep and head.startswith(".") and head[1:] in ids and p.is_dir() \
                    and claim_state(claim_path(out, head[1:]))[0] != "fresh":
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
                break
    return removed


def run_job(job: TrialJob, out_dir: str | os.PathLike[str], *, force: bool = False,
            batch: str = "") -> TrialOutcome:
    """Run one trial (module notes): skipped when up to date, left to another batch
    computing it, else claimed, run and published.

    Parameters
    ----------
    job
        The trial.
    out_dir
        The batch's output folder; the results go to ``out_dir/<trial_id>/``.
    force
        Run even when the outputs are up to date.
    batch
        The batch's token, kept in the trial's claim.

    Returns
    -------
    TrialOutcome
        ``"done"``, ``"skipped"``, ``"busy"``, or ``"failed"`` for a
        :class:`~gaitscope.errors.GaitscopeError` (bad input: retrying cannot help).
        Any other exception is raised, so that the caller (Dask, or the serial loop)
        can retry it.
    """
    out = Path(out_dir)
    if not is_safe_id(job.trial_id):
        return TrialOutcome(job.trial_id, job.source, "failed", error=one_line(InvalidInput(
            f"trial id {job.trial_id!r} cannot name a folder", source=job.source,
            field="trial_id")))
    final = out / job.trial_id
    try:
        digest = job_hash(job)
    except GaitscopeError as exc:
        return TrialOutcome(job.trial_id, job.source, "failed", error=one_line(exc))

    def up_to_date() -> dict[str, Any] | None:
        record = read_batch_record(final)
        if not force and record is not None and record.get("hash") == digest \
                and record.get("status") == "done":
            return record
        return None

    if (record := up_to_date()) is not None:
        return TrialOutcome(job.trial_id, job.source, "skipped", record.get("row", {}))
    try:
        claim, holder = claim_trial(out, job.trial_id, batch=batch)
    except GaitscopeError as exc:
        return TrialOutcome(job.trial_id, job.source, "failed", error=one_line(exc))
    if claim is None:
        return TrialOutcome(job.trial_id, job.source, "busy", error=describe(holder))
    try:
        if not force and (record := up_to_date()) is not None:   # published meanwhile
            return TrialOutcome(job.trial_id, job.source, "skipped", record.get("row", {}))
        return _compute(job, final, digest)
    finally:
        claim.release()


def _compute(job: TrialJob, final: Path, digest: str) -> TrialOutcome:
    """Run ``job`` and publish its folder onto ``final`` (module notes)."""
    base = {"subject": job.subject, "condition": job.condition, "pipeline": job.pipeline}

    def published_by_another_attempt(path: Path) -> bool:
        again = read_batch_record(path)
        return again is not None and again.get("hash") == digest

    kind = SETUPS[job.pipeline].kind_for(job.options) if job.pipeline in SETUPS else None
    t0 = time.perf_counter()
    try:
        with ResultFolder(final, kind or "analysis", inputs=job.inputs, options=job.options,
                          keep=published_by_another_attempt) as folder:
            columns = run_pipeline(job, folder)
            flags = columns.pop("flags")
            row = {"trial_id": job.trial_id, **base, **columns, "flags": ";".join(flags)}
            elapsed = time.perf_counter() - t0
            write_batch_record(folder.path, {
                "trial_id": job.trial_id, "status": "done", "hash": digest,
                "pipeline": job.pipeline, "inputs": dict(job.inputs),
                "options": dict(job.options),
                "twin": None if job.twin is None else dict(job.twin),
                "elapsed_s": elapsed, "row": row})
    except GaitscopeError as exc:
        return TrialOutcome(job.trial_id, job.source, "failed", error=one_line(exc),
                            elapsed_s=time.perf_counter() - t0)
    return TrialOutcome(job.trial_id, job.source, "done", row, elapsed_s=elapsed)
