"""How a cohort names its trials: ``S01_in_toeing_03`` (subject, condition, repeat).

The digital twin's cohort writes its trials under these names (``gaitscope simulate
--scene cohort``), the batch reads subject and condition from them, and recognition
reads its labels from them.  This module is the one place that builds and parses them.

- :func:`subject_id` — ``S01`` for the first subject (zero-padded to ``width``);
- :func:`trial_name` — ``S01_normal_01``;
- :func:`parse_trial_name` — the reverse, from a file or folder name;
- :func:`subject_of` — subject and condition of a trial below a folder: from its name,
  else from the folders (``SUBJECT/CONDITION/…``);
- :func:`trial_ids` — the folder names a batch gives the trials of a folder (safe,
  readable, unique); :func:`is_safe_id` — whether a name is one.
"""

from __future__ import annotations

import hashlib
import os
import re
import unicodedata
from collections import Counter
from collections.abc import Collection, Sequence
from pathlib import Path

from gaitscope.errors import InvalidInput

__all__ = ["subject_id", "trial_name", "parse_trial_name", "subject_of", "trial_ids",
           "is_safe_id"]

_NAME = re.compile(r"^(?P<subject>[^_]+)_(?P<condition>.+)_(?P<repeat>\d+)$")
_SAFE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]*(?:\.[A-Za-z0-9_-]*[A-Za-z0-9_])?")
_OTHER = re.compile(r"[^A-Za-z0-9_.-]+")
_SPELLED = {"ß": "ss", "æ": "ae", "Æ": "AE", "ø": "o", "Ø": "O", "œ": "oe", "Œ": "OE",
            "đ": "d", "Đ": "D", "ł": "l", "Ł": "L", "þ": "th", "Þ": "Th", "ð": "d", "ı": "i"}
_DEVICES = frozenset({"CON", "PRN", "AUX", "NUL", *(f"COM{k}" for k in range(1, 10)),
                      *(f"LPT{k}" for k in range(1, 10))})
_MAX_SAFE_CHARS = 200
"""The longest name :func:`is_safe_id` accepts: a staging (``.<id>.tmp-XXXXXXXX``) or
claim name stays well inside the 255 bytes of a file name."""
_HASH_CHARS = (8, 16)


def subject_id(index: int, *, width: int = 2) -> str:
    """``"S01"`` for subject ``index`` 0, zero-padded to ``width`` digits."""
    if index < 0:
        raise InvalidInput(f"expected a subject index >= 0, got {index}", source="naming",
                           field="index")
    return f"S{index + 1:0{width}d}"


def trial_name(subject: str, condition: str, repeat: int) -> str:
    """``"S01_normal_01"`` for ``subject`` ``"S01"``, ``condition`` ``"normal"`` and
    ``repeat`` 0 (repeats count from 1 in the name)."""
    if not subject or "_" in subject or not condition or repeat < 0:
        raise InvalidInput(f"cannot name subject {subject!r}, condition {condition!r}, "
                           f"repeat {repeat}", source="naming", field="trial_name")
    return f"{subject}_{condition}_{repeat + 1:02d}"


def parse_trial_name(path: str | os.PathLike[str]) -> tuple[str, str, int]:
    """``(subject, condition, repeat)`` of a name like ``S01_in_toeing_03.c3d``.

    The repeat is the number in the name (from 1).  The suffix and the folders are
    ignored; a name that does not parse raises :class:`~gaitscope.errors.InvalidInput`.
    """
    m = _NAME.match(Path(path).stem)
    if m is None:
        raise InvalidInput("expected a name like S01_normal_01 (subject_condition_repeat)",
                           source=path, field="file name")
    return m["subject"], m["condition"], int(m["repeat"])


def subject_of(path: str | os.PathLike[str], root: str | os.PathLike[str]) -> tuple[str, str]:
    """``(subject, condition)`` of a trial file or folder below ``root``: from its name
    (``S01_normal_01``), else from the folders below ``root`` (``SUBJECT/CONDITION/…``),
    else the trial's own name and no condition."""
    path, root = Path(path), Path(root)
    try:
        subject, condition, _ = parse_trial_name(path)
        return subject, condition
    except InvalidInput:
        pass
    rel = path.relative_to(root)
    folders = rel.parts[:-1] if path.is_file() else rel.parts
    if not folders:
        return (path.stem if path.is_file() else path.name), ""
    return folders[0], folders[1] if len(folders) > 1 else ""


def is_safe_id(name: str) -> bool:
    """Whether ``name`` may name a trial's folder inside a batch's output folder: ASCII
    letters, digits, ``_``, ``-`` and at most one ``.`` (not first, not last), so never
    ``.``, ``..``, hidden, a path or a device name (``CON``, ``NUL``, …); at most 200
    characters."""
    return (isinstance(name, str) and len(name) <= _MAX_SAFE_CHARS
            and _SAFE.fullmatch(name) is not None
            and name.partition(".")[0].upper() not in _DEVICES)


