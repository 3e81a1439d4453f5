"""Session files: a lab's protocol in one TOML file, run with ``gaitscope run``.

A session file holds one table per step, run in the order written; the table's name is
the set-up (``analyze``, ``calibrate``, ``mocap``, ``rgbd-map``, ``rgbd``,
``walkway``), its keys are the set-up's inputs, options and ``out`` — the same names as
the command line's options, with ``_`` for ``-``.  Paths are relative to the file's
folder.  A set-up run twice is an array of tables (``[[mocap]]``)::

    # the two-webcam lab
    [calibrate]
    folder = "calibration"
    out = "rig.toml"
    square_mm = 60.0

    [mocap]
    calibration = "rig.toml"
    tracks = "markers.npz"
    drop = "drop.npz"
    out = "mocap"

:func:`example` writes such a file, commented, for a lab (:data:`~gaitscope.pipelines.
labs.LABS`) or one set-up; ``gaitscope batch --session`` takes a set-up's options from
the same file.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

from gaitscope.errors import InvalidInput
from gaitscope.pipelines import SETUPS
from gaitscope.pipelines.labs import LABS, Lab, Step
from gaitscope.pipelines.setup import Outcome, Setup, check_output_file, execute
from gaitscope.results import check_target
from gaitscope.results.layout import calibration_report_path

__all__ = ["SessionStep", "read_session", "check_session", "run_session", "session_options",
           "example"]


@dataclass(frozen=True)
class SessionStep:
    """One step of a session file, resolved.

    Attributes
    ----------
    setup
        The set-up.
    inputs, options
        As the file gives them (paths made absolute against the file's folder).
    out
        Where the step writes (the set-up's default, in the file's folder, when the
        table names none).
    where
        ``file.toml [setup]``, for messages.
    keys
        The table's keys, as written.
    """

    setup: Setup
    inputs: dict[str, Any]
    options: dict[str, Any]
    out: Path
    where: str
    keys: tuple[str, ...]


def _load(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidInput(f"cannot be read ({exc.strerror or exc})", source=path) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InvalidInput(f"not a valid TOML file ({exc})", source=path) from None


def _resolve(value: Any, base: Path, where: str, key: str) -> Any:
    """A path (or list of paths) of a session file, relative to its folder."""
    if isinstance(value, str):
        return base / value
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return [base / v for v in value]
    raise InvalidInput(f"expected a path or a list of paths, got {value!r}", source=where,
                       field=key)


def _step(name: str, table: Any, base: Path, where: str) -> SessionStep:
    if not isinstance(table, dict):
        raise InvalidInput("expected a table of inputs and options", source=where, field=name)
    setup = SETUPS[name]
    inputs, options, out = {}, {}, None
    input_names = [i.name for i in setup.inputs]
    option_names = [o.name for o in setup.options]
    for key, value in table.items():
        if key in input_names:
            inputs[key] = _resolve(value, base, where, key)
        elif key in option_names:
            path_like = setup.option(key).path and isinstance(value, str)
            options[key] = str(base / value) if path_like else value
        elif key == "out":
            out = _resolve(value, base, where, key)
            if not isinstance(out, Path):
                raise InvalidInput(f"expected one path, got {value!r}", source=where,
                                   field=key)
        else:
            known = [*input_names, *option_names, "out"]
            raise InvalidInput(f"unknown key for {name}; known: {', '.join(known)}",
                               source=where, field=key)
    setup.check_options(options, where)               # fail before anything runs
    return SessionStep(setup, inputs, options, out if out is not None
                       else base / setup.output.default, where, tuple(table))


def read_session(path: str | os.PathLike[str]) -> list[SessionStep]:
    """The steps of a session file (module notes), in order, checked.

    Raises
    ------
    InvalidInput
        Naming the file (and the table and key): unreadable, not TOML, no step, an
        unknown set-up or key, an option of the wrong type.
    """
    path = Path(path)
    doc = _load(path)
    base = path.parent
    steps = []
    for name, value in doc.items():
        if name not in SETUPS:
            raise InvalidInput(f"unknown set-up {name!r}; known: {', '.join(SETUPS)}",
                               source=path, field=name)
        tables = value if isinstance(value, list) else [value]
        for k, table in enumerate(tables):
            where = f"{path} [{name}]" + (f" #{k + 1}" if len(tables) > 1 else "")
            steps.append(_step(name, table, base, where))
    if not steps:
        raise InvalidInput(f"holds no step (a table named after a set-up: "
                           f"{', '.join(SETUPS)})", source=path)
    return steps


def run_session(path: str | os.PathLike[str], *,
                on_step: Callable[[SessionStep], None] | None = None,
                on_done: Callable[[SessionStep, Outcome], None] | None = None
                ) -> list[Outcome]:
    """Run every step of a session file in order; the first error stops the session.

    Parameters
    ----------
    path
        The session file.
    on_step, on_done
        Called before and after each step (progress).
    """
    steps = read_session(path)
    check_session(steps)
    outcomes = []
    for step in steps:
        if on_step is not None:
            on_step(step)
        try:
            outcome = execute(step.setup, step.inputs, step.options, step.out,
                              source=step.where)
        except InvalidInput as exc:
            raise InvalidInput(f"{exc.message} (in {step.where})", source=exc.source,
                               field=exc.field) from None
        outcomes.append(outcome)
        if on_done is not None:
            on_done(step, outcome)
    return outcomes


def _written_by(step: SessionStep) -> list[Path]:
    """What a step writes: its output, and a calibration's report."""
    out = [step.out.absolute()]
    if step.setup.name == "calibrate":
        report = step.options.get("report")
        out.append(Path(report).absolute() if report else
                   calibration_report_path(step.out).absolute())
    return out


def check_session(steps: list[SessionStep]) -> None:
    """Check, before anything runs, that every step's output may be written and that
    every input exists or is written by an earlier step.

    Raises
    ------
    InvalidInput
        Naming the step (``file.toml [setup]``) and the input or output.
    """
    produced: list[Path] = []
    for step in steps:
        for name, value in step.inputs.items():
            for p in value if isinstance(value, list) else [value]:
                p = Path(p).absolute()
                if not p.exists() and not any(p == q or q in p.parents for q in produced):
                    raise InvalidInput(f"{p} does not exist, and no earlier step writes it",
                                       source=step.where, field=name)
        options = step.setup.check_options(step.options, step.where)
        try:
            if step.setup.kind_for(options) is not None:
                check_target(step.out)
            else:
                check_output_file(step.out, step.setup.output.suffixes)
        except InvalidInput as exc:
            raise InvalidInput(f"{step.out}: {exc.message}", source=step.where,
                               field="out") from None
        for p in _written_by(step):
            if p in produced:
                raise InvalidInput(f"{p} is written by an earlier step too", source=step.where,
                                   field="out")
            produced.append(p)


def session_options(path: str | os.PathLike[str], setup: str) -> tuple[dict[str, Any],
                                                                        list[str]]:
    """The options of ``setup``'s step in a session file, for a batch, and the keys of
    that step a batch does not take (its inputs and ``out``: a batch finds each trial's
    inputs itself).

    Raises
    ------
    InvalidInput
        The file has no step of ``setup``, or more than one.
    """
    steps = [s for s in read_session(path) if s.setup.name == setup]
    if len(steps) != 1:
        raise InvalidInput(f"expected one {setup} step, found {len(steps)}", source=path,
                           field=setup)
    return dict(steps[0].options), [k for k in steps[0].keys if k not in steps[0].options]


def _toml_value(value: Any) -> str:
    """``value`` as an inline TOML value."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return tomli_w.dumps({"v": value})[4:].strip()


def _step_lines(step: Step | None, setup: Setup) -> list[str]:
    lines = [f"[{setup.name}]", f"# {setup.help}"]
    given = dict(step.inputs) if step is not None else {}
    for i in setup.inputs:
        need = "required" if i.required else "optional"
        if i.name in given:
            lines.append(f"{i.name} = {_toml_value(given[i.name])}   # {i.help}")
        else:
            example = [f"{i.name}_1/", f"{i.name}_2/"] if i.kind == "files" else \
                f"{i.name}{'/' if i.kind == 'folder' else ''}"
            mark = "" if i.required and step is None else "# "
            lines.append(f"{mark}{i.name} = {_toml_value(example)}   # {need}: {i.help}")
    out = step.out if step is not None else str(setup.output.default)
    lines.append(f"out = {_toml_value(out)}   # {setup.output.help}")
    options = dict(step.options) if step is not None else {}
    for o in setup.options:
        if o.name in options:
            lines.append(f"{o.name} = {_toml_value(options[o.name])}   # {o.help}")
        elif o.default is None or (o.multiple and not o.default):
            kind = f"[<{o.type.__name__}>, …]" if o.multiple else f"<{o.type.__name__}>"
            lines.append(f"# {o.name} = {kind}   # not set by default: {o.help}")
        else:
            lines.append(f"# {o.name} = {_toml_value(o.default)}   # {o.help}")
    return lines


def example(name: str) -> str:
    """A commented session file for the lab or set-up called ``name``.

    A lab's file names its inputs as the twin writes them (``gaitscope simulate
    --scene NAME``); a set-up's uses placeholders.  Options at their defaults are
    commented out, with their help.
    """
    if name in LABS:
        lab: Lab = LABS[name]
        head = [f"# gaitscope session: {lab.title}.",
                f"# Paths are relative to this file; `gaitscope simulate --scene {name}` "
                "writes a session with these files."]
        steps = [(s, SETUPS[s.setup]) for s in lab.steps]
    elif name in SETUPS:
        head = [f"# gaitscope session: one {name} step.", "# Paths are relative to this file."]
        steps = [(None, SETUPS[name])]
    else:
        raise InvalidInput(f"unknown lab or set-up {name!r}; labs: {', '.join(LABS)}; "
                           f"set-ups: {', '.join(SETUPS)}", source="run --example",
                           field="name")
    lines = [*head, "# Options left commented out keep their default.", ""]
    for step, setup in steps:
        lines += [*_step_lines(step, setup), ""]
    return "\n".join(lines)

