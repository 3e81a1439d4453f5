"""How a cohort names its trials: ``S01_in_toeing_03`` (subject, condition, repeat).

The digital twin's cohort writes its trials under these names (``gaitscope simulate
--scene cohort``), the batch reads subject and condition from them, and recognition
reads its labels from them.  This module is the one place that builds and parses them.

- :func:`subject_id` — ``S01`` for the first subject (zero-padded to ``width``);
- :func:`trial_name` — ``S01_normal_01``;
- :func:`parse_trial_name` — the reverse, from a file or folder name;
- :func:`subject_of` — subject and condition of a trial below a folder: from its name,
  else from the folders (``SUBJECT/CONDITION/…``).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from gaitscope.errors import InvalidInput

__all__ = ["subject_id", "trial_name", "parse_trial_name", "subject_of"]

_NAME = re.compile(r"^(?P<subject>[^_]+)_(?P<condition>.+)_(?P<repeat>\d+)$")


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
