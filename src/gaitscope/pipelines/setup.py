"""What a set-up is: its inputs, its options, and the one path every run of it takes.

Each acquisition set-up (the analysis of a 3D trial, the camera rig, the RGB-D camera,
the walkway, and the calibration and map-building steps before them) declares itself
once, as a :class:`Setup`: its inputs (:class:`Input`: files or folders by role), its
options (:class:`Option`: name, type, default, help) and four functions — read the
inputs, compute, write the results, summarise them.  The command line
(``gaitscope analyze`` …), ``gaitscope batch``, a session file (``gaitscope run``) and
the demo are all built from these declarations, so an option's name, default and help
exist in one place: an option's default is read from the signature of the function it
feeds (:func:`default_of`), or declared here when no function has it.

:func:`execute` is the one path: check the options and inputs, check that the output
may be written, read, compute, write (a result folder built aside and published whole,
:class:`~gaitscope.results.ResultFolder`), and hand back the result, the files and the
summary.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gaitscope.errors import InvalidInput
from gaitscope.results import ResultFolder, check_target
from gaitscope.results.folder import writable_parent
from gaitscope.results.layout import written_by_gaitscope

__all__ = ["Input", "Option", "Output", "Setup", "Summary", "SummaryTable", "Outcome",
           "default_of", "discover_folders", "execute"]


def default_of(function: Callable[..., Any], parameter: str) -> Any:
    """The default of ``parameter`` in ``function``'s signature (a class: its
    ``__init__``): the one place an option's default is written."""
    target = function.__init__ if inspect.isclass(function) else function
    default = inspect.signature(target).parameters[parameter].default
    if default is inspect.Parameter.empty:
        raise TypeError(f"{function.__qualname__}({parameter}) has no default")
    return default


@dataclass(frozen=True)
class Input:
    """A file or folder a set-up reads.

    Attributes
    ----------
    name
        Its role (``trial``, ``calibration`` …): the command-line option ``--name``,
        the session file's key.
    help
        One line for the user.
    kind
        ``"file"``, ``"folder"``, or ``"files"`` (several, e.g. one folder per camera:
        a repeated option, a list in a session file).
    required
        The set-up cannot run without it.
    argument
        Given on the command line as a positional argument rather than ``--name``.
    layout
        File or folder names this input has inside a batch's trial folder, the first
        found is taken (empty: not looked for).
    """

    name: str
    help: str
    kind: str = "file"
    required: bool = False
    argument: bool = False
    layout: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("file", "folder", "files"):
            raise ValueError(f"Input {self.name!r}: unknown kind {self.kind!r}")

    def check(self, value: Any, source: str) -> Path | list[Path] | None:
        """``value`` as a path (or a list of them), checked to exist."""
        if value is None or (self.kind == "files" and not value):
            if self.required:
                raise InvalidInput("is required", source=source, field=self.name)
            return None
        values = list(value) if self.kind == "files" and not isinstance(value, str | Path) \
            else [value]
        if not all(isinstance(v, str | os.PathLike) for v in values):
            raise InvalidInput(f"expected a path, got {value!r}", source=source,
                               field=self.name)
        paths = [Path(v) for v in values]
        for p in paths:
            if not p.exists():
                raise InvalidInput("does not exist", source=p, field=self.name)
            want_dir = self.kind != "file" and not (self.kind == "files" and p.is_file())
            if want_dir and not p.is_dir():
                raise InvalidInput("expected a folder", source=p, field=self.name)
            if self.kind == "file" and not p.is_file():
                raise InvalidInput("expected a file", source=p, field=self.name)
        return paths if self.kind == "files" else paths[0]


