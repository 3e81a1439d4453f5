"""Writing a result folder: built aside, published whole, with its manifest.

:class:`ResultFolder` is how every set-up writes its results::

    with ResultFolder("out/walk", "analysis", inputs=..., options=...) as folder:
        write_events(folder.path, events)          # files go into a staging folder
        ...                                        # beside out/walk, hidden
    # on success: the manifest is written and the staging folder renamed onto out/walk;
    # on any error: the staging folder is removed, and an older out/walk is untouched

A target that exists must be a gaitscope result (replaced whole: no file of the older
trial is left beside the new one) or an empty folder; anything else is refused before
the work starts (:func:`check_target`), so gaitscope never deletes a user's files.
"""

from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

from gaitscope.errors import InvalidInput
from gaitscope.io.files import honour_umask
from gaitscope.results.layout import FORMAT, KINDS, MANIFEST, SCHEMA_VERSION, SESSION, is_own

__all__ = ["ResultFolder", "check_target", "publish_dir", "STAGING", "REPLACED"]

STAGING = ".tmp-"
"""Marks a folder being built: ``.<name>.tmp-XXXX`` beside the target."""
REPLACED = ".old-"
"""Marks an older result moved aside while the new one is renamed in."""


def check_target(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path, if a result folder may be published there.

    It may: not exist (its parent is created), be an empty folder, or be gaitscope's
    own result or session folder holding nothing else
    (:func:`~gaitscope.results.layout.is_own`; it will be replaced whole).

    Returns
    -------
    Path
        ``path`` made absolute (a relative path would point elsewhere once the folder
        it names is moved aside).

    Raises
    ------
    InvalidInput
        ``path`` is a file, a folder holding anything else, the current folder or one
        holding it, or its parent cannot be created (naming it).
    """
    target = Path(path).absolute()
    if target.exists() and not target.is_dir():
        raise InvalidInput("exists and is not a folder; give a folder for the results",
                           source=path, field="out")
    cwd = Path.cwd()
    if target.is_dir() and (target == cwd or target in cwd.parents):
        raise InvalidInput("is the current folder (or holds it); give another folder for "
                           "the results", source=path, field="out")
    if target.is_dir() and any(target.iterdir()) and not is_own(target):
        raise InvalidInput("holds files that are not gaitscope's results; give a new or "
                           "empty folder (gaitscope replaces only its own results)",
                           source=path, field="out")
    writable_parent(target, path)
    return target


def writable_parent(target: Path, given: str | os.PathLike[str]) -> None:
    """Raise :class:`InvalidInput` unless ``target``'s parent exists or can be created in
    a writable folder (checked without creating anything)."""
    parent = target.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InvalidInput(f"{parent} is a file, not a folder", source=given, field="out")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidInput(f"cannot write in {parent} (permission denied)", source=given,
                           field="out")


def _manifest(kind: str, folder: Path, final: Path, inputs: Mapping[str, Any] | None,
              options: Mapping[str, Any] | None) -> dict[str, Any]:
    from gaitscope import __version__

    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                   if p.is_file() and p.name != MANIFEST)
    return {"format": FORMAT, "schema_version": SCHEMA_VERSION, "kind": kind,
            "gaitscope_version": __version__,
            "written": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "inputs": {k: _recorded(v, final) for k, v in (inputs or {}).items()},
            "options": {k: _plain(v) for k, v in (options or {}).items()},
            "files": files}


def _recorded(value: Any, final: Path) -> Any:
    """An input path as the manifest keeps it: absolute, or relative to the result
    folder when both lie in a session still being built (the demo's twin inputs), so
    that it still points at the file once the session is published."""
    if isinstance(value, list | tuple):
        return [_recorded(v, final) for v in value]
    if not isinstance(value, str | os.PathLike):
        return _plain(value)
    path = Path(value).absolute()
    staging = next((a for a in final.parents if STAGING in a.name), None)
    if staging is not None and staging in path.parents:
        return os.path.relpath(path, final)
    return str(path)


def _plain(value: Any) -> Any:
    """``value`` as JSON data (paths as text, tuples as lists)."""
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def publish_dir(staging: str | os.PathLike[str], final: str | os.PathLike[str], *,
                keep: Callable[[Path], bool] | None = None) -> None:
    """Rename the folder ``staging`` onto ``final``; an existing ``final`` is moved aside
    first (``.<name>.old-XXXX``), then removed.

    If the rename fails, the older result is put back, unless ``keep(final)`` says that
    what is there now must stay (another attempt of the same job published it).
    """
    staging, final = Path(staging).absolute(), Path(final).absolute()
    old = None
    try:
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{final.name}{REPLACED}", dir=final.parent))
            try:
                os.replace(final, old / "previous")
            except FileNotFoundError:             # another attempt moved it just now
                pass
        os.replace(staging, final)
    except OSError:
        if keep is None or not keep(final):
            if old is not None and (old / "previous").exists() and not final.exists():
                os.replace(old / "previous", final)
            raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


class ResultFolder:
    """A result folder under construction (module notes).

    Parameters
    ----------
    path
        Where the folder is published.
    kind
        Its kind (:data:`~gaitscope.results.layout.KINDS`, or ``"session"`` for a
        folder of result folders).
    inputs, options
        What it was made from, for the manifest (paths become text).
    keep
        Called with the target if publishing fails: true when what is there now must
        stay (another attempt of the same job published it); see :func:`publish_dir`.

    Attributes
    ----------
    path
        The staging folder to write into (inside the ``with`` block).
    final
        Where it will be published.
    files
        After the block: every file published, as final paths.
    """

    def __init__(self, path: str | os.PathLike[str], kind: str, *,
                 inputs: Mapping[str, Any] | None = None,
                 options: Mapping[str, Any] | None = None,
                 keep: Callable[[Path], bool] | None = None) -> None:
        if kind not in (*KINDS, SESSION):
            raise InvalidInput(f"unknown result kind {kind!r}", source="results",
                               field="kind")
        self.final = Path(path).absolute()
        self.kind = kind
        self.inputs = dict(inputs or {})
        self.options = dict(options or {})
        self.keep = keep
        self.files: list[Path] = []
        self._subfolders: list[tuple[Path, str, dict, dict]] = []

    def __enter__(self) -> ResultFolder:
        final = self.final = check_target(self.final)
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            self.path = Path(tempfile.mkdtemp(prefix=f".{final.name}{STAGING}",
                                              dir=final.parent))
        except OSError as exc:
            raise InvalidInput(f"cannot create the result folder ({exc.strerror or exc})",
                               source=final, field="out") from None
        honour_umask(self.path, directory=True)
        return self

    def subfolder(self, name: str, kind: str, *, inputs: Mapping[str, Any] | None = None,
                  options: Mapping[str, Any] | None = None) -> Path:
        """A result folder ``name`` inside this one (a session's trial), created now;
        its manifest is written when this folder is published."""
        if kind not in KINDS or not name or Path(name).name != name:
            raise InvalidInput(f"cannot make a {kind!r} sub-folder named {name!r}",
                               source="results", field="subfolder")
        sub = self.path / name
        sub.mkdir()
        self._subfolders.append((sub, kind, dict(inputs or {}), dict(options or {})))
        return sub

    def _final_of(self, path: Any) -> Path | None:
        """Where a file being built will be published (``None``: not one of ours)."""
        try:
            return self.final / Path(path).relative_to(self.path)
        except (TypeError, ValueError):
            return None

    def _reraise_as_final(self, exc: BaseException | None) -> None:
        """An error about a file being built names the file it was to become; a full
        disk is said so, naming it (the folder is already removed)."""
        if isinstance(exc, InvalidInput) and (where := self._final_of(exc.source)):
            raise InvalidInput(exc.message, source=where, field=exc.field) from None
        if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
            where = self._final_of(exc.filename) or self.final
            raise InvalidInput("no space left on device while writing it", source=where,
                               field=None) from None

    def _write_manifest(self, folder: Path, final: Path, kind: str, inputs: dict,
                        options: dict) -> None:
        text = json.dumps(_manifest(kind, folder, final, inputs, options), indent=1)
        (folder / MANIFEST).write_text(text, encoding="utf-8")
        honour_umask(folder / MANIFEST)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            self._reraise_as_final(exc)
            return
        try:
            for sub, kind, inputs, options in self._subfolders:
                if sub.is_dir():
                    self._write_manifest(sub, self.final / sub.name, kind, inputs, options)
            self._write_manifest(self.path, self.final, self.kind, self.inputs, self.options)
            for p in self.path.rglob("*"):
                honour_umask(p, directory=p.is_dir())
            check_target(self.final)              # nothing foreign appeared meanwhile
            publish_dir(self.path, self.final, keep=self.keep)
        except OSError as exc:
            raise InvalidInput(f"cannot publish the results ({exc.strerror or exc})",
                               source=self.final, field="out") from None
        finally:
            shutil.rmtree(self.path, ignore_errors=True)
        self.files = sorted(p for p in self.final.rglob("*") if p.is_file())
