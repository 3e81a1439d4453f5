"""``gaitscope batch``: the command over :mod:`gaitscope.batch` (registered by the main app).

Exit codes: 0 when every trial was done or skipped; 1 when some trial failed (the
batch still finishes the others; failures are listed and in ``failures.csv``); 2 for
gaitscope errors before the batch starts (no trials found, unknown option, scheduler
unreachable), as everywhere in the CLI.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console

__all__ = ["batch_command"]

console = Console()


def _settings(items: list[str]) -> dict[str, Any]:
    """``["cutoff_hz=6", "side=L"]`` → ``{"cutoff_hz": 6, "side": "L"}`` (JSON values,
    else text)."""
    from gaitscope.errors import InvalidInput

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InvalidInput(f"expected KEY=VALUE, got {item!r}", source="--set",
                               field=key or item)
        try:
            out[key.strip()] = json.loads(value)
        except ValueError:
            out[key.strip()] = value
    return out


def batch_command(
    pipeline: Annotated[str, typer.Argument(help="analyze (C3D/TRC trials), mocap (stereo "
                                            "track sets), rgbd (RGB-D sequences) or walkway "
                                            "(pressure + camera recordings).")],
    input_dir: Annotated[Path | None, typer.Argument(
        help="Folder of trials, searched recursively (not needed with --twin).")] = None,
    out: Annotated[Path, typer.Option(help="Output folder: one folder per trial, "
                                           "cohort.csv, cohort.parquet, failures.csv.")]
    = Path("batch_out"),
    scheduler: Annotated[str | None, typer.Option(
        help="Dask scheduler address (tcp://host:8786); default: a LocalCluster.")] = None,
    workers: Annotated[int | None, typer.Option(
        help="LocalCluster worker processes (default: one per core).")] = None,
    serial: Annotated[bool, typer.Option("--serial", help="Run in this process, no Dask.")]
    = False,
    retries: Annotated[int, typer.Option(help="Extra attempts of a trial that failed with "
                                              "an unexpected error.")] = 1,
    force: Annotated[bool, typer.Option("--force", help="Rerun trials that are up to date.")]
    = False,
    twin: Annotated[int, typer.Option(help="Instead of INPUT_DIR: this many digital-twin "
                                           "subjects, generated on the workers (analyze).")]
    = 0,
    twin_seed: Annotated[int, typer.Option(help="Seed of the twin cohort.")] = 0,
    twin_patterns: Annotated[str, typer.Option(help="Twin gait patterns, comma-separated.")]
    = "normal",
    twin_repeats: Annotated[int, typer.Option(help="Twin trials per subject and pattern.")]
    = 1,
    cutoff_hz: Annotated[float | None, typer.Option(
        help="analyze/mocap: low-pass before the analysis, Hz (mocap default 6).")] = None,
    rate_hz: Annotated[float | None, typer.Option(
        help="rgbd/walkway: camera frame rate of the OpenPose keypoints (default 30).")]
    = None,
    setting: Annotated[list[str] | None, typer.Option(
        "--set", help="Another pipeline option, KEY=VALUE (JSON value), e.g. --set "
                      "flat_foot=true, --set side=L (see gaitscope.batch.PIPELINE_OPTIONS).")]
    = None,
) -> None:
    """Run a pipeline over every trial of a folder (or a synthetic cohort) on Dask."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
    from rich.table import Table

    from gaitscope.batch.jobs import discover_trials, twin_jobs
    from gaitscope.batch.runner import run_batch
    from gaitscope.errors import InvalidInput

    options = _settings(setting or [])
    if cutoff_hz is not None:
        options["cutoff_hz"] = cutoff_hz
    if rate_hz is not None:
        options["rate_hz"] = rate_hz
    if twin:
        if pipeline != "analyze" or input_dir is not None:
            raise InvalidInput("--twin generates analyze trials: give `analyze` and no "
                               "INPUT_DIR", source="batch", field="twin")
        jobs = twin_jobs(twin, seed=twin_seed, repeats=twin_repeats,
                         patterns=[p.strip() for p in twin_patterns.split(",") if p.strip()],
                         **options)
    elif input_dir is None:
        raise InvalidInput("give INPUT_DIR (or --twin N)", source="batch", field="input_dir")
    else:
        jobs = discover_trials(input_dir, pipeline, exclude=[out], **options)
    where = "in this process" if serial else (scheduler or
                                              f"a LocalCluster of {workers or 'all'} workers")
    console.print(f"{len(jobs)} {pipeline} trials → {out} ({where})")
    columns = (*Progress.get_default_columns()[:1], BarColumn(), MofNCompleteColumn(),
               TimeRemainingColumn())
    with Progress(*columns, console=console) as bar:
        task = bar.add_task(f"batch {pipeline}", total=len(jobs))

        def progress(done: int, total: int, outcome) -> None:
            bar.update(task, completed=done)
            if outcome.status == "failed":
                bar.console.print(f"[red]failed:[/] {outcome.trial_id}: {outcome.error}")

        result = run_batch(jobs, out, scheduler=scheduler, n_workers=workers,
                           retries=retries, serial=serial, force=force, progress=progress)
    console.print(f"{len(result.done)} done, {len(result.skipped)} skipped (up to date), "
                  f"{len(result.failed)} failed in {result.elapsed_s:.1f} s")
    if result.failed:
        table = Table(title="failed trials", title_justify="left")
        table.add_column("file")
        table.add_column("error", overflow="fold")
        for o in result.failed:
            table.add_row(o.source, o.error)
        console.print(table)
    for f in result.files:
        console.print(f"  {f}")
    if result.failed:
        raise typer.Exit(code=1)