@dataclass(frozen=True)
class Option:
    """A setting of a set-up.

    Attributes
    ----------
    name
        Its name: ``--name-with-dashes`` on the command line, the key in a session
        file, in ``gaitscope batch`` and in a result's manifest.
    help
        One line for the user, with the unit.
    default
        The value when not given (``None``: not set).  Take it from the function it
        feeds with :func:`default_of`.
    type
        ``bool``, ``int``, ``float``, ``str`` (of each item when ``multiple``).
    multiple
        A list of values (a repeated command-line option).
    flag
        The command-line spelling of a ``bool`` (``"--smooth/--raw"``); default
        ``--name/--no-name``.
    choices
        The allowed values of a ``str``.
    batch
        Offered by ``gaitscope batch`` (not for options that change what is written,
        e.g. several people into sub-folders).
    path
        The value is a path (a session file gives it relative to itself).
    bounds
        ``(low, high)`` of a number: above ``low``, at most ``high`` (what a lab can
        mean by it; e.g. a cut-off frequency above 0); ``None``: any.
    """

    name: str
    help: str
    default: Any = None
    type: type = float
    multiple: bool = False
    flag: str | None = None
    choices: tuple[str, ...] = ()
    batch: bool = True
    path: bool = False
    bounds: tuple[float, float] | None = None

    def check(self, value: Any, source: str) -> Any:
        """``value`` (from the command line, a session file or a batch) as this option's
        type; ``None`` where the default is ``None``.  Raises :class:`InvalidInput`
        naming the option when it is not."""
        if value is None:
            if self.default is None or (self.multiple and not self.default):
                return None if not self.multiple else []
            raise InvalidInput("must be given a value", source=source, field=self.name)
        if self.multiple:
            if not isinstance(value, list | tuple):
                raise InvalidInput(f"expected a list, got {value!r}", source=source,
                                   field=self.name)
            return [self._one(v, source) for v in value]
        return self._one(value, source)

    def _one(self, value: Any, source: str) -> Any:
        t = self.type
        ok = (isinstance(value, bool) if t is bool else
              isinstance(value, int) and not isinstance(value, bool) if t is int else
              isinstance(value, int | float) and not isinstance(value, bool) if t is float else
              isinstance(value, str))
        if not ok:
            raise InvalidInput(f"expected {t.__name__}, got {value!r}", source=source,
                               field=self.name)
        if self.choices and value not in self.choices:
            raise InvalidInput(f"expected one of {', '.join(self.choices)}, got {value!r}",
                               source=source, field=self.name)
        if self.bounds is not None and t in (int, float):
            low, high = self.bounds
            if not (low < value <= high):            # NaN fails too
                raise InvalidInput(f"expected a value above {low:g} and at most {high:g}, "
                                   f"got {value!r}", source=source, field=self.name)
        return float(value) if t is float else value


@dataclass(frozen=True)
class Output:
    """Where a set-up writes: a result folder, or a file with one of ``suffixes``."""

    default: Path
    help: str
    folder: bool = True
    suffixes: tuple[str, ...] = ()


@dataclass(frozen=True)
class SummaryTable:
    """A table of the command line's summary: columns, then rows of text."""

    title: str
    columns: tuple[str, ...]
    rows: list[tuple[str, ...]] = field(default_factory=list)


