"""``gaitscope batch SETUP INPUT_DIR``: a set-up over every trial of a folder, on Dask.

One sub-command per set-up that gives a cohort row, with that set-up's options (the same
declarations, defaults and help as its own command) and the batch's own.  A session file
(``--session``) gives options too; an option on the command line wins over the file's.

Exit codes: 0 when every trial was done, skipped (up to date) or left to another batch
computing it into the same ``--out``; 1 when some trial failed (the batch
still finishes the others; failures are listed and in ``failures.csv``); 2 for
gaitscope errors before the batch starts (no trials found, bad option, scheduler
unreachable), as everywhere in the CLI.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
from rich.table import Table
from rich.text import Text

from gaitscope.batch.jobs import discover_trials, twin_jobs
from gaitscope.batch.runner import run_batch
from gaitscope.cli.app import console, help_text
from gaitscope.cli.setups import option_parameter, plain, signed
from gaitscope.errors import InvalidInput
from gaitscope.pipelines import BATCH_SETUPS, SETUPS
from gaitscope.pipelines.session import session_options
from gaitscope.pipelines.setup import Setup, default_of

__all__ = ["batch_app", "batch_command"]

batch_app = typer.Typer(
    name="batch",
    help="Run a set-up over every trial of a folder (or a synthetic cohort) on Dask.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

_LAYOUTS = {
    "analyze": "every .c3d / .trc below it (names holding 'static' are each subject's "
               "static trial)",
    "mocap": "every folder with calibration.toml and markers.npz or tracks.npz (drop.npz "
             "when there), or keypoints/<camera>/ OpenPose folders",
    "rgbd": "every folder with rgb/, depth/, camera.toml and keypoints/ (map.npz or "
            "map_frames/ when there)",
    "walkway": "every folder with pressure.asf, camera.toml, frame_corners.json and "
               "keypoints/",
}


def _p(name: str, hint: Any, default: Any, info: Any) -> inspect.Parameter:
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default,
                             annotation=Annotated[hint, info])


def _batch_parameters(setup: Setup) -> list[inspect.Parameter]:
    twin = setup.name == "analyze"
    params = [
        inspect.Parameter("ctx", inspect.Parameter.POSITIONAL_OR_KEYWORD,
                          annotation=typer.Context),
        _p("input_dir", Path | None, None, typer.Argument(
            help=help_text(f"Folder of trials: {_LAYOUTS[setup.name]}"
                           + (" (not with --twin)." if twin else "."))), ),
        *(option_parameter(o) for o in setup.options if o.batch),
        _p("session", Path | None, None, typer.Option(
            help="A session file: the options of its table of this set-up.")),
        _p("out", Path, Path("batch_out"), typer.Option(
            help="Output folder: one folder per trial, cohort.csv, cohort.parquet, "
                 "failures.csv.")),
        _p("scheduler", str | None, None, typer.Option(
            help="Dask scheduler address (tcp://host:8786); default: a LocalCluster.")),
        _p("workers", int | None, None, typer.Option(
            help="LocalCluster worker processes (default: one per core).")),
        _p("serial", bool, False, typer.Option("--serial", help="Run in this process, no "
                                                                "Dask.")),
        _p("retries", int, default_of(run_batch, "retries"), typer.Option(
            help="Extra attempts of a trial that failed with an unexpected error.")),
        _p("force", bool, default_of(run_batch, "force"), typer.Option(
            "--force", help="Rerun trials that are up to date.")),
    ]
    if twin:
        params += [
            _p("twin", int, 0, typer.Option(help="Instead of INPUT_DIR: this many "
                                                 "digital-twin subjects, generated on the "
                                                 "workers.")),
            _p("twin_seed", int, default_of(twin_jobs, "seed"), typer.Option(
                help="Seed of the twin cohort.")),
            _p("twin_patterns", str, ",".join(default_of(twin_jobs, "patterns")),
               typer.Option(help="Twin gait patterns, comma-separated.")),
            _p("twin_repeats", int, default_of(twin_jobs, "repeats"), typer.Option(
                help="Twin trials per subject and pattern.")),
        ]
    return params


def _options(setup: Setup, ctx: typer.Context, values: dict[str, Any]) -> dict[str, Any]:
    """The set-up's options: the session file's, then those given on the command line."""
    options: dict[str, Any] = {}
    if values["session"] is not None:
        options, ignored = session_options(values["session"], setup.name)
        if ignored:
            console.print(Text.assemble(("note: ", "yellow"),
                                        f"the batch finds each trial's inputs itself; "
                                        f"{', '.join(ignored)} of the session file not used"))
    for o in setup.options:
        source = ctx.get_parameter_source(o.name)
        given = source is not None and source.name != "DEFAULT"     # typed by the user
        if o.batch and (given or o.name not in options):
            options[o.name] = plain(values[o.name])
    return {k: v for k, v in options.items() if setup.option(k).batch}


def _run(setup: Setup, ctx: typer.Context, values: dict[str, Any]) -> None:
    options = _options(setup, ctx, values)
    input_dir, out = values["input_dir"], values["out"]
    if values.get("twin"):
        if input_dir is not None:
            raise InvalidInput("--twin generates the trials: give no INPUT_DIR",
                               source="batch", field="twin")
        patterns = [p.strip() for p in values["twin_patterns"].split(",") if p.strip()]
        jobs = twin_jobs(values["twin"], seed=values["twin_seed"],
                         repeats=values["twin_repeats"], patterns=patterns, **options)
    elif input_dir is None:
        raise InvalidInput("give INPUT_DIR" + (" (or --twin N)" if setup.name == "analyze"
                                               else ""), source="batch", field="input_dir")
    else:
        jobs = discover_trials(input_dir, setup.name, exclude=[out], **options)
    serial, scheduler, workers = values["serial"], values["scheduler"], values["workers"]
    where = "in this process" if serial else (scheduler or
                                              f"a LocalCluster of {workers or 'all'} workers")
    console.print(Text(f"{len(jobs)} {setup.name} trials → {out} ({where})"))
    columns = (*Progress.get_default_columns()[:1], BarColumn(), MofNCompleteColumn(),
               TimeRemainingColumn())
    with Progress(*columns, console=console) as bar:
        task = bar.add_task(f"batch {setup.name}", total=len(jobs))

        def progress(done: int, total: int, outcome: Any) -> None:
            bar.update(task, completed=done)
            if outcome.status == "failed":
                bar.console.print(Text.assemble(("failed: ", "red"),
                                                f"{outcome.source}: {outcome.error}"))
            elif outcome.status == "busy":
                bar.console.print(Text.assemble(
                    ("left to another batch: ", "yellow"),
                    f"{outcome.source} is being computed by {outcome.error}"))

        result = run_batch(jobs, out, scheduler=scheduler, n_workers=workers,
                           retries=values["retries"], serial=serial, force=values["force"],
                           progress=progress)
    busy = (f"{len(result.busy)} being computed by another batch, " if result.busy else "")
    console.print(f"{len(result.done)} done, {len(result.skipped)} skipped (up to date), "
                  f"{busy}{len(result.failed)} failed in {result.elapsed_s:.1f} s")
    if result.failed:
        table = Table(title="failed trials", title_justify="left")
        table.add_column("file")
        table.add_column("error", overflow="fold")
        for o in result.failed:
            table.add_row(Text(o.source), Text(o.error))
        console.print(table)
    for f in result.files:
        console.print(Text(f"  {f}"))
    if result.failed:
        raise typer.Exit(code=1)


def batch_command(setup: Setup) -> Any:
    """The ``gaitscope batch <setup>`` command (module notes)."""
    def command(ctx: typer.Context, **values: Any) -> None:
        _run(setup, ctx, values)

    return signed(command, f"batch_{setup.name}",
                   help_text(f"{setup.help} Over every trial of a folder."),
                   _batch_parameters(setup))


for _name in BATCH_SETUPS:
    batch_app.command(_name)(batch_command(SETUPS[_name]))
