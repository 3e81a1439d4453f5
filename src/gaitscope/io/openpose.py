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

The files do not say which pose model wrote them.  :func:`openpose_pose_model` decides
(:mod:`gaitscope.io.pose_model`): the model the user names, or the one with the files'
keypoint count, or — where models share it (BODY_25 and BODY_25B) — the one whose
keypoint order fits the anatomy of the people in the files, never a guess.
:func:`load_openpose` parses the folders once for all the readers.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.io._openpose_files import Frame, read_folders
from gaitscope.io.files import atomic_dir
from gaitscope.io.pose_model import PoseModelChoice, choose_pose_model
from gaitscope.skeleton import KEYPOINT_MODELS, keypoint_names, pose_model_key

__all__ = ["OpenPoseRecording", "load_openpose", "openpose_pose_model", "read_openpose",
           "read_openpose_people", "write_openpose", "as_pose_model"]

_EMPTY_PARTS = ("face_keypoints_2d", "hand_left_keypoints_2d", "hand_right_keypoints_2d",
                "pose_keypoints_3d", "face_keypoints_3d", "hand_left_keypoints_3d",
                "hand_right_keypoints_3d")

Folders = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]


@dataclass(frozen=True, eq=False)
class OpenPoseRecording:
    """Every person of every frame of OpenPose JSON folders (one per camera), as read.

    Built by :func:`load_openpose`; the readers take it in place of the folders, so the
    files are parsed once however they are then read.

    Attributes
    ----------
    folders
        The camera folders, in the order given.
    camera_names
        One per folder: the folder's name.
    frames
        ``frames[camera][frame]``: ``(people (people, points, 3) of x, y, confidence as
        written, person ids)``.
    n_points
        Keypoints per person (None when no file holds anyone).
    first
        The file that set ``n_points`` (named in errors).
    model
        The pose model named when loading (None: to be chosen).
    """

    folders: tuple[Path, ...]
    camera_names: tuple[str, ...]
    frames: tuple[tuple[Frame, ...], ...]
    n_points: int | None
    first: Path | None
    model: str | None = None

    def pooled(self) -> np.ndarray:
        """Every person of every camera frame, ``(detections, points, 3)``; missing
        points (confidence 0) NaN."""
        rows = [p for cam in self.frames for p, _ in cam if len(p)]
        if not rows:
            return np.zeros((0, self.n_points or 0, 3))
        out = np.concatenate(rows)
        out[~(out[..., 2] > 0)] = np.nan
        return out

    @property
    def most_people(self) -> int:
        """The most people any camera frame holds."""
        return max((len(p) for cam in self.frames for p, _ in cam), default=0)


def _paths(folders: Folders) -> list[Path]:
    if isinstance(folders, str | os.PathLike):
        folders = [folders]
    paths = [Path(f) for f in folders]
    if not paths:
        raise InvalidInput("no folder given", field="folders")
    return paths


def load_openpose(folders: Folders, *, model: str | None = None) -> OpenPoseRecording:
    """Parse OpenPose JSON folders, one per camera (see :func:`read_openpose`).

    Parameters
    ----------
    folders
        One folder, or one per camera.
    model
        The pose model, if known (every file is then checked against its count).

    Raises
    ------
    InvalidInput
        A missing or empty folder, two folders of the same name, a malformed file or a
        keypoint count that differs between files or from ``model`` (naming the file and
        field).
    """
    if isinstance(folders, OpenPoseRecording):
        return folders
    paths = _paths(folders)
    cams = tuple(p.resolve().name for p in paths)
    if len(set(cams)) != len(cams):
        raise InvalidInput(f"camera folders must have different names, got {list(cams)}",
                           field="folders")
    key = None
    if model is not None:
        try:
            key = pose_model_key(model)
        except InvalidInput as exc:
            raise InvalidInput(exc.message, source=paths[0], field="model") from None
    n = None if key is None else len(keypoint_names(key))
    per_camera, n, first = read_folders(paths, n)
    return OpenPoseRecording(tuple(paths), cams, tuple(tuple(c) for c in per_camera), n,
                             first, key)


def openpose_pose_model(folders: Folders | OpenPoseRecording, *, model: str | None = None
                        ) -> PoseModelChoice:
    """The pose model OpenPose JSON folders are read with, and why
    (:func:`gaitscope.io.pose_model.choose_pose_model` on every person in them).

    ``model``: the one the user named (checked against the files' count); by default
    the one model with the files' count, or, where several share it (BODY_25 and
    BODY_25B), the one whose keypoint order fits the people's anatomy clearly.

    Raises
    ------
    InvalidInput
        No person in any file and no ``model``; a model that does not fit the count; a
        count shared by models that the anatomy does not tell apart.
    """
    rec = load_openpose(folders, model=model)
    model = model if model is not None else rec.model
    where = rec.first if rec.first is not None else rec.folders[0]
    if rec.n_points is None:
        if model is None:
            raise InvalidInput("no person in any frame, so the pose model is unknown; pass "
                               "model= (--pose-model)", source=rec.folders[0], field="model")
        return PoseModelChoice(pose_model_key(model), "given")
    return choose_pose_model(rec.pooled(), model=model, source=where)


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


