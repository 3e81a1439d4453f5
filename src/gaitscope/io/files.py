"""File helpers every reader and writer shares: error translation, atomic writes of a
file or a folder, length units.  Public: every package that writes output uses them."""

from __future__ import annotations

import contextlib
import os
import struct
import tempfile
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path

from gaitscope.errors import GaitscopeError, InvalidInput

__all__ = ["reading", "atomic_path", "atomic_dir", "atomic_text", "existing_file",
           "length_scale", "honour_umask"]

# Exceptions a parser may raise on malformed bytes; all become InvalidInput.
_PARSE_ERRORS = (ValueError, KeyError, IndexError, TypeError, UnicodeError, struct.error,
                 OverflowError, RuntimeError, EOFError, AttributeError, OSError, MemoryError,
                 zipfile.BadZipFile, zlib.error)

_LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "km": 1e3,
                 "in": 0.0254, "inch": 0.0254, "inches": 0.0254, "ft": 0.3048}


def length_scale(unit: str, *, source: str | os.PathLike[str], field: str) -> float:
    """Metres per ``unit`` (``"mm"`` → 0.001); unknown units raise :class:`InvalidInput`."""
    key = str(unit).strip().lower().replace("µ", "u")
    if key in ("meter", "meters", "metre", "metres"):
        key = "m"
    if key not in _LENGTH_UNITS:
        raise InvalidInput(f"unknown length unit {unit!r} (expected one of "
                           f"{', '.join(_LENGTH_UNITS)})", source=source, field=field)
    return _LENGTH_UNITS[key]


def existing_file(path: str | os.PathLike[str], *, what: str = "file") -> Path:
    """``path`` as a :class:`Path`; raises :class:`InvalidInput` if it is not a readable file."""
    p = Path(path)
    if not p.exists():
        raise InvalidInput(f"{what} does not exist", source=p)
    if not p.is_file():
        raise InvalidInput(f"expected a {what}, found a directory or special file", source=p)
    return p


@contextlib.contextmanager
def reading(path: str | os.PathLike[str], fmt: str) -> Iterator[None]:
    """Turn any parser failure inside the block into one :class:`InvalidInput`.

    ``InvalidInput`` raised inside keeps its field but gains the file as source.
    """
    try:
        yield
    except InvalidInput as exc:
        if exc.source is None or exc.source != os.fspath(path):
            field = exc.field if exc.source in (None, os.fspath(path)) else \
                ":".join(p for p in (exc.source, exc.field) if p)
            raise InvalidInput(exc.message, source=path, field=field) from None
        raise
    except GaitscopeError:
        raise
    except Exception as exc:
        # cv2.error derives from Exception directly; match it by name so this module
        # does not import OpenCV.
        if not isinstance(exc, _PARSE_ERRORS) and type(exc).__name__ != "error":
            raise
        text = str(exc).strip()
        detail = text.splitlines()[-1].strip() if text else type(exc).__name__
        raise InvalidInput(f"not a valid {fmt} file ({detail})", source=path) from None


def _umask() -> int:
    """The process's umask, read without changing it where Linux tells it."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)                         # elsewhere: read by setting it back
    os.umask(mask)
    return mask


def honour_umask(path: str | os.PathLike[str], *, directory: bool = False) -> None:
    """Give ``path`` the permissions a plain ``open`` (or ``mkdir``) would have: the
    temporary files and folders that atomic writes rename into place are created
    private (0600 / 0700), which would keep colleagues on a shared drive out."""
    os.chmod(path, (0o777 if directory else 0o666) & ~_umask())


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    Nothing is left behind when the block raises, so a failed write never leaves a
    half-written output.  The suffix is kept so libraries that infer the format from
    the name (OpenCV, ezc3d) still work.
    """
    target = Path(path)
    if target.parent and not target.parent.exists():
        raise InvalidInput("output folder does not exist", source=target.parent)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix or ".tmp",
                               dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():
            honour_umask(tmp_path)
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Like :func:`atomic_path` for an output folder (e.g. per-frame JSON files).

    An existing folder at ``path`` is replaced only once the new one is complete.
    """
    import shutil

    target = Path(path)
    if not target.parent.exists():
        raise InvalidInput("output folder does not exist", source=target.parent)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        yield tmp
        for p in (tmp, *tmp.rglob("*")):
            honour_umask(p, directory=p.is_dir())
        if target.exists():
            old = target.with_name(f".{target.name}.old")
            os.replace(target, old)
            os.replace(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def atomic_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_path`); returns it."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
