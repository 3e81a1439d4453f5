"""What a worker does with one :class:`~gaitscope.batch.jobs.TrialJob`.

:func:`run_job` checks ``out/<trial_id>/batch.json``: when its hash equals the job's
(:func:`~gaitscope.batch.jobs.job_hash`) the trial is skipped.  Otherwise the pipeline
runs and writes into a fresh ``out/<trial_id>.tmp-XXXX/``, then ``batch.json`` (hash,
status, summary row, time) is written there and the folder renamed onto
``out/<trial_id>/`` (an older result is first renamed into ``out/<trial_id>.old-XXXX/``,
put back if the rename fails, and removed after).  A failing trial leaves no folder
behind and an older result untouched.

A run killed mid-trial can leave a ``.tmp-`` or ``.old-`` folder behind;
:func:`remove_stale` removes them.  :func:`~gaitscope.batch.runner.run_batch` calls it
once before and once after the batch — never :func:`run_job` itself, which could
otherwise delete the folder of another attempt of the same trial still running (Dask
may run a task twice when it wrongly thinks a worker lost).

Everything heavy is imported inside the functions (they run on Dask workers), and a
worker returns a small :class:`TrialOutcome` (the summary row), never arrays.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitscope.batch.jobs import TrialJob, job_hash
from gaitscope.errors import GaitscopeError, InvalidInput

__all__ = ["TrialOutcome", "run_job", "run_pipeline", "remove_stale", "analysis_row",
           "BATCH_FILE", "one_line"]

BATCH_FILE = "batch.json"
"""Name of the per-trial record (hash, status, row) inside ``out/<trial_id>/``."""
_TMP, _OLD = ".tmp-", ".old-"

_METRICS = ("stride_length_m", "step_length_m", "stride_time_s", "stance_pct",
            "double_support_pct", "step_width_m")


@dataclass(frozen=True)
class TrialOutcome:
    """What became of one trial.

    Attributes
    ----------
    trial_id, source
        The job's id and the file (or folder) it read.
    status
        ``"done"``, ``"skipped"`` (outputs up to date) or ``"failed"``.
    row
        The cohort-table row (:mod:`gaitscope.batch.table`); empty when failed.
    error
        One line (``"InvalidInput: file.c3d: …"``) when failed.
    elapsed_s
        Time of the pipeline run (0 when skipped).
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


def _finite(v: Any) -> float | None:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if np.isfinite(v) else None


def analysis_row(analysis: Any) -> tuple[dict[str, Any], list[str]]:
    """Table columns and quality flags of an :class:`~gaitscope.pipelines.analyze.Analysis`."""
    p = analysis.parameters.as_dict() if analysis.parameters is not None else {}
    row: dict[str, Any] = {"model": analysis.model,
                           "n_events": int(len(analysis.trial.events)),
                           "speed_m_s": _finite(p.get("speed_m_s")),
                           "cadence_steps_min": _finite(p.get("cadence_steps_min"))}
    flags = []
    for side in "LR":
        row[f"n_cycles_{side}"] = int(analysis.cycles[side][0].shape[0]) \
            if side in analysis.cycles else 0
        if row[f"n_cycles_{side}"] < 2:
            flags.append(f"few_cycles_{side}")
        for m in _METRICS:
            row[f"{m}_{side}"] = _finite(p.get(f"{m}_{side}_mean"))
        gps = analysis.gps.get(side)
        row[f"gps_deg_{side}"] = None if gps is None else _finite(gps[0])
        if gps is None:
            flags.append(f"no_gps_{side}")
    ec = analysis.event_check
    if ec and max(ec.get("heel_strike_median_abs_ms", 0.0),
                  ec.get("toe_off_median_abs_ms", 0.0)) > 30.0:
        flags.append("events_disagree_with_file")
    return row, flags


def _twin_trial(twin: dict[str, Any]):
    """The twin job's walk and the subject's static trial.

    The cohort walks seed 001's room diagonally; the lab is turned about the vertical
    so the walk runs along +x, as in a gait lab (Plug-in Gait measures pelvis rotation
    and foot progression from the lab axis nearest the walk, so a diagonal walk would
    put its heading into both)."""
    from scipy.spatial.transform import Rotation

    from gaitscope.sim.cohort import cohort
    from gaitscope.sim.subject_walk import static_trial

    for item in cohort(1, twin["patterns"], twin["repeats"],
                       seed=[twin["seed"], twin["subject"]]):   # type: ignore[arg-type]
        if item.pattern == twin["pattern"] and item.repeat == twin["repeat"]:
            m = item.trial.motion
            pelvis = m.positions[:, m.index("mid_hip"), :2]
            ok = np.isfinite(pelvis).all(axis=1)
            d = pelvis[ok][-1] - pelvis[ok][0]
            R = Rotation.from_euler("z", -np.arctan2(d[1], d[0])).as_matrix()
            trial = item.trial.replace(motion=m.transform(R, np.zeros(3)))
            return trial, static_trial(item.body, rate_hz=m.rate_hz)
    raise InvalidInput("the twin cohort has no such trial", source="batch.twin",
                       field="pattern")                     # pragma: no cover