def read_openpose(folders: Folders | OpenPoseRecording, *, rate_hz: float,
                  person: str | int = "best", model: str | None = None) -> Keypoints2D:
    """Read OpenPose JSON folders, one per camera, as 2D keypoints.

    Parameters
    ----------
    folders
        One folder, or one per camera (or their :func:`load_openpose`); the camera is
        named after its folder.  Each holds one ``*_<frame number>_keypoints.json`` per
        frame, taken in the order of the frame number (a missing file is not a gap:
        frames are counted, not numbered).
    rate_hz
        The video frame rate (the files do not hold it).
    person
        ``"best"``: in each frame the person with the highest mean confidence over
        their detected keypoints.  An int: the person whose ``person_id`` is that
        number, or, when the ids are all -1 (OpenPose without tracking), the person at
        that index in ``people``.  A frame without that person is missing (NaN).
    model
        The pose model (``"body25"``, ``"body25b"``, ``"coco18"``, ``"coco17"``,
        ``"mediapipe33"``, ``"halpe26"``, ``"coco133"``, or another spelling); by
        default :func:`openpose_pose_model` decides (never by the count alone where
        models share it).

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
        files or from ``model``; no person in any file and no ``model``; a count that
        models share and the anatomy does not settle.
    """
    if not (person == "best" or (isinstance(person, int) and not isinstance(person, bool)
                                 and person >= 0)):
        raise InvalidInput(f"expected 'best' or a person number ≥ 0, got {person!r}",
                           field="person")
    rec = load_openpose(folders, model=model)
    names = keypoint_names(openpose_pose_model(rec, model=model).model)
    n = len(names)
    frames = [[_choose(people, ids, person) for people, ids in cam] for cam in rec.frames]
    n_frames = max(len(f) for f in frames)
    data = np.full((len(frames), n_frames, n, 3), np.nan)
    for c, chosen in enumerate(frames):
        for f, kp in enumerate(chosen):
            if kp is not None:
                data[c, f] = kp
    missing = ~(data[..., 2] > 0)
    data[missing] = np.nan
    return Keypoints2D(data[..., :2], data[..., 2], names, rate_hz, rec.camera_names)


def read_openpose_people(folders: Folders | OpenPoseRecording, *, model: str | None = None
                         ) -> tuple[list[list[np.ndarray]], tuple[str, ...]]:
    """Every person of OpenPose JSON folders (one per camera), for multi-person capture.

    Parameters
    ----------
    folders
        One folder per camera (see :func:`read_openpose`), or their
        :func:`load_openpose`.
    model
        Pose model; by default :func:`openpose_pose_model` decides.

    Returns
    -------
    detections, names
        ``detections[camera][frame]``: ``(people, points, 3)`` of ``x, y, confidence``
        (missing points NaN), the input of
        :class:`gaitscope.camera.associate.PersonAssociator`; cameras with fewer files
        get empty frames at the end.  ``names``: canonical keypoint names.
    """
    rec = load_openpose(folders, model=model)
    names = keypoint_names(openpose_pose_model(rec, model=model).model)
    n = len(names)
    n_frames = max(len(f) for f in rec.frames)
    out = []
    for cam in rec.frames:
        frames = [f.copy() if f.shape[1] == n else np.zeros((0, n, 3)) for f, _ in cam]
        frames += [np.zeros((0, n, 3))] * (n_frames - len(frames))
        for f in frames:
            f[~(f[..., 2] > 0)] = np.nan
        out.append(frames)
    return out, names


def as_pose_model(keypoints: Keypoints2D, model: str) -> Keypoints2D:
    """``keypoints`` in the points and order of ``model``, to write for another tool.

    Points ``model`` has and ``keypoints`` lacks are NaN (written as not detected);
    points it does not have are left out.  Nothing is made up: a BODY_25 ``mid_hip``
    is not the mean of the hips unless the detector gave it.
    """
    names = keypoint_names(model)
    xy = np.full(keypoints.xy.shape[:2] + (len(names), 2), np.nan)
    conf = np.full(keypoints.xy.shape[:2] + (len(names),), np.nan)
    for i, name in enumerate(names):
        if name in keypoints.names:
            j = keypoints.index(name)
            xy[:, :, i], conf[:, :, i] = keypoints.xy[:, :, j], keypoints.confidence[:, :, j]
    return Keypoints2D(xy, conf, names, keypoints.rate_hz, keypoints.camera_names,
                       keypoints.t0_s)


def _writer_names(model: str | None, one: Keypoints2D, folder: str | os.PathLike[str]
                  ) -> tuple[str, ...]:
    """The names ``one`` must have to be written as ``model`` (by default the model its
    names are: any model with that many points whose names they are)."""
    try:
        if model is not None:
            return keypoint_names(model)
    except InvalidInput as exc:
        raise InvalidInput(exc.message, source=folder, field="model") from None
    if any(tuple(table.values()) == one.names for table in KEYPOINT_MODELS.values()):
        return one.names
    raise InvalidInput("points must be a pose model's keypoints in its order; use "
                       "as_pose_model(keypoints, model)", source=folder, field="names")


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
        The pose model; by default the one whose keypoints ``keypoints`` holds.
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
    names = _writer_names(model, one, folder)
    if one.names != names:
        raise InvalidInput("points must be the model's keypoints in its order; use "
                           f"as_pose_model(keypoints, {model or 'model'!r})",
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
