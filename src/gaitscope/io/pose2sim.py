"""A Pose2Sim project folder, read as it is.

Pose2Sim (and Sports2D before it) lays a trial out as::

    Trial/
      Config.toml            [pose] pose_model, [project] frame_rate (a number or 'auto')
      calibration/           Calib_*.toml (converted or calculated), or the raw Calib.qca.txt
      videos/                cam01.mp4 …
      pose/                  cam01_json/ … one OpenPose JSON folder per camera

In a batch session the trial's Config.toml may leave a key to the one of the level
above (participant, then session), and the calibration folder belongs to the session:
both are looked for in the trial folder first, then up to two levels above, as
Pose2Sim does.  Pose2Sim before 0.5 laid a trial out as ``User/Config.toml`` (its pose
model under ``[pose-2d]``), ``calib-2d/`` and ``pose-2d/`` (the folder names in its
``[project]`` ``calib_folder_name`` and ``pose_folder_name``, the Qualisys binning
under ``[calibration.qca]``); such a trial is read as it is too.  The calibration
folder is the one whose name contains ``calib`` (any case); its newest ``*.toml`` is
read, else its Qualisys ``*.qca.txt`` (with the Config's ``binning_factor``).  The pose
folders are those of ``pose/`` whose name contains ``json``; they are matched to the
calibration's cameras by name (``cam01_json`` ↔ ``cam01``), else, as Pose2Sim does, in
the order of the last number in their names against the calibration's order.

:func:`read_pose2sim_project` gives the paths and settings; the keypoints themselves
are read by :mod:`gaitscope.io.openpose`.
"""

from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gaitscope.data import CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io.calibration import read_calibration_toml
from gaitscope.io.files import reading
from gaitscope.io.qualisys import read_qualisys_calibration
from gaitscope.skeleton import pose_model_key

__all__ = ["Pose2SimProject", "is_pose2sim_project", "read_pose2sim_project"]

_FMT = "Pose2Sim project"
_LEVELS = 2                        # levels above the trial: participant, session
_VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv")
_CONFIGS = ("Config.toml", "User/Config.toml")        # current, then before Pose2Sim 0.5
_POSE_FOLDERS = ("pose", "pose-2d")


@dataclass(frozen=True)
class Pose2SimProject:
    """What a Pose2Sim trial folder holds.

    Attributes
    ----------
    folder
        The trial folder.
    config
        The Config.toml files read, nearest first (may be empty).
    pose_model
        The pose model key (``"halpe26"`` …) the Config names, or None.
    rate_hz
        The Config's frame rate, or the first video's when it says ``'auto'``; None
        when neither tells.
    calibration
        The calibration file read (None when a calibration was given instead).
    rig
        Its cameras (or the given ones).
    keypoints
        One OpenPose JSON folder per camera of ``rig``, in the rig's order.
    matched_by
        ``"name"`` or ``"order"``: how the pose folders were matched to the cameras.
    """

    folder: Path
    config: tuple[Path, ...]
    pose_model: str | None
    rate_hz: float | None
    calibration: Path | None
    rig: CameraRig
    keypoints: tuple[Path, ...]
    matched_by: str


def is_pose2sim_project(folder: str | os.PathLike[str]) -> bool:
    """Whether ``folder`` looks like a Pose2Sim trial (a ``pose/`` or ``pose-2d/``
    folder of ``*json*`` folders, beside a Config.toml or a calibration folder)."""
    p = Path(folder)
    return p.is_dir() and any(
        (p / name).is_dir() and any(d.is_dir() and "json" in d.name.lower()
                                    for d in (p / name).iterdir())
        for name in _POSE_FOLDERS) and (
        any((p / c).is_file() for c in _CONFIGS) or _calibration_folder(p) is not None)


def _last_number(name: str) -> tuple[int, str]:
    numbers = re.findall(r"\d+", name)
    return (int(numbers[-1]) if numbers else -1, name)


def _configs(folder: Path) -> list[tuple[Path, dict[str, Any]]]:
    out = []
    for level in [folder, *list(folder.parents)[:_LEVELS]]:
        for name in _CONFIGS:
            path = level / name
            if path.is_file():
                with reading(path, "Pose2Sim Config.toml"):
                    out.append((path, tomllib.loads(path.read_bytes().decode("utf-8"))))
    return out


def _setting(configs: list[tuple[Path, dict[str, Any]]], table: str, key: str
             ) -> tuple[Any, Path | None]:
    """The nearest Config's ``[table] key`` and the file it is in."""
    for path, doc in configs:
        section = doc.get(table)
        if isinstance(section, dict) and key in section:
            return section[key], path
    return None, None


def _calibration_folder(folder: Path, named: Any = None) -> Path | None:
    for level in [folder, *list(folder.parents)[:_LEVELS]]:
        if not level.is_dir():
            continue
        if isinstance(named, str) and named and (level / named).is_dir():
            return level / named
        found = sorted(d for d in level.iterdir() if d.is_dir() and "calib" in d.name.lower())
        if found:
            return found[0]
    return None


