"""Batch throughput: trials/s on a LocalCluster of 1 and 2 worker processes vs serial,
and the batch machinery's overhead per trial.

The trials are digital-twin subjects (one normal walk each, 30 Hz, the seed-001 diagonal)
generated on the workers (:func:`gaitscope.batch.twin_jobs`) and run through the
``analyze`` pipeline (angles, events, cycles, parameters, GPS, all files written).

Measured in the same run:

- **plain** — the pipeline itself in this process: generate, ``analyze_trial``,
  ``write_analysis`` into a folder, per trial (the peer);
- **batch serial** — ``run_batch(serial=True)``: plus input hash, temporary folder and
  rename, ``batch.json``, cohort table;  overhead per trial = (batch serial − plain) / N;
- **batch skip** — the same batch again: every trial up to date (hash check only);
- **LocalCluster, 1 and 2 workers** — ``run_batch(client=…)``, cluster already started
  (its start is printed apart), and the ratio to batch serial.

Each is the best of ``--repeats`` runs.  On a loaded machine times between runs vary by
tens of percent, so the overhead is also measured within one run: wall time × workers
minus the time spent inside the pipeline tasks (``TrialOutcome.elapsed_s``), per trial.

Run: ``.venv/bin/python bench/batch_throughput.py [--n 60]``
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def _pipeline_s(result) -> float:
    """Seconds spent inside the pipeline (generate, analyse, write) over all trials."""
    return sum(o.elapsed_s for o in result.outcomes)


def plain(jobs, out: Path) -> float:
    """Seconds to generate, analyse and write every trial without the batch runner."""
    from gaitscope.pipelines.analyze import analyze_trial, write_analysis
    from gaitscope.pipelines.twin import cohort_walk

    t0 = time.perf_counter()
    for job in jobs:
        data = cohort_walk(dict(job.twin))
        write_analysis(analyze_trial(data["trial"], data["static"]), out / job.trial_id)
    return time.perf_counter() - t0


def main() -> None:
    """Measure and print the table (module notes); every figure is measured in this run."""
    from gaitscope.batch import run_batch, twin_jobs
    from gaitscope.cluster import client

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=60, help="trials (twin subjects)")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    args = parser.parse_args()
    jobs = twin_jobs(args.n, seed=0)
    n, reps = len(jobs), range(args.repeats)
    print(f"{n} twin trials (analyze pipeline), {os.cpu_count()} CPU cores, "
          f"best of {args.repeats} runs")

    def timed(fn) -> float:
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        plain(jobs[:3], root / "warm")                         # imports, caches
        t_plain, t_serial, t_skip, own = [], [], [], {}
        for k in reps:                                         # interleaved: same load
            t_plain.append(timed(lambda k=k: plain(jobs, root / f"plain{k}")))
            t0 = time.perf_counter()
            result = run_batch(jobs, root / f"serial{k}", serial=True)
            t_serial.append(time.perf_counter() - t0)
            own["serial"] = min(own.get("serial", np.inf), t_serial[-1] - _pipeline_s(result))
            t_skip.append(timed(lambda k=k: run_batch(jobs, root / f"serial{k}",
                                                      serial=True)))
        t_plain, t_serial, t_skip = min(t_plain), min(t_serial), min(t_skip)
        rows = [("plain pipeline (in-process)", t_plain, None),
                ("batch serial (in-process)", t_serial, None),
                ("batch serial, all up to date (skip)", t_skip, None)]
        for workers in (1, 2):
            t0 = time.perf_counter()
            with client(n_workers=workers, threads_per_worker=1, processes=True) as c:
                start = time.perf_counter() - t0
                run_batch(jobs[:2 * workers], root / f"warm{workers}", client=c)  # imports
                times = []
                for k in reps:
                    t0 = time.perf_counter()
                    result = run_batch(jobs, root / f"dask{workers}_{k}", client=c)
                    times.append(time.perf_counter() - t0)
                    own[workers] = min(own.get(workers, np.inf),
                                       workers * times[-1] - _pipeline_s(result))
                    if len(result.done) != n:           # a timing of failures means nothing
                        raise SystemExit(f"batch failed: {result.failed}")
            rows.append((f"LocalCluster, {workers} worker process(es)", min(times), start))
    print(f"{'':42s} {'time s':>8s} {'trials/s':>9s} {'vs serial':>9s}")
    for name, t, start in rows:
        extra = "" if start is None else f"   (cluster start {start:.2f} s)"
        print(f"{name:42s} {t:8.2f} {n / t:9.1f} {t_serial / t:9.2f}{extra}")
    w1, w2 = rows[3][1], rows[4][1]
    print(f"2 workers / 1 worker speed-up: {w1 / w2:.2f}")
    print(f"plain pipeline per trial: {1e3 * t_plain / n:.1f} ms; batch overhead per trial "
          f"(serial − plain): {1e3 * (t_serial - t_plain) / n:.1f} ms; "
          f"skip per trial: {1e3 * t_skip / n:.1f} ms")
    print(f"Dask overhead per trial (1 worker − serial): {1e3 * (w1 - t_serial) / n:.1f} ms")
    print("same-run overhead per trial (workers × wall − time inside the pipeline tasks): "
          f"serial {1e3 * own['serial'] / n:.1f} ms, 1 worker {1e3 * own[1] / n:.1f} ms, "
          f"2 workers {1e3 * own[2] / n:.1f} ms")


if __name__ == "__main__":
    main()
