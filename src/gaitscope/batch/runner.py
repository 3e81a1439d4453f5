"""Run a batch of trial jobs: in-process, on a LocalCluster, or on any Dask scheduler.

:func:`run_batch` submits one Dask task per trial (:func:`~gaitscope.batch.tasks.
run_job`), collects outcomes as they complete, and writes into the output folder:

- ``<trial_id>/`` per trial (a result folder published whole, with ``batch.json``);
- ``cohort.csv`` and ``cohort.parquet``: one row per trial done or skipped;
- ``failures.csv``: ``trial_id, source, error`` of every failed trial (header only
  when none failed).

Folders a killed earlier run left (``.<trial_id>.tmp-*``, ``.old-*``) are removed before
and after the batch (:func:`~gaitscope.batch.tasks.remove_stale`).  Several batches
may share one output folder: each trial is claimed by the batch that computes it
(:mod:`gaitscope.batch.claims`), and the others leave it to that batch (reported as
busy, neither done nor failed; each batch's cohort table holds the trials it did or
found up to date — a rerun once the others are done gives the whole table).

One bad trial never stops the batch.  Bad input (a
:class:`~gaitscope.errors.GaitscopeError`) fails its trial at once; any other error
(and a worker lost mid-trial) is retried ``retries`` times — by Dask
(``client.submit(..., retries=n)``), or by the serial loop.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaitscope.batch.jobs import TrialJob
from gaitscope.batch.tasks import TrialOutcome, one_line, remove_stale, run_job
from gaitscope.cluster import client as make_client
from gaitscope.errors import InvalidInput
from gaitscope.naming import is_safe_id
from gaitscope.results.cohort import write_cohort_table, write_failures

__all__ = ["BatchResult", "run_batch"]

ProgressCallback = Callable[[int, int, TrialOutcome], None]


@dataclass
class BatchResult:
    """Outcome of :func:`run_batch`.

    Attributes
    ----------
    outcomes
        One :class:`~gaitscope.batch.tasks.TrialOutcome` per job, in job order.
    files
        Cohort table and failure list written.
    elapsed_s
        Wall time of the batch (cluster start included when it started one).
    """

    outcomes: list[TrialOutcome] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    elapsed_s: float = 0.0

    def _with(self, status: str) -> list[TrialOutcome]:
        return [o for o in self.outcomes if o.status == status]

    @property
    def done(self) -> list[TrialOutcome]:
        """Trials run in this batch."""
        return self._with("done")

    @property
    def skipped(self) -> list[TrialOutcome]:
        """Trials whose outputs were up to date."""
        return self._with("skipped")

    @property
    def busy(self) -> list[TrialOutcome]:
        """Trials another batch was computing, left to it (who, in ``error``)."""
        return self._with("busy")

    @property
    def failed(self) -> list[TrialOutcome]:
        """Trials that failed (``source`` and one-line ``error``)."""
        return self._with("failed")

    @property
    def rows(self) -> list[dict]:
        """Cohort-table rows of the trials done or skipped."""
        return [o.row for o in self.outcomes if o.status in ("done", "skipped")]


def _serial(jobs: Sequence[TrialJob], out: Path, retries: int, force: bool, tag: str,
            report: Callable[[TrialOutcome], None]) -> None:
    for job in jobs:
        for attempt in range(retries + 1):
            try:
                outcome = run_job(job, out, force=force, batch=tag)
                break
            except Exception as exc:  # noqa: BLE001 - one bad trial never stops the batch
                outcome = TrialOutcome(job.trial_id, job.source, "failed",
                                       error=one_line(exc))
                if attempt == retries:
                    break
        report(outcome)


def _distributed(client: Any, jobs: Sequence[TrialJob], out: Path, retries: int, force: bool,
                 tag: str, report: Callable[[TrialOutcome], None]) -> None:
    from distributed import as_completed

    futures = {client.submit(run_job, job, str(out), force=force, batch=tag, retries=retries,
                             key=f"gaitscope-batch-{tag}-{job.trial_id}"): job for job in jobs}
    for fut in as_completed(list(futures)):
        job = futures[fut]
        try:
            outcome = fut.result()
        except Exception as exc:  # noqa: BLE001 - a task error, a lost worker, cancelled
            outcome = TrialOutcome(job.trial_id, job.source, "failed", error=one_line(exc))
        fut.release()
        report(outcome)


def run_batch(jobs: Sequence[TrialJob], out_dir: str | os.PathLike[str], *,
              client: Any = None, scheduler: str | None = None, n_workers: int | None = None,
              retries: int = 1, serial: bool = False, force: bool = False,
              progress: ProgressCallback | None = None, table: bool = True) -> BatchResult:
    """Run every job, skipping those whose outputs are up to date and leaving those
    another batch is computing to it (module notes).

    Parameters
    ----------
    jobs
        From :func:`~gaitscope.batch.jobs.discover_trials` or
        :func:`~gaitscope.batch.jobs.twin_jobs`; ``trial_id`` safe
        (:func:`gaitscope.naming.is_safe_id`) and unique, also ignoring case.
    out_dir
        Output folder (on a file system the workers share, for a real cluster).
    client
        A ``distributed.Client`` to use (kept open); else one is made for the batch and
        closed after it: to ``scheduler`` if given, else a LocalCluster of
        ``n_workers`` processes (default one per core).
    retries
        Extra attempts of a trial that failed with an unexpected error.
    serial
        Run in this process, one trial after another (no Dask).
    force
        Run every trial, even when up to date.
    progress
        Called as ``progress(n_finished, n_total, outcome)`` after each trial.
    table
        Write ``cohort.csv`` / ``cohort.parquet`` (and ``failures.csv``).

    Returns
    -------
    BatchResult

    Raises
    ------
    InvalidInput
        A trial id that cannot name a folder, two the same (naming their sources), or
        ``retries`` below 0.
    """
    ids = [j.trial_id for j in jobs]
    unsafe = [j.source for j in jobs if not is_safe_id(j.trial_id)]
    if unsafe:
        raise InvalidInput(f"trial ids cannot name folders (of {', '.join(unsafe[:5])})",
                           source=unsafe[0], field="trial_id")
    by_folded: dict[str, list[str]] = {}
    for j in jobs:
        by_folded.setdefault(j.trial_id.casefold(), []).append(j.source)
    same = [s for sources in by_folded.values() if len(sources) > 1 for s in sources]
    if same:
        raise InvalidInput(f"trial ids are not unique (also ignoring case): "
                           f"{', '.join(same[:6])}", source=same[0], field="trial_id")
    if retries < 0:
        raise InvalidInput(f"expected retries >= 0, got {retries}", source="batch",
                           field="retries")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    remove_stale(out, ids)                        # left by a killed earlier run
    by_id: dict[str, TrialOutcome] = {}

    def report(outcome: TrialOutcome) -> None:
        by_id[outcome.trial_id] = outcome
        if progress is not None:
            progress(len(by_id), len(jobs), outcome)

    tag = os.urandom(4).hex()                     # fresh Dask keys: a rerun is a new task
    if serial:
        _serial(jobs, out, retries, force, tag, report)
    elif client is not None:
        _distributed(client, jobs, out, retries, force, tag, report)
    else:
        with make_client(scheduler, n_workers=n_workers) as c:
            _distributed(c, jobs, out, retries, force, tag, report)
    remove_stale(out, ids)                        # left by a worker lost mid-trial
    result = BatchResult([by_id[i] for i in ids])
    if table:
        failed = [{"trial_id": o.trial_id, "source": o.source, "error": o.error}
                  for o in result.failed]
        result.files = [*write_cohort_table(result.rows, out), write_failures(failed, out)]
    result.elapsed_s = time.perf_counter() - t0
    return result
