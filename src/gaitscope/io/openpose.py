"""OpenPose JSON keypoints: one folder of per-frame files per camera.

OpenPose (``--write_json``), and the tools that copy its format (Pose2Sim's RTMPose
step, AlphaPose, MMPose exports), write one file per video frame,
``<video>_000000000042_keypoints.json``::

    {"version": 1.3,
     "people": [{"person_id": [-1],
                 "pose_keypoints_2d": [x0, y0, c0, x1, y1, c1, …],
                 "face_keypoints_2d": [], …}]}

Pixels have the origin at the centre of the top-left pixel, x right, y down (as
OpenCV).  A keypoint that was not detected is written as ``0, 0, 0``: confidence 0
means missing.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_dir, reading
from gaitscope.skeleton import keypoint_model_for_count, keypoint_names

__all__ = ["read_openpose", "read_openpose_people", "write_openpose"]

_FMT = "OpenPose JSON"
_FRAME = re.compile(r"(\d+)(?:_keypoints)?\.json$", re.IGNORECASE)
_EMPTY_PARTS = ("face_keypoints_2d", "hand_left_keypoints_2d", "hand_right_keypoints_2d",
                "pose_keypoints_3d", "face_keypoints_3d", "hand_left_keypoints_3d",
                "hand_right_keypoints_3d")

# One frame of one camera: keypoints (people, points, 3) as x, y, c, and person ids.
_Frame = tuple[np.ndarray, list[int]]


def _names(model: str | None, n: int | None, where: str | os.PathLike[str] | None
           ) -> tuple[str, ...]:
    """Canonical point names of ``model``, or of the model with ``n`` keypoints."""
    try:
        names = keypoint_names(model if model is not None else keypoint_model_for_count(n))
    except InvalidInput as exc:
        hint = "" if model is not None else "; pass model="
        raise InvalidInput(exc.message + hint, source=where, field="model") from None
    if n is not None and len(names) != n:
        raise InvalidInput(f"model {model!r} has {len(names)} keypoints but the files have {n}",
                           source=where, field="model")
    return names


def _frame_files(folder: Path) -> list[Path]:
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


def _read_frame(path: Path, n: int | None) -> _Frame:
    """The people of one file: keypoints ``(people, points, 3)`` and their ids."""
    with reading(path, _FMT):
        doc = json.loads(path.read_bytes())
        if not isinstance(doc, dict):
            raise InvalidInput(f"expected a JSON object, got {type(doc).__name__}",
                               field="(top level)")
        people = doc.get("people")
        if not isinstance(people, list):
            raise InvalidInput("missing" if people is None else "expected a list",
                               field="people")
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


def _choose(people: np.ndarray, ids: list[int], person: str | int) -> np.ndarray | None:
    """The chosen person's keypoints ``(points, 3)`` in one frame, or ``None``."""
    if not len(people):
        return None
    if person == "best":
        c = people[:, :, 2]
        detected = (c > 0).sum(axis=1)
        score = np.where(detected > 0, c.sum(axis=1) / np.maximum(detected, 1), -1.0)
        return people[int(np.argmax(score))]
    if all(i == -1 for i in ids):  # no tracking: the index in "people"
        return people[person] if person < len(people) else None
    return people[ids.index(person)] if person in ids else None


def _paths(folders: str | os.PathLike[str] | Sequence[str | os.PathLike[str]]) -> list[Path]:
    if isinstance(folders, str | os.PathLike):
        folders = [folders]
    paths = [Path(f) for f in folders]
    if not paths:
        raise InvalidInput("no folder given", field="folders")
    return paths


def _read_folders(paths: list[Path], model: str | None
                  ) -> tuple[list[list[_Frame]], tuple[str, ...]]:
    """Every frame of every folder, ``[camera][frame] -> (people, ids)``, and the names
    (of ``model``, or of the model with as many keypoints as the files)."""
    names = None if model is None else _names(model, None, paths[0])
    n = None if names is None else len(names)
    per_camera: list[list[_Frame]] = []
    first = None  # the file that fixed the keypoint count
    for folder in paths:
        frames = []
        for path in _frame_files(folder):
            people, ids = _read_frame(path, n)
            if n is None and people.shape[1]:
                n, first = people.shape[1], path
            frames.append((people, ids))
        per_camera.append(frames)
    if n is None:
        raise InvalidInput("no person in any frame, so the pose model is unknown; pass "
                           "model=", source=paths[0])
    return per_camera, (names if names is not None else _names(None, n, first))


