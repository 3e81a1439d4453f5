"""Parsing of OpenPose JSON folders for :mod:`.openpose`: frame files, people, checks."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.io import limits
from gaitscope.io.files import reading
from gaitscope.io.limits import check_file_size

FMT = "OpenPose JSON"
_FRAME = re.compile(r"(\d+)(?:_keypoints)?\.json$", re.IGNORECASE)

# One frame of one camera: keypoints (people, points, 3) as x, y, c, and person ids.
Frame = tuple[np.ndarray, list[int]]


def frame_files(folder: Path) -> list[Path]:
    """The folder's JSON files in frame-number order."""
    if not folder.is_dir():
        raise InvalidInput("not a folder" if folder.exists() else "folder does not exist",
                           source=folder)
    numbered: dict[int, Path] = {}
    files = sorted(folder.glob("*_keypoints.json")) or sorted(folder.glob("*.json"))
    for path in files:
        m = _FRAME.search(path.name)
        if m is None:
            raise InvalidInput("no frame number in the file name (expected "
                               "*_000000000000_keypoints.json)", source=path)
        n = int(m.group(1))
        if n in numbered:
            raise InvalidInput(f"two files for frame {n}: {numbered[n].name}, {path.name}",
                               source=folder)
        numbered[n] = path
    if not numbered:
        raise InvalidInput("no OpenPose JSON files (*_keypoints.json) in the folder",
                           source=folder)
    return [numbered[n] for n in sorted(numbered)]


def _person_id(person: dict[str, Any], i: int) -> int:
    pid = person.get("person_id", -1)
    if isinstance(pid, list) and len(pid) == 1:
        pid = pid[0]
    if isinstance(pid, bool) or not isinstance(pid, int):
        raise InvalidInput(f"expected an integer or [integer], got {pid!r}",
                           field=f"people[{i}].person_id")
    return pid


def _keypoints(value: Any, field: str, n: int | None) -> np.ndarray:
    """A flat ``[x, y, c, …]`` list → array ``(points, 3)``, confidence clipped to ≤ 1."""
    if not isinstance(value, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise InvalidInput("expected a flat list of numbers [x, y, confidence, …]", field=field)
    if len(value) % 3:
        raise InvalidInput(f"length {len(value)} is not a multiple of 3 (x, y, confidence "
                           "per keypoint)", field=field)
    if n is not None and len(value) != 3 * n:
        raise InvalidInput(f"{len(value) // 3} keypoints, expected {n} (as in the other files "
                           "or the model)", field=field)
    kp = np.array(value, dtype=float).reshape(-1, 3)
    if not np.isfinite(kp).all():
        raise InvalidInput("numbers must be finite", field=field)
    if (kp[:, 2] < 0).any():
        raise InvalidInput(f"negative confidence {kp[:, 2].min()}", field=field)
    # OpenPose (issue #615) and RTMPose-based writers give scores slightly above 1.
    kp[:, 2] = np.minimum(kp[:, 2], 1.0)
    return kp


def read_frame(path: Path, n: int | None) -> Frame:
    """The people of one file: keypoints ``(people, points, 3)`` and their ids."""
    check_file_size(path, limits.MAX_JSON_BYTES, "MAX_JSON_BYTES")
    with reading(path, FMT):
        doc = json.loads(path.read_bytes())
        if not isinstance(doc, dict):
            raise InvalidInput(f"expected a JSON object, got {type(doc).__name__}",
                               field="(top level)")
        people = doc.get("people")
        if not isinstance(people, list):
            raise InvalidInput("missing" if people is None else "expected a list",
                               field="people")
        if len(people) > limits.MAX_PEOPLE_PER_FRAME:
            raise InvalidInput(f"lists {len(people)} people, more than a camera frame shows "
                               f"({limits.MAX_PEOPLE_PER_FRAME}; raise gaitscope.io.limits."
                               "MAX_PEOPLE_PER_FRAME for more)", field="people")
        arrays, ids = [], []
        for i, person in enumerate(people):
            if not isinstance(person, dict):
                raise InvalidInput("expected an object", field=f"people[{i}]")
            field = f"people[{i}].pose_keypoints_2d"
            if "pose_keypoints_2d" not in person:
                raise InvalidInput("missing", field=field)
            if person["pose_keypoints_2d"] == []:  # written for a person with no body part
                continue
            kp = _keypoints(person["pose_keypoints_2d"], field, n)
            n = kp.shape[0]
            arrays.append(kp)
            ids.append(_person_id(person, i))
        return (np.stack(arrays) if arrays else np.zeros((0, n or 0, 3))), ids


def read_folders(paths: list[Path], n: int | None
                 ) -> tuple[list[list[Frame]], int | None, Path | None]:
    """Every frame of every folder, ``[camera][frame] -> (people, ids)``, the keypoint
    count (``n`` if given, else the first file's) and the file that set it."""
    per_camera: list[list[Frame]] = []
    first = None
    for folder in paths:
        frames = []
        for path in frame_files(folder):
            people, ids = read_frame(path, n)
            if n is None and people.shape[1]:
                n, first = people.shape[1], path
            frames.append((people, ids))
        per_camera.append(frames)
    return per_camera, n, first