def _ascii(text: str) -> str:
    """``text`` in ASCII: accents dropped (``ü`` → ``u``), a few letters spelled out
    (``ß`` → ``ss``), any other character ``-``."""
    out = []
    for c in text:
        if c.isascii():
            out.append(c)
            continue
        spelled = _SPELLED.get(c) or "".join(
            d for d in unicodedata.normalize("NFKD", c) if d.isascii() and d.isalnum())
        out.append(spelled or "-")
    return "".join(out)


def _readable(parts: Sequence[str], max_chars: int) -> tuple[str, bool]:
    """The readable id of a trial whose path below the input folder is ``parts``, and
    whether it was cut to ``max_chars`` (or is empty)."""
    words = [w for w in (_OTHER.sub("-", _ascii(p)).strip(".-") for p in parts) if w]
    text = "__".join(words)
    head, dot, tail = text.partition(".")
    text = re.sub(r"-{2,}", "-", head + dot + tail.replace(".", "-")).rstrip(".-")
    if text.partition(".")[0].upper() in _DEVICES:
        text = "_" + text
    if len(text) > max_chars:
        return text[:max_chars].rstrip(".-"), True
    return text, not text


def _digest(source: str, n: int) -> str:
    return hashlib.sha256(source.encode("utf-8", "surrogateescape")).hexdigest()[:n]


def trial_ids(sources: Sequence[str | os.PathLike[str]], *, drop_suffix: bool = True,
              reserved: Collection[str] = (), max_chars: int = 64) -> list[str]:
    """The folder name of each trial of a batch, from its path below the input folder.

    Each id is readable and safe (:func:`is_safe_id`): the path's folders and name
    joined by ``__`` (``P7/barefoot/walk3.trc`` → ``P7__barefoot__walk3``), in ASCII
    (``walk ü`` → ``walk-u``; other characters and spaces become ``-``), at most one
    ``.``, never leading, nothing hidden, empty, ``.`` or ``..`` (a name with no letter
    or digit left, as ``..c3d``, becomes ``trial-<hash>``).  Ids that would be
    the same — also when only their case differs, for file systems that ignore case —
    or that were cut to ``max_chars``, or that would take a ``reserved`` name, get
    ``-`` and 8 hex digits of the SHA-256 of their full source path
    (``walk-1f0c4e2a``), so that every trial has its own folder.

    The ids are stable: the same files below the input folder always get the same
    ids, wherever the folder is moved.  Assumed: that a trial whose readable id is
    taken by another file only since that file appeared may get a new id (its older
    results stay under the former one).

    Parameters
    ----------
    sources
        The trials' paths relative to the input folder, ``(n,)`` (not empty: a trial
        that is the input folder itself goes by that folder's name).
    drop_suffix
        The trials are files: their suffix (``.c3d``) is not part of the id.
    reserved
        Names the ids must not take (the batch's own files), compared ignoring case.
    max_chars
        Longest id (a hash suffix takes 9 of its characters).

    Returns
    -------
    list of str
        ``(n,)`` ids, unique ignoring case, in the order of ``sources``.

    Raises
    ------
    InvalidInput
        Two sources are the same path, or ``max_chars`` is below 8 (naming the sources).
    """
    if max_chars < 8:
        raise InvalidInput(f"expected max_chars >= 8, got {max_chars}", source="naming",
                           field="max_chars")
    paths = [Path(s) for s in sources]
    keys = [p.as_posix() for p in paths]
    if len(set(keys)) != len(keys):
        dup = sorted(k for k, n in Counter(keys).items() if n > 1)
        raise InvalidInput(f"the same trial is given twice: {', '.join(dup[:5])}",
                           source=dup[0], field="trial")
    readable = [_readable([*p.parts[:-1], p.stem if drop_suffix else p.name], max_chars)
                for p in paths]
    hashed = [cut for _, cut in readable]
    taken = {n.casefold() for n in reserved}
    for n_hex in (_HASH_CHARS[0], *_HASH_CHARS):
        ids = [f"{r[:max_chars - n_hex - 1].rstrip('.-') or 'trial'}-{_digest(k, n_hex)}"
               if h else r for (r, _), k, h in zip(readable, keys, hashed, strict=True)]
        folded = [i.casefold() for i in ids]
        count = Counter(folded)
        clash = [count[f] > 1 or f in taken for f in folded]
        if not any(clash):
            return ids
        hashed = [h or c for h, c in zip(hashed, clash, strict=True)]
    same = [k for k, c in zip(keys, clash, strict=True) if c]
    raise InvalidInput(f"cannot give these trials folders of their own: {', '.join(same[:5])}",
                       source=same[0], field="trial_id")    # pragma: no cover - SHA-256