@dataclass
class Summary:
    """What the command line shows after a run, as plain text.

    Attributes
    ----------
    tables
        Tables (first column left-aligned, the others right).
    lines
        Sentences, after the tables.
    notes
        Warnings for the user (shown highlighted).
    withheld
        Values measured but withheld, each with its reason (shown prominently).
    """

    tables: list[SummaryTable] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    withheld: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Setup:
    """One set-up: its declaration and the functions of its path (module notes).

    Attributes
    ----------
    name
        The command (``analyze``, ``mocap`` …).
    help
        The command's help: one line, then details.
    inputs, options
        Its declarations.
    output
        Where it writes.
    kind
        The kind of result folder it writes (``"analysis"``, ``"mocap"``, ``"rgbd"``,
        ``"walkway"``), or a function of the options giving it (``"session"`` for a
        folder of several trials); ``None`` when the output is a file.
    read
        ``read(inputs, options) -> data``: the input files read (paths by role).
    compute
        ``compute(data, options) -> result``.
    write
        ``write(result, target, options)``: into a result folder (``target`` is the
        :class:`~gaitscope.results.ResultFolder` being built), or to the output file
        (``target`` its path; returns the files written).
    summary
        ``summary(result, inputs) -> Summary`` for the command line.
    row
        ``row(result) -> (columns, flags)`` for a batch's cohort table (None: the
        set-up is not run in batches).
    discover
        ``discover(root, exclude) -> [(trial path, inputs), …]``: the trials of a
        folder for a batch (default: every folder holding each required input's
        ``layout``, :func:`discover_folders`).
    status
        What the command line shows while it runs.
    """

    name: str
    help: str
    inputs: tuple[Input, ...]
    options: tuple[Option, ...]
    output: Output
    kind: str | Callable[[Mapping[str, Any]], str] | None
    read: Callable[[Mapping[str, Any], Mapping[str, Any]], Any]
    compute: Callable[[Any, Mapping[str, Any]], Any]
    write: Callable[[Any, Any, Mapping[str, Any]], list[Path] | None]
    summary: Callable[[Any, Mapping[str, Any]], Summary]
    row: Callable[[Any], tuple[dict[str, Any], list[str]]] | None = None
    discover: Callable[[Path, Sequence[Path]], list[tuple[Path, dict[str, Any]]]] | None \
        = None
    status: str = "working…"

    def option(self, name: str) -> Option:
        """The option called ``name``."""
        for o in self.options:
            if o.name == name:
                return o
        raise KeyError(name)

    @property
    def defaults(self) -> dict[str, Any]:
        """Option name → default."""
        return {o.name: o.default for o in self.options}

    def check_options(self, options: Mapping[str, Any], source: str | None = None
                      ) -> dict[str, Any]:
        """Every option, checked, the missing ones at their defaults; an unknown name
        raises :class:`InvalidInput` listing the known ones."""
        source = source or self.name
        known = self._known("option", self.options, options, source)
        return {n: o.check(options[n], source) if n in options else o.default
                for n, o in known.items()}

    def check_inputs(self, inputs: Mapping[str, Any], source: str | None = None
                     ) -> dict[str, Any]:
        """Every input as a path (or list of paths, or None), checked to exist."""
        source = source or self.name
        known = self._known("input", self.inputs, inputs, source)
        return {n: i.check(inputs.get(n), source) for n, i in known.items()}

    def _known(self, what: str, declared: Sequence[Input | Option],
               given: Mapping[str, Any], source: str) -> dict[str, Any]:
        """``declared`` by name; a name in ``given`` that is not declared raises
        :class:`InvalidInput` listing the known ones."""
        known = {d.name: d for d in declared}
        unknown = sorted(set(given) - set(known))
        if unknown:
            raise InvalidInput(f"unknown {what}(s) {', '.join(unknown)} for {self.name}; "
                               f"known: {', '.join(known)}", source=source, field=unknown[0])
        return known

    def kind_for(self, options: Mapping[str, Any]) -> str | None:
        """The result kind written with ``options``."""
        return self.kind(options) if callable(self.kind) else self.kind

    def find_trials(self, root: Path, exclude: Sequence[Path] = ()
                    ) -> list[tuple[Path, dict[str, Any]]]:
        """The trials below ``root`` for a batch: ``(trial path, inputs)`` each."""
        if self.discover is not None:
            return self.discover(root, exclude)
        return discover_folders(self, root, exclude)


def discover_folders(setup: Setup, root: Path, exclude: Sequence[Path] = ()
                     ) -> list[tuple[Path, dict[str, Any]]]:
    """Every folder below ``root`` (``root`` included) that holds each required input of
    ``setup`` under one of its ``layout`` names, with the optional inputs found there;
    folders inside ``exclude``, and what gaitscope wrote (result folders, hidden ones),
    are left out."""
    skip = [Path(e).resolve() for e in exclude]
    out = []
    for folder in [root, *sorted(p for p in root.rglob("*") if p.is_dir())]:
        r = folder.resolve()
        if any(r == e or e in r.parents for e in skip) or \
                (folder != root and written_by_gaitscope(folder, root)):
            continue
        found: dict[str, Any] = {}
        for i in setup.inputs:
            path = next((folder / n for n in i.layout if (folder / n).exists()), None)
            if path is not None:
                found[i.name] = [path] if i.kind == "files" else path
        if found and all(i.name in found for i in setup.inputs if i.required):
            out.append((folder, found))
    return out


@dataclass
class Outcome:
    """What :func:`execute` gives back: the result, the files written, the summary."""

    setup: Setup
    result: Any
    files: list[Path]
    summary: Summary
    out: Path


