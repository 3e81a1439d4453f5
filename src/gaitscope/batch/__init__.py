"""Cohorts at scale: run a set-up over many trials on Dask (LocalCluster or any scheduler).

- :func:`discover_trials` / :func:`twin_jobs` — the :class:`TrialJob` list of a folder
  (C3D/TRC trials, camera-rig track sets, RGB-D sequences, walkway recordings) or of a
  synthetic cohort generated on the workers;
- :func:`run_batch` — one Dask task per trial, retries, a failure list, result folders
  per trial published whole and skipped when up to date (:func:`job_hash`).

The cohort table and failure list are :mod:`gaitscope.results.cohort`'s; the Dask client
helper, shared with the classification protocols, is :mod:`gaitscope.cluster`.  Nothing
here imports Dask or pyarrow (the ``[dist]`` extra) until it is used.
"""

from gaitscope.batch.jobs import TrialJob, discover_trials, job_hash, twin_jobs
from gaitscope.batch.runner import BatchResult, run_batch
from gaitscope.batch.tasks import TrialOutcome, run_job

__all__ = ["BatchResult", "TrialJob", "TrialOutcome", "discover_trials", "job_hash",
           "run_batch", "run_job", "twin_jobs"]
