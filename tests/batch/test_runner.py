"""run_batch: cluster = serial, failures reported and skipped, resume, reruns, atomicity."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gaitscope import io
from gaitscope.batch import discover_trials, job_hash, run_batch, twin_jobs
from gaitscope.errors import InvalidInput
from gaitscope.pipelines.analyze import analyze_trial
from gaitscope.results.cohort import read_cohort_csv
from tests.batch.conftest import CORRUPT

GOOD = ["S01_drop_foot_01", "S01_normal_01", "S02_drop_foot_01", "S02_normal_01",
        "S03_drop_foot_01", "S03_normal_01"]


def _leftovers(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if ".tmp-" in p.name or ".old-" in p.name)


def _published(out: Path) -> set[str]:
    """Trials whose result folder is published (a staging folder's record is not)."""
    return {p.parent.name for p in out.glob("*/batch.json")
            if not p.parent.name.startswith(".")}


def test_cluster_gives_the_serial_result_and_reports_the_corrupt_trial(
        cohort_dir, tmp_path, cluster_client):
    jobs = discover_trials(cohort_dir, "analyze")
    serial = run_batch(jobs, tmp_path / "serial", serial=True)
    seen = []
    dist = run_batch(jobs, tmp_path / "dist", client=cluster_client,
                     progress=lambda k, n, o: seen.append((k, n)))
    assert [o.trial_id for o in dist.done] == GOOD == [o.trial_id for o in serial.done]
    assert seen == [(k, 7) for k in range(1, 8)]
    # the corrupt trial: reported with its file name, no output, the others finished
    for result, out in ((serial, tmp_path / "serial"), (dist, tmp_path / "dist")):
        (bad,) = result.failed
        assert bad.source.endswith(CORRUPT) and CORRUPT in bad.error
        assert "\n" not in bad.error and bad.error.startswith("InvalidInput")
        assert not (out / "S03_broken_01").exists() and _leftovers(out) == []
        failures = (out / "failures.csv").read_text().splitlines()
        assert len(failures) == 2 and CORRUPT in failures[1]
    # identical tables and per-trial results, byte for byte
    assert (tmp_path / "serial" / "cohort.csv").read_bytes() == \
        (tmp_path / "dist" / "cohort.csv").read_bytes()
    for tid in GOOD:
        for name in ("parameters.json", "events.csv", "angles.csv"):
            assert (tmp_path / "serial" / tid / name).read_bytes() == \
                (tmp_path / "dist" / tid / name).read_bytes()
    # the table holds the analysis' own numbers (exactly)
    direct = analyze_trial(io.read(cohort_dir / "S02_normal_01.c3d"))
    row = {r["trial_id"]: r for r in read_cohort_csv(tmp_path / "dist" / "cohort.csv")}
    assert row["S02_normal_01"]["speed_m_s"] == direct.parameters.speed_m_s
    assert row["S02_normal_01"]["gps_deg_L"] == direct.gps["L"][0]
    assert (row["S02_normal_01"]["subject"], row["S02_normal_01"]["condition"]) == \
        ("S02", "normal")


def test_interrupted_run_resumes_with_only_the_missing_trials(cohort_dir, tmp_path,
                                                             cluster_client):
    (cohort_dir / CORRUPT).unlink()
    jobs = discover_trials(cohort_dir, "analyze")
    out = tmp_path / "out"
    first = run_batch(jobs[:3], out, client=cluster_client)        # interrupted after 3
    assert len(first.done) == 3
    stale = out / ".S03_normal_01.tmp-dead"                       # killed mid-trial
    stale.mkdir()
    (stale / "angles.csv").write_text("partial")
    resumed = run_batch(jobs, out, client=cluster_client)
    assert [o.trial_id for o in resumed.skipped] == GOOD[:3]
    assert [o.trial_id for o in resumed.done] == GOOD[3:]
    assert _leftovers(out) == []
    # a deleted output is rerun, nothing else
    import shutil

    shutil.rmtree(out / "S02_normal_01")
    again = run_batch(jobs, out, client=cluster_client)
    assert [o.trial_id for o in again.done] == ["S02_normal_01"]
    assert len(again.skipped) == 5
    assert len(read_cohort_csv(out / "cohort.csv")) == 6


def test_changed_options_or_input_rerun(cohort_dir, tmp_path):
    (cohort_dir / CORRUPT).unlink()
    out = tmp_path / "out"
    jobs = discover_trials(cohort_dir, "analyze")
    run_batch(jobs, out, serial=True)
    assert len(run_batch(jobs, out, serial=True).skipped) == 6
    filtered = discover_trials(cohort_dir, "analyze", cutoff_hz=6.0)
    assert job_hash(filtered[0]) != job_hash(jobs[0])
    assert len(run_batch(filtered, out, serial=True).done) == 6
    record = json.loads((out / GOOD[0] / "batch.json").read_text())
    assert record["options"]["cutoff_hz"] == 6.0 and record["status"] == "done"
    # one input file changed: only that trial reruns; --force reruns all
    f = cohort_dir / "S01_normal_01.c3d"
    f.write_bytes(f.read_bytes() + b"\0")
    rerun = run_batch(filtered, out, serial=True)
    assert [o.trial_id for o in rerun.done] == ["S01_normal_01"]
    assert len(run_batch(filtered, out, serial=True, force=True).done) == 6


def test_a_failing_trial_leaves_no_partial_output(cohort_dir, tmp_path, monkeypatch):
    from gaitscope.batch import tasks

    (cohort_dir / CORRUPT).unlink()
    jobs = discover_trials(cohort_dir, "analyze")[:2]
    out = tmp_path / "out"
    run_batch(jobs, out, serial=True)
    before = (out / GOOD[0] / "parameters.json").read_bytes()
    calls = []

    def half_written(job, folder):
        calls.append(job.trial_id)
        (folder.path / "angles.csv").write_text("half")
        if job.trial_id == GOOD[0]:
            raise InvalidInput("bad data", source=job.inputs["trial"])
        raise RuntimeError("worker hiccup")

    monkeypatch.setattr(tasks, "run_pipeline", half_written)
    result = run_batch(jobs, out, serial=True, force=True, retries=2)
    assert [o.status for o in result.outcomes] == ["failed", "failed"]
    assert calls == [GOOD[0]] + [GOOD[1]] * 3          # bad input: no retry; others: 2 more
    assert "RuntimeError: worker hiccup" in result.failed[1].error
    assert (out / GOOD[0] / "parameters.json").read_bytes() == before   # old result kept
    assert _leftovers(out) == []


def test_twin_jobs_generate_the_cohort_on_the_workers(tmp_path, cluster_client):
    jobs = twin_jobs(3, seed=4, patterns=("normal", "in_toeing"))
    assert [j.trial_id for j in jobs][:2] == ["S01_normal_01", "S01_in_toeing_01"]
    assert all(not j.inputs for j in jobs)
    dist = run_batch(jobs, tmp_path / "dist", client=cluster_client)
    run_batch(jobs, tmp_path / "serial", serial=True)
    assert len(dist.done) == 6 and not dist.failed
    assert (tmp_path / "dist" / "cohort.csv").read_bytes() == \
        (tmp_path / "serial" / "cohort.csv").read_bytes()
    # the worker's trial is the twin's trial: the table holds its analysis exactly
    from gaitscope.pipelines.twin import cohort_walk

    rows = {r["trial_id"]: r for r in read_cohort_csv(tmp_path / "dist" / "cohort.csv")}
    for job in (jobs[0], jobs[-1]):
        data = cohort_walk(dict(job.twin))
        walk, static = data["trial"], data["static"]
        direct = analyze_trial(walk, static)
        assert rows[job.trial_id]["speed_m_s"] == direct.parameters.speed_m_s
        assert rows[job.trial_id]["gps_deg_L"] == direct.gps["L"][0]
        assert rows[job.trial_id]["condition"] == job.twin["pattern"]
        # turned to walk along +x, with its static trial: Plug-in Gait's pelvis rotation
        # then follows the twin's own (the cohort walks its room diagonally)
        d = walk.angles["pelvis_rotation_l"] - direct.trial.angles["pelvis_rotation_l"]
        assert abs(np.nanmean(d)) < 2.0                      # degrees
    assert all(0.5 < r["speed_m_s"] < 2.0 for r in rows.values())   # adult speeds, m/s
    normal = [r for r in rows.values() if r["condition"] == "normal"]
    assert all(r["gps_deg_L"] < 6.0 for r in normal)     # measured 1.8–4.0° (normal twins)
    assert len(run_batch(jobs, tmp_path / "dist", serial=True).skipped) == 6
    assert job_hash(twin_jobs(3, seed=5)[0]) != job_hash(twin_jobs(3, seed=4)[0])


def test_bad_batches_are_refused(tmp_path):
    jobs = twin_jobs(1)
    with pytest.raises(InvalidInput, match="unique"):
        run_batch(jobs * 2, tmp_path, serial=True)
    with pytest.raises(InvalidInput, match="retries"):
        run_batch(jobs, tmp_path, serial=True, retries=-1)
    with pytest.raises(InvalidInput, match="n_subjects"):
        twin_jobs(0)


def test_a_killed_batch_resumes(tmp_path):
    """SIGKILL a serial batch mid-way; the rerun skips every finished trial by hash,
    runs the rest, and leaves no partial folder."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "out"
    code = ("import sys; from gaitscope.batch import run_batch, twin_jobs; "
            "run_batch(twin_jobs(20), sys.argv[1], serial=True)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(out)])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if out.is_dir() and len(_published(out)) >= 3:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    finished = _published(out)
    assert 3 <= len(finished) < 20
    resumed = run_batch(twin_jobs(20), out, serial=True)
    assert {o.trial_id for o in resumed.skipped} == finished
    assert len(resumed.done) == 20 - len(finished) and not resumed.failed
    assert _leftovers(out) == []


def test_hash_ignores_paths_and_times_but_not_content(cohort_dir, tmp_path):
    """Moving or touching a cohort keeps its hashes; a changed static trial does not."""
    import os
    import shutil

    (cohort_dir / CORRUPT).unlink()
    shutil.copy(cohort_dir / "S01_normal_01.c3d", cohort_dir / "S01_static_01.c3d")
    before = {j.trial_id: job_hash(j) for j in discover_trials(cohort_dir, "analyze")}
    moved = Path(shutil.move(cohort_dir, tmp_path / "elsewhere"))
    for f in moved.iterdir():
        os.utime(f, (1e9, 1e9))
    after = {j.trial_id: job_hash(j) for j in discover_trials(moved, "analyze")}
    assert after == before and len(set(after.values())) == 6
    static = moved / "S01_static_01.c3d"
    static.write_bytes(static.read_bytes()[:-1] + b"\1")
    changed = {j.trial_id: job_hash(j) for j in discover_trials(moved, "analyze")}
    assert [t for t in changed if changed[t] != before[t]] == ["S01_drop_foot_01",
                                                              "S01_normal_01"]


def test_a_running_attempt_keeps_its_folder_and_a_failed_rename_keeps_the_old_result(
        tmp_path):
    from gaitscope.batch.tasks import remove_stale, run_job
    from gaitscope.results import publish_dir

    (job,) = twin_jobs(1)
    out = tmp_path / "out"
    out.mkdir()
    other = out / f".{job.trial_id}.tmp-other"       # another attempt, still running
    other.mkdir()
    assert run_job(job, out).status == "done"
    assert other.is_dir()                            # run_job never removes it
    before = (out / job.trial_id / "parameters.json").read_bytes()
    with pytest.raises(OSError):                     # the new folder vanished: rename fails
        publish_dir(out / "gone", out / job.trial_id, keep=lambda p: False)
    assert (out / job.trial_id / "parameters.json").read_bytes() == before
    unrelated = out / ".S99_normal_01.tmp-x"
    unrelated.mkdir()
    assert remove_stale(out, [job.trial_id]) == [other]
    assert _leftovers(out) == [unrelated.name]


def test_unreadable_cohort_csv_and_scheduler_name_the_field(tmp_path):
    from gaitscope.cluster import dask_client

    bad = tmp_path / "cohort.csv"
    bad.write_text("trial_id,speed_m_s\na,fast\n", encoding="utf-8")
    with pytest.raises(InvalidInput) as e:
        read_cohort_csv(bad)
    assert e.value.field == "speed_m_s" and str(bad) in str(e.value)
    pytest.importorskip("distributed")
    with pytest.raises(InvalidInput) as e:
        dask_client("nonsense://nowhere:1")
    assert e.value.field == "scheduler"