def execute(setup: Setup, inputs: Mapping[str, Any], options: Mapping[str, Any] | None = None,
            out: str | os.PathLike[str] | None = None, *, source: str | None = None,
            force: bool = False) -> Outcome:
    """Run ``setup`` the way every front end does (module notes).

    Parameters
    ----------
    setup
        The set-up.
    inputs
        Input role → path (or list of paths); missing optional inputs may be left out.
    options
        Option name → value; missing options take their defaults.
    out
        Where to write (default: the set-up's).
    source
        What to name in errors about the options and inputs (default: the set-up's
        name; a session file names itself).
    force
        Replace a result of another kind or other inputs at ``out`` (by default only a
        re-run's, :func:`check_replacing`).

    Raises
    ------
    InvalidInput
        A bad option or input (naming it), an output that may not be written, or any
        bad file met on the way.
    """
    opts = setup.check_options(options or {}, source)
    paths = setup.check_inputs(inputs, source)
    target = Path(out) if out is not None else setup.output.default
    kind = setup.kind_for(opts)
    if kind is not None:
        target = check_target(target)
        if not force:                     # the same trial's result is replaced: a re-run
            check_replacing(target, kind, {i.name: paths.get(i.name) for i in setup.inputs
                                           if i.required})
        earlier = _earlier(target)
    else:
        check_output_file(target, setup.output.suffixes)
    result = setup.compute(setup.read(paths, opts), opts)
    if kind is not None:
        with ResultFolder(target, kind, inputs=paths, options=opts) as folder:
            setup.write(result, folder, opts)
        files = folder.files
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        files = list(setup.write(result, target, opts) or [target])
    summary = setup.summary(result, paths)
    if kind is not None and earlier:
        summary.notes.append(f"replaced the earlier result in {target} ({earlier})")
    return Outcome(setup, result, files, summary, target)


def _earlier(target: Path) -> str:
    """What a result folder about to be replaced held: ``"analysis of walk.c3d, written
    2026-12-22T05:14:10Z"``; empty when there is none."""
    from gaitscope.results import read_manifest

    try:
        doc = read_manifest(target) if target.is_dir() else None
    except InvalidInput:
        return ""
    if not doc:
        return ""
    names = [Path(str(v)).name for v in (doc.get("inputs") or {}).values()
             if isinstance(v, str)]
    return (f"{doc.get('kind', 'result')} of {', '.join(names) or 'its inputs'}, written "
            f"{doc.get('written', '?')}")


def _same_path(recorded: Any, given: Any, folder: Path) -> bool:
    if isinstance(given, list | tuple):
        return isinstance(recorded, list) and len(recorded) == len(given) and all(
            _same_path(r, g, folder) for r, g in zip(recorded, given, strict=True))
    if given is None or recorded is None:
        return given is None and recorded is None
    r = Path(recorded)
    r = r if r.is_absolute() else folder / r
    return os.path.realpath(r) == os.path.realpath(given)


def check_replacing(target: Path, kind: str, inputs: Mapping[str, Any]) -> None:
    """Raise :class:`InvalidInput` when ``target`` holds a gaitscope result of another
    kind or of other ``inputs`` (the set-up's required ones: another trial's analysis
    would be lost by a mistyped ``--out``); the same kind of result of the same inputs is
    replaced (a re-run, with other options or optional inputs)."""
    from gaitscope.results import read_manifest

    if not target.is_dir():
        return
    doc = read_manifest(target)
    if doc is None:
        return
    recorded = doc.get("inputs") or {}
    same = doc.get("kind") == kind and all(
        _same_path(recorded.get(k), v, target) for k, v in inputs.items() if v is not None)
    if not same:
        made = join_paths([Path(str(v)) for v in recorded.values()
                           if isinstance(v, str)]) or "other inputs"
        raise InvalidInput(f"holds the {doc.get('kind', 'other')} results of {made}; give "
                           "another folder, or --force to replace them", source=target,
                           field="out")


def check_output_file(path: str | os.PathLike[str], suffixes: Sequence[str] = ()) -> Path:
    """Raise :class:`InvalidInput` (before any work) unless a file of one of ``suffixes``
    can be written at ``path``: not a folder, its folder writable or creatable."""
    target = Path(path)
    if target.is_dir():
        raise InvalidInput("is a folder; give a file name", source=path, field="out")
    if suffixes and target.suffix.lower() not in suffixes:
        raise InvalidInput(f"expected a {' or '.join(suffixes)} file name", source=path,
                           field="out")
    writable_parent(target.absolute(), path)
    return target


def join_paths(paths: Sequence[Path] | Path | None) -> str:
    """Input path(s) as one line of text, for messages."""
    if paths is None:
        return ""
    if isinstance(paths, Path):
        return str(paths)
    return ", ".join(str(p) for p in paths)
