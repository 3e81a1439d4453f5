"""Cohorts at scale: run a pipeline over many trials on Dask (LocalCluster or any scheduler).

- :func:`discover_trials` / :func:`twin_jobs` — the :class:`TrialJob` list of a folder
  (C3D/TRC trials, stereo track sets, RGB-D sequences, walkway recordings) or of a
  synthetic cohort generated on the workers;
- :func:`run_batch` — one Dask task per trial, retries, a failure list, outputs per
  trial written atomically and skipped when up to date (:func:`job_hash`);
- :func:`cohort_table` / :func:`write_cohort_table` — one row per trial, CSV + Parquet;
- :func:`client` / :func:`dask_client` — the cluster helper, shared with the
  classification protocols (:func:`gaitscope.classify.protocols.evaluate`).

Nothing here imports Dask or pyarrow (the ``[dist]`` extra) until it is used.
"""

from __future__ import annotations

from gaitscope._lazy import lazy_exports

_EXPORTS = {
    "TrialJob": "gaitscope.batch.jobs",
    "PIPELINES": "gaitscope.batch.jobs",
    "PIPELINE_OPTIONS": "gaitscope.batch.jobs",
    "discover_trials": "gaitscope.batch.jobs",
    "twin_jobs": "gaitscope.batch.jobs",
    "job_hash": "gaitscope.batch.jobs",
    "TrialOutcome": "gaitscope.batch.tasks",
    "run_job": "gaitscope.batch.tasks",
    "BatchResult": "gaitscope.batch.runner",
    "run_batch": "gaitscope.batch.runner",
    "cohort_table": "gaitscope.batch.table",
    "write_cohort_table": "gaitscope.batch.table",
    "read_cohort_csv": "gaitscope.batch.table",
    "client": "gaitscope.batch.cluster",
    "dask_client": "gaitscope.batch.cluster",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
