"""The set-ups' commands, made from their declarations, and ``gaitscope run``.

Each :class:`~gaitscope.pipelines.setup.Setup` becomes one command: its inputs become
arguments or ``--options`` (a path), its options typed ``--options`` with the table's
default and help, and ``--out``.  The command runs the set-up with
:func:`~gaitscope.pipelines.setup.execute` and shows its summary and files.
``gaitscope run SESSION.toml`` runs a session file's steps the same way.
"""

from __future__ import annotations

import enum
import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.text import Text

from gaitscope.cli.app import app, console, help_text, show_files, show_summary
from gaitscope.errors import InvalidInput
from gaitscope.pipelines import SETUPS
from gaitscope.pipelines.setup import Input, Option, Setup, execute

__all__ = ["option_parameter", "plain", "signed", "setup_command", "register", "run"]


def _input_parameter(i: Input) -> inspect.Parameter:
    if i.argument:
        info: Any = typer.Argument(help=help_text(i.help), show_default=False)
        hint: Any = Path
        default: Any = inspect.Parameter.empty if i.required else None
    else:
        info = typer.Option(f"--{i.name.replace('_', '-')}", help=help_text(i.help),
                            show_default=False)
        hint = list[Path] if i.kind == "files" else Path
        default = inspect.Parameter.empty if i.required else None
        if not i.required:
            hint = hint | None
    return inspect.Parameter(i.name, inspect.Parameter.KEYWORD_ONLY, default=default,
                             annotation=Annotated[hint, info])


def option_parameter(o: Option) -> inspect.Parameter:
    """The command-line parameter of an option: its type, flag spelling, default and
    help, all from the declaration (choices as an enumeration, which the help lists)."""
    flags = [o.flag] if o.flag else []
    info = typer.Option(*flags, help=help_text(o.help))
    base: Any = enum.Enum(f"{o.name}_choice", {c: c for c in o.choices}, type=str) \
        if o.choices else o.type
    hint: Any = list[base] if o.multiple else base
    default = (None if not o.default else list(o.default)) if o.multiple else o.default
    if o.choices and default is not None:
        default = base(default)
    if default is None:
        hint = hint | None
    return inspect.Parameter(o.name, inspect.Parameter.KEYWORD_ONLY, default=default,
                             annotation=Annotated[hint, info])


def plain(value: Any) -> Any:
    """A command-line value as the set-up takes it (a choice's text)."""
    return value.value if isinstance(value, enum.Enum) else value


def _out_parameter(setup: Setup) -> inspect.Parameter:
    return inspect.Parameter("out", inspect.Parameter.KEYWORD_ONLY,
                             default=setup.output.default,
                             annotation=Annotated[Path, typer.Option(
                                 help=help_text(setup.output.help))])


def signed(function: Callable[..., None], name: str, doc: str,
            parameters: list[inspect.Parameter]) -> Callable[..., None]:
    """``function`` with the signature typer reads its command from."""
    function.__signature__ = inspect.Signature(parameters)       # type: ignore[attr-defined]
    function.__annotations__ = {p.name: p.annotation for p in parameters}
    function.__name__ = name
    function.__doc__ = doc
    return function


def _force_parameter() -> inspect.Parameter:
    return inspect.Parameter("force", inspect.Parameter.KEYWORD_ONLY, default=False,
                             annotation=Annotated[bool, typer.Option(
                                 "--force", help="Replace the results of another trial or "
                                                 "kind in --out (a re-run of the same "
                                                 "inputs replaces its own without it).")])


def setup_command(setup: Setup) -> Callable[..., None]:
    """The command function of ``setup`` (module notes)."""
    parameters = [*(_input_parameter(i) for i in setup.inputs),
                  *(option_parameter(o) for o in setup.options), _out_parameter(setup)]
    if setup.output.folder:
        parameters.append(_force_parameter())

    def command(**values: Any) -> None:
        inputs = {i.name: values[i.name] for i in setup.inputs}
        options = {o.name: plain(values[o.name]) for o in setup.options}
        with console.status(setup.status):
            outcome = execute(setup, inputs, options, values["out"],
                              force=values.get("force", False))
        show_summary(outcome.summary)
        show_files(outcome.files)

    return signed(command, setup.name.replace("-", "_"), help_text(setup.help), parameters)


def register() -> None:
    """Add every set-up's command to the app, in the order of the table."""
    for setup in SETUPS.values():
        app.command(setup.name)(setup_command(setup))


def run(
    session: Annotated[Path | None, typer.Argument(
        help="A session file (TOML): one table per step, named after its set-up, with "
             "its inputs, options and out; paths relative to the file.",
        show_default=False)] = None,
    example: Annotated[str | None, typer.Option(
        help="Print a commented session file for a lab (analysis, stereo, markerless, "
             "rgbd, walkway) or a set-up, instead of running one.")] = None,
) -> None:
    """Run a session file: a lab's protocol, its steps in order."""
    from gaitscope.pipelines.session import example as example_text
    from gaitscope.pipelines.session import run_session

    if example is not None:
        if session is not None:
            raise InvalidInput("give a session file or --example, not both", source="run",
                               field="example")
        typer.echo(example_text(example))
        return
    if session is None:
        raise InvalidInput("give a session file (or --example LAB for one to start from)",
                           source="run", field="session")
    status = console.status("starting…")

    def started(step: Any) -> None:
        status.update(escape(f"{step.where}: {step.setup.status}"))

    def done(step: Any, outcome: Any) -> None:
        console.rule(Text(step.where))
        show_summary(outcome.summary)
        show_files(outcome.files)

    with status:
        run_session(session, on_step=started, on_done=done)