def run_pipeline(job: TrialJob, out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """Run ``job``'s pipeline and write its results into ``out_dir``.

    Returns
    -------
    dict
        The pipeline's table columns (:func:`analysis_row` plus per-pipeline quality
        columns) and ``flags`` (list of str).
    """
    from gaitscope import io

    o, inp = dict(job.options), dict(job.inputs)
    if job.pipeline == "analyze":
        from gaitscope.pipelines.analyze import analyze_trial, write_analysis

        if job.twin is not None:
            trial, static = _twin_trial(dict(job.twin))
        else:
            trial = io.read_trial(inp["trial"])
            static = io.read_trial(inp["static"]) if "static" in inp else None
        result = analyze_trial(trial, static, flat_foot=o["flat_foot"],
                               marker_diameter_m=o["marker_diameter_m"],
                               cutoff_hz=o["cutoff_hz"], detect_events=o["detect_events"])
        write_analysis(result, out_dir)
        row, flags = analysis_row(result)
        return {**row, "flags": flags}
    if job.pipeline == "mocap":
        from gaitscope.pipelines.mocap import run_mocap, write_mocap

        rig = io.read_rig(inp["calibration"])
        drop = io.read(inp["drop"]) if "drop" in inp else None
        result = run_mocap(io.read(inp["tracks"]), rig, drop=drop, cutoff_hz=o["cutoff_hz"],
                           level=o["level"], max_reprojection_px=o["max_reprojection_px"],
                           source=inp["tracks"])
        write_mocap(result, out_dir, calibration=inp["calibration"])
        row, flags = analysis_row(result.analysis)
        q = result.quality
        cov = list(q["coverage_pct"].values())
        median_cov = _finite(np.median(cov)) if cov else None
        row.update(reprojection_px_median=_finite(q["reprojection_px_median"]),
                   coverage_min_pct=_finite(min(cov)) if cov else None,
                   coverage_median_pct=median_cov, gravity_m_s2=_finite(q["gravity_m_s2"]))
        if row["reprojection_px_median"] is not None and row["reprojection_px_median"] > 2.0:
            flags.append("reprojection_high")
        if median_cov is not None and median_cov < 50.0:      # points seen in < half the walk
            flags.append("low_coverage")
        return {**row, "flags": flags}
    if job.pipeline == "rgbd":
        from gaitscope.io.openpose import read_openpose
        from gaitscope.pipelines.rgbd import (
            build_map,
            read_frames,
            read_poses,
            rgbd_quality,
            run_rgbd,
            write_rgbd,
        )

        cam = io.read_rig(inp["camera"], field="camera")[0]
        colors, depths = read_frames(inp["color"], inp["depth"], depth_scale=o["depth_scale"])
        kf_map = None
        if "map" in inp:
            from gaitscope.rgbd import load_map

            kf_map = load_map(inp["map"])
        elif "map_frames" in inp:
            folder = Path(inp["map_frames"])
            c, d = read_frames(folder / "rgb", folder / "depth", depth_scale=o["depth_scale"])
            kf_map = build_map(c, d, cam, poses=read_poses(folder / "poses.txt", len(c))).map_
        kp = read_openpose(inp["keypoints"], rate_hz=o["rate_hz"])
        result = run_rgbd(colors, depths, kp, cam, keyframe_map=kf_map,
                          mask_margin=0.1 if o["mask"] else None)
        write_rgbd(result, out_dir)
        if result.analysis is not None:
            row, flags = analysis_row(result.analysis)
        else:
            row, flags = {"model": ""}, ["no_analysis"]
        # quality.json's own figure; timings stay in rgbd.json (not reproducible)
        row["camera_lost_pct"] = rgbd_quality(result)["lost_pct"]
        if row["camera_lost_pct"] > 20.0:
            flags.append("camera_lost")
        return {**row, "flags": flags}
    if job.pipeline == "walkway":
        from gaitscope.io.openpose import read_openpose
        from gaitscope.pipelines.walkway import read_corners, run_walkway, write_walkway

        cam = io.read_rig(inp["camera"], field="camera")[0]
        px = read_corners(inp["frame_corners"])
        kp = read_openpose(inp["keypoints"], rate_hz=o["rate_hz"])
        result = run_walkway(io.read(inp["pressure"]), kp, cam, px, side=o["side"])
        write_walkway(result, out_dir)
        row = {"model": "walkway", "t1_s": _finite(result.t1_s),
               "eq2_deviation": _finite(result.eq2_deviation),
               **{f"bone_{k}_mm": None if _finite(v) is None else 1e3 * float(v)
                  for k, v in result.paper_lengths_m.items()},
               **{f"bone_{k}_ls_mm": None if _finite(v) is None else 1e3 * float(v)
                  for k, v in (result.fit_lengths_m or {}).items()}}
        flags = ["eq2_off"] if result.eq2_deviation > 0.05 else []
        if result.notes:
            flags.append("notes")
        return {**row, "flags": flags}
    raise InvalidInput(f"unknown pipeline {job.pipeline!r}", source="batch",
                       field="pipeline")


def _read_record(folder: Path) -> dict[str, Any] | None:
    try:
        doc = json.loads((folder / BATCH_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def _publish(tmp: Path, final: Path, digest: str) -> None:
    """Rename ``tmp`` onto ``final``; an existing ``final`` is moved aside, then removed.

    If the rename fails the older result is put back, unless another attempt of the
    same job (same ``digest``) published its result in between: then that one stays.
    """
    old = None
    if final.exists():
        old = Path(tempfile.mkdtemp(prefix=f"{final.name}{_OLD}", dir=final.parent))
        try:
            os.replace(final, old / "previous")
        except FileNotFoundError:                 # another attempt moved it just now
            pass
    try:
        os.replace(tmp, final)
    except OSError:
        record = _read_record(final)
        if record is None or record.get("hash") != digest:
            if old is not None and (old / "previous").exists() and not final.exists():
                os.replace(old / "previous", final)
            raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def remove_stale(out_dir: str | os.PathLike[str], trial_ids: Iterable[str]) -> list[Path]:
    """Remove the ``<trial_id>.tmp-*`` and ``<trial_id>.old-*`` folders of ``trial_ids``
    that an interrupted run left in ``out_dir``.

    Call it only while no attempt of these trials runs (module notes).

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
    for p in sorted(out.iterdir()):
        for mark in (_TMP, _OLD):
            tid, sep, _ = p.name.rpartition(mark)
            if sep and tid in ids and p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
                break
    return removed


def run_job(job: TrialJob, out_dir: str | os.PathLike[str], *, force: bool = False
            ) -> TrialOutcome:
    """Run one trial (module notes): skipped when up to date, else run and published.

    Parameters
    ----------
    job
        The trial.
    out_dir
        The batch's output folder; the results go to ``out_dir/<trial_id>/``.
    force
        Run even when the outputs are up to date.

    Returns
    -------
    TrialOutcome
        ``"done"``, ``"skipped"``, or ``"failed"`` for a
        :class:`~gaitscope.errors.GaitscopeError` (bad input: retrying cannot help).
        Any other exception is raised, so that the caller (Dask, or the serial loop)
        can retry it.
    """
    out = Path(out_dir)
    final = out / job.trial_id
    base = {"subject": job.subject, "condition": job.condition, "pipeline": job.pipeline}
    try:
        digest = job_hash(job)
    except GaitscopeError as exc:
        return TrialOutcome(job.trial_id, job.source, "failed", error=one_line(exc))
    record = _read_record(final)
    if not force and record is not None and record.get("hash") == digest \
            and record.get("status") == "done":
        return TrialOutcome(job.trial_id, job.source, "skipped", record.get("row", {}))
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f"{job.trial_id}{_TMP}", dir=out))
    t0 = time.perf_counter()
    try:
        columns = run_pipeline(job, tmp)
        flags = columns.pop("flags")
        row = {"trial_id": job.trial_id, **base, **columns, "flags": ";".join(flags)}
        elapsed = time.perf_counter() - t0
        doc = {"trial_id": job.trial_id, "status": "done", "hash": digest,
               "pipeline": job.pipeline, "inputs": dict(job.inputs),
               "options": dict(job.options),
               "twin": None if job.twin is None else dict(job.twin),
               "elapsed_s": elapsed, "row": row}
        (tmp / BATCH_FILE).write_text(json.dumps(doc, indent=1), encoding="utf-8")
        _publish(tmp, final, digest)
    except GaitscopeError as exc:
        return TrialOutcome(job.trial_id, job.source, "failed", error=one_line(exc),
                            elapsed_s=time.perf_counter() - t0)
    finally:                                      # gone after a rename; else partial
        shutil.rmtree(tmp, ignore_errors=True)
    return TrialOutcome(job.trial_id, job.source, "done", row, elapsed_s=elapsed)