def read_openpose(folders: str | os.PathLike[str] | Sequence[str | os.PathLike[str]], *,
                  rate_hz: float, person: str | int = "best",
                  model: str | None = None) -> Keypoints2D:
    """Read OpenPose JSON folders, one per camera, as 2D keypoints.

    Parameters
    ----------
    folders
        One folder, or one per camera; the camera is named after its folder.  Each
        holds one ``*_<frame number>_keypoints.json`` per frame, taken in the order of
        the frame number (a missing file is not a gap: frames are counted, not numbered).
    rate_hz
        The video frame rate (the files do not hold it).
    person
        ``"best"``: in each frame the person with the highest mean confidence over
        their detected keypoints.  An int: the person whose ``person_id`` is that
        number, or, when the ids are all -1 (OpenPose without tracking), the person at
        that index in ``people``.  A frame without that person is missing (NaN).
    model
        ``"body25"``, ``"coco18"``, ``"coco17"`` or ``"mediapipe33"``; by default
        the one with as many keypoints as the files (25, 18, 17, 33).

    Returns
    -------
    Keypoints2D
        ``xy (cameras, frames, points, 2)`` pixels and ``confidence (cameras, frames,
        points)``, with canonical names (:func:`gaitscope.skeleton.keypoint_names`).
        Confidence 0 and frames without anyone are NaN; confidences above 1 (OpenPose
        and RTMPose produce a few) are clipped to 1.  Cameras with fewer frames are
        padded with NaN at the end.

    Raises
    ------
    InvalidInput
        A folder with no JSON file; a file that is not JSON or whose ``people`` or
        ``pose_keypoints_2d`` is malformed (named); keypoint counts that differ between
        files or from ``model``; no person in any file and no ``model``.
    """
    paths = _paths(folders)
    if not (person == "best" or (isinstance(person, int) and not isinstance(person, bool)
                                 and person >= 0)):
        raise InvalidInput(f"expected 'best' or a person number ≥ 0, got {person!r}",
                           field="person")
    cams = [p.resolve().name for p in paths]
    if len(set(cams)) != len(cams):
        raise InvalidInput(f"camera folders must have different names, got {cams}",
                           field="folders")
    per_camera, names = _read_folders(paths, model)
    n = len(names)
    frames = [[_choose(people, ids, person) for people, ids in cam] for cam in per_camera]
    n_frames = max(len(f) for f in frames)
    data = np.full((len(paths), n_frames, n, 3), np.nan)
    for c, chosen in enumerate(frames):
        for f, kp in enumerate(chosen):
            if kp is not None:
                data[c, f] = kp
    missing = ~(data[..., 2] > 0)
    data[missing] = np.nan
    return Keypoints2D(data[..., :2], data[..., 2], names, rate_hz, tuple(cams))


def read_openpose_people(folders: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
                         *, model: str | None = None
                         ) -> tuple[list[list[np.ndarray]], tuple[str, ...]]:
    """Every person of OpenPose JSON folders (one per camera), for multi-person capture.

    Parameters
    ----------
    folders
        One folder per camera (see :func:`read_openpose`).
    model
        Pose model; by default the one with as many keypoints as the files.

    Returns
    -------
    detections, names
        ``detections[camera][frame]``: ``(people, points, 3)`` of ``x, y, confidence``
        (missing points NaN), the input of
        :class:`gaitscope.camera.associate.PersonAssociator`; cameras with fewer files
        get empty frames at the end.  ``names``: canonical keypoint names.
    """
    per_camera, names = _read_folders(_paths(folders), model)
    n = len(names)
    n_frames = max(len(f) for f in per_camera)
    out = []
    for cam in per_camera:
        frames = [f if f.shape[1] == n else np.zeros((0, n, 3)) for f, _ in cam]
        frames += [np.zeros((0, n, 3))] * (n_frames - len(frames))
        for f in frames:
            f[~(f[..., 2] > 0)] = np.nan
        out.append(frames)
    return out, names


def write_openpose(folder: str | os.PathLike[str], keypoints: Keypoints2D, *,
                   camera: str | None = None, model: str | None = None) -> None:
    """Write one camera of ``keypoints`` as an OpenPose JSON folder (atomically).

    One ``<camera>_<frame:012d>_keypoints.json`` per frame (odd characters of the
    camera name become ``_``), with one person
    (``person_id [-1]``), or none where no keypoint is detected.  Missing keypoints
    are written ``0, 0, 0``; a detected one with NaN confidence as confidence 1 (a
    confidence of 0 would read back as missing).  An existing ``folder`` is
    replaced.  ``t0_s`` is not kept (the format has no time).

    Parameters
    ----------
    folder
        Output folder; its parent must exist.
    keypoints
        Points in the order of ``model`` (see :func:`gaitscope.skeleton.keypoint_names`).
    camera
        Which camera to write; may be left out when there is only one.
    model
        The pose model; by default the one with as many keypoints.
    """
    if not isinstance(keypoints, Keypoints2D):
        raise InvalidInput(f"expected Keypoints2D, got {type(keypoints).__name__}",
                           source=folder, field="keypoints")
    if camera is None:
        if keypoints.n_cameras != 1:
            raise InvalidInput(f"{keypoints.n_cameras} cameras "
                               f"({', '.join(keypoints.camera_names)}); pass camera=",
                               source=folder, field="camera")
        camera = keypoints.camera_names[0]
    one = keypoints.camera(camera)
    names = _names(model, None if model is not None else one.n_points, folder)
    if one.names != names:
        raise InvalidInput("points must be the model's keypoints in its order; use "
                           f"keypoints.select(keypoint_names({model or 'model'!r}))",
                           source=folder, field="names")
    stem = re.sub(r"[^\w.-]", "_", camera)
    xy, conf = one.xy[0], one.confidence[0]
    detected = np.isfinite(xy).all(axis=-1)
    with atomic_dir(folder) as tmp:
        for f in range(one.n_frames):
            people = []
            if detected[f].any():
                c = np.where(detected[f], np.nan_to_num(conf[f], nan=1.0), 0.0)
                flat = np.column_stack([np.where(detected[f, :, None], xy[f], 0.0), c])
                people.append({"person_id": [-1], "pose_keypoints_2d": flat.ravel().tolist(),
                               **{part: [] for part in _EMPTY_PARTS}})
            doc = {"version": 1.3, "people": people}
            (tmp / f"{stem}_{f:012d}_keypoints.json").write_text(
                json.dumps(doc, allow_nan=False), encoding="utf-8")