def _calibration(folder: Path, named: Any, binning: Any, where: Path | None,
                 field: str) -> tuple[Path, CameraRig]:
    calib = _calibration_folder(folder, named)
    if calib is None:
        raise InvalidInput("no calibration folder (a folder named like 'calibration') in the "
                           "trial or the two levels above", source=folder, field="calibration")
    tomls = sorted(calib.glob("*.toml"), key=lambda p: (p.stat().st_mtime, p.name))
    if tomls:
        return tomls[-1], read_calibration_toml(tomls[-1])
    qca = sorted(calib.glob("*.qca.txt"))
    if qca:
        b = 1 if binning is None else binning
        if isinstance(b, bool) or not isinstance(b, int) or b < 1:
            raise InvalidInput(f"expected a whole number ≥ 1, got {binning!r}", source=where,
                               field=field)
        return qca[0], read_qualisys_calibration(qca[0], binning_factor=b)
    raise InvalidInput("no calibration file (*.toml, or a Qualisys *.qca.txt) in it",
                       source=calib, field="calibration")


def _pose_folders(folder: Path, rig: CameraRig, named: Any) -> tuple[tuple[Path, ...], str]:
    names = ((named,) if isinstance(named, str) and named else ()) + _POSE_FOLDERS
    pose = next((folder / n for n in names if (folder / n).is_dir()), None)
    if pose is None:
        raise InvalidInput("no pose/ folder (the 2D keypoints, one *_json folder per "
                           "camera)", source=folder, field="pose")
    dirs = sorted((d for d in pose.iterdir() if d.is_dir() and "json" in d.name.lower()),
                  key=lambda d: _last_number(d.name))
    if not dirs:
        raise InvalidInput("no *_json folder of keypoints", source=pose, field="pose")
    stems = {re.sub(r"_?json$", "", d.name, flags=re.IGNORECASE).lower(): d for d in dirs}
    if all(n.lower() in stems for n in rig.names):
        return tuple(stems[n.lower()] for n in rig.names), "name"
    if len(dirs) != len(rig):
        raise InvalidInput(f"{len(dirs)} keypoint folders ({', '.join(d.name for d in dirs)}) "
                           f"but {len(rig)} cameras in the calibration "
                           f"({', '.join(rig.names)})", source=pose, field="pose")
    return tuple(dirs), "order"


def _rate(folder: Path, value: Any, where: Path | None, extension: Any) -> float | None:
    if isinstance(value, int | float) and not isinstance(value, bool):
        if value <= 0:
            raise InvalidInput(f"expected a positive frame rate, got {value!r}", source=where,
                               field="project.frame_rate")
        return float(value)
    if value not in (None, "auto"):
        raise InvalidInput(f"expected a number or 'auto', got {value!r}", source=where,
                           field="project.frame_rate")
    suffixes = (f".{str(extension).lstrip('.').lower()}",) if extension else _VIDEO_SUFFIXES
    videos = sorted(p for p in (folder / "videos").glob("*")
                    if p.suffix.lower() in suffixes) if (folder / "videos").is_dir() else []
    if not videos:
        return None
    from gaitscope.io.video import video_info  # OpenCV: on use

    rate = video_info(videos[0]).rate_hz
    return float(rate) if rate == rate and rate > 0 else None


def read_pose2sim_project(folder: str | os.PathLike[str], *, rig: CameraRig | None = None
                          ) -> Pose2SimProject:
    """Read a Pose2Sim trial folder's settings and paths (module notes).

    ``rig``: a calibration given instead of the project's (its cameras are then the
    ones the pose folders are matched to, and the project's calibration is not read:
    ``calibration`` is None).

    Raises
    ------
    InvalidInput
        Naming the file and field: a Config.toml that is not TOML or names a pose model
        gaitscope does not know (``pose.pose_model``), a bad ``project.frame_rate``, no
        calibration folder or file, no ``pose/`` folder, or pose folders that do not
        match the calibration's cameras.
    """
    root = Path(folder)
    if not root.is_dir():
        raise InvalidInput("not a folder" if root.exists() else "folder does not exist",
                           source=root, field="project")
    configs = _configs(root)
    model, model_src = _setting(configs, "pose", "pose_model")
    table = "pose"
    if model is None:                                   # before Pose2Sim 0.5
        (model, model_src), table = _setting(configs, "pose-2d", "pose_model"), "pose-2d"
    key = None
    if model is not None:
        try:
            key = pose_model_key(str(model))
        except InvalidInput as exc:
            raise InvalidInput(exc.message, source=model_src,
                               field=f"{table}.pose_model") from None
    rate, rate_src = _setting(configs, "project", "frame_rate")
    extension, _ = _setting(configs, "pose", "vid_img_extension")
    convert, convert_src = _setting(configs, "calibration", "convert")
    binning, binning_field = None, "calibration.convert.qualisys.binning_factor"
    if isinstance(convert, dict) and isinstance(convert.get("qualisys"), dict):
        binning = convert["qualisys"].get("binning_factor")
    else:                                               # before Pose2Sim 0.5
        qca, convert_src = _setting(configs, "calibration", "qca")
        if isinstance(qca, dict):
            binning, binning_field = qca.get("binning_factor"), "calibration.qca.binning_factor"
    calibration = None
    if rig is None:
        calibration, rig = _calibration(root, _setting(configs, "project",
                                                       "calib_folder_name")[0],
                                        binning, convert_src, binning_field)
    keypoints, how = _pose_folders(root, rig,
                                   _setting(configs, "project", "pose_folder_name")[0])
    return Pose2SimProject(root, tuple(p for p, _ in configs), key,
                           _rate(root, rate, rate_src, extension), calibration, rig, keypoints,
                           how)
