"""Camera calibration TOML files in the Pose2Sim / anipose layout.

One table per camera, in file order, plus an optional ``[metadata]`` table::

    [cam_01]
    name = "cam_01"
    size = [1920.0, 1080.0]                 # (width, height) pixels
    matrix = [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]
    distortions = [k1, k2, p1, p2]          # 4 (Pose2Sim) or 5 (anipose: + k3)
    rotation = [rx, ry, rz]                 # Rodrigues vector, world → camera
    translation = [tx, ty, tz]              # world → camera; Pose2Sim: metres
    fisheye = false                         # Pose2Sim only; anipose omits it

    [metadata]
    adjusted = false
    error = 0.0

Pose2Sim writes ``translation`` in metres; anipose in the unit of its calibration
board (often millimetres), hence ``length_unit``.  Both tools read the same layout
with the (older) ``toml`` package; Pose2Sim keeps the file's table order, anipose
sorts the table names, so :func:`write_calibration_toml` zero-pads them
(``cam_01`` … ``cam_12``) to make both orders agree.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from typing import Any

import numpy as np

from gaitscope.data import Camera, CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_path, existing_file, length_scale, reading

__all__ = ["read_calibration_toml", "read_calibration_metadata", "write_calibration_toml"]

_FMT = "calibration TOML"
# Camera field → the TOML key it comes from, to name the right key in errors.
_KEY_OF = {"name": "name", "size": "size", "K": "matrix", "dist": "distortions",
           "R": "rotation", "rotation": "rotation", "t": "translation"}


def _numbers(table: Mapping[str, Any], key: str, where: str, shape: tuple[int, ...]
             ) -> np.ndarray:
    """``table[key]`` as a float array of ``shape``; ``InvalidInput`` naming ``[where].key``."""
    field = f"[{where}].{key}"
    if key not in table:
        raise InvalidInput("missing", field=field)
    value = table[key]

    def check(v: Any) -> None:
        if isinstance(v, list):
            for item in v:
                check(item)
        elif isinstance(v, bool) or not isinstance(v, int | float):
            raise InvalidInput(f"expected numbers, found {type(v).__name__} {v!r}", field=field)

    check(value)
    try:
        arr = np.array(value, dtype=float)
    except (ValueError, OverflowError):
        raise InvalidInput("rows of unequal length", field=field) from None
    if arr.shape != shape:
        raise InvalidInput(f"expected shape {list(shape)}, got {list(arr.shape)}", field=field)
    if not np.isfinite(arr).all():
        raise InvalidInput("must be finite", field=field)
    return arr


def _camera(key: str, table: Any, scale: float) -> Camera:
    """One ``[key]`` table → :class:`Camera` (translation scaled to metres by ``scale``)."""
    if not isinstance(table, dict):
        raise InvalidInput(f"expected a camera table, got {type(table).__name__}", field=key)
    name = table.get("name")
    if name is None:
        raise InvalidInput("missing", field=f"[{key}].name")
    if not isinstance(name, str) or not name:
        raise InvalidInput(f"expected a non-empty string, got {name!r}", field=f"[{key}].name")
    fisheye = table.get("fisheye", False)
    if not isinstance(fisheye, bool):
        raise InvalidInput(f"expected true or false, got {fisheye!r}", field=f"[{key}].fisheye")
    if fisheye:
        raise InvalidInput("fisheye cameras are not supported (gaitscope models a pinhole "
                           "camera with Brown–Conrady distortion); recalibrate without the "
                           "fisheye model", field=f"[{key}].fisheye")
    matrix = table.get("matrix")
    if isinstance(matrix, list) and matrix and isinstance(matrix[0], list) and matrix[0] \
            and isinstance(matrix[0][0], list):
        raise InvalidInput("one matrix per frame (moving or zooming camera) is not supported",
                           field=f"[{key}].matrix")
    size = _numbers(table, "size", key, (2,))
    K = _numbers(table, "matrix", key, (3, 3))
    d = table.get("distortions")
    if isinstance(d, list) and len(d) not in (4, 5):
        raise InvalidInput(f"expected 4 (k1, k2, p1, p2) or 5 (… k3) values, got {len(d)}",
                           field=f"[{key}].distortions")
    dist = _numbers(table, "distortions", key, (len(d) if isinstance(d, list) else 4,))
    rvec = _numbers(table, "rotation", key, (3,))
    with np.errstate(over="ignore"):  # an overflow to inf is refused by Camera
        t = _numbers(table, "translation", key, (3,)) * scale
    if np.abs(rvec).max() > 1e6:  # beyond any rotation angle; OpenCV would lose precision
        raise InvalidInput(f"not a rotation vector: {rvec.tolist()}", field=f"[{key}].rotation")
    try:
        return Camera.from_rvec(name, (float(size[0]), float(size[1])), K, dist, rvec, t)
    except InvalidInput as exc:  # name the TOML key, not the Camera attribute
        raise InvalidInput(exc.message, field=f"[{key}].{_KEY_OF.get(exc.field, exc.field)}"
                           ) from None


def _array(values: list) -> str:
    """A TOML array on one line, as Pose2Sim writes it; floats as their repr."""
    return "[" + ", ".join(_array(v) if isinstance(v, list) else repr(float(v))
                           for v in values) + "]"


def _load(path: str | os.PathLike[str]) -> dict[str, Any]:
    p = existing_file(path, what="calibration TOML file")
    return tomllib.loads(p.read_bytes().decode("utf-8"))


def read_calibration_toml(path: str | os.PathLike[str], *, length_unit: str = "m"
                          ) -> CameraRig:
    """Read a Pose2Sim / anipose calibration TOML file.

    Parameters
    ----------
    path
        The ``.toml`` file.
    length_unit
        Unit of ``translation`` in the file: ``"m"`` for Pose2Sim, the calibration
        board's unit (often ``"mm"``) for anipose.

    Returns
    -------
    CameraRig
        One camera per table, in file order (``[metadata]`` is not a camera), with
        ``t`` in metres.

    Raises
    ------
    InvalidInput
        Not TOML, no camera table, a missing or malformed field (named like
        ``[cam_01].matrix``), a fisheye camera, or per-frame (moving camera) matrices.
    """
    with reading(path, _FMT):
        scale = length_scale(length_unit, source=path, field="length_unit")
        doc = _load(path)
        cameras = [_camera(key, table, scale) for key, table in doc.items() if key != "metadata"]
        if not cameras:
            raise InvalidInput("no camera table (expected [cam_01], [cam_02] …)")
        return CameraRig(tuple(cameras))


def read_calibration_metadata(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``[metadata]`` table of a calibration TOML file (``{}`` if absent).

    Pose2Sim and anipose store ``adjusted`` (bool: bundle-adjusted) and ``error``
    (reprojection error, pixels) there.
    """
    with reading(path, _FMT):
        meta = _load(path).get("metadata", {})
        if not isinstance(meta, dict):
            raise InvalidInput(f"expected a table, got {type(meta).__name__}", field="metadata")
        return meta


def write_calibration_toml(path: str | os.PathLike[str], rig: CameraRig, *,
                           length_unit: str = "m",
                           metadata: Mapping[str, Any] | None = None) -> None:
    """Write ``rig`` as a Pose2Sim / anipose calibration TOML file (atomically).

    Tables are named ``cam_01``, ``cam_02`` … (zero-padded so that anipose, which
    sorts table names, keeps the rig order); each camera's own name goes in
    ``name``.  ``distortions`` has 4 values when ``k3 = 0`` (as Pose2Sim writes) and
    5 otherwise (OpenCV, Pose2Sim and anipose all read 5).  Floats are written as
    their shortest round-trip repr, so reading the file back gives the same ``K``,
    ``dist`` and ``t`` bit for bit (``length_unit="m"``) and ``R`` to ~1e-16 (it is
    stored as a Rodrigues vector).

    Parameters
    ----------
    path
        Output ``.toml`` file.
    rig
        The cameras.
    length_unit
        Unit to write ``translation`` in (``"m"`` for Pose2Sim).
    metadata
        The ``[metadata]`` table; default ``{adjusted = false, error = 0.0}`` as
        Pose2Sim writes.  Values must be TOML-serialisable.
    """
    import tomli_w

    scale = length_scale(length_unit, source=path, field="length_unit")
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected a CameraRig, got {type(rig).__name__}", source=path,
                           field="rig")
    if metadata is None:
        metadata = {"adjusted": False, "error": 0.0}
    if not isinstance(metadata, Mapping):
        raise InvalidInput(f"expected a mapping, got {type(metadata).__name__}", source=path,
                           field="metadata")
    width = max(2, len(str(len(rig))))
    lines: list[str] = []
    for i, cam in enumerate(rig, start=1):
        dist = cam.dist if cam.dist[4] != 0 else cam.dist[:4]
        t = cam.t if scale == 1.0 else cam.t / scale
        lines += [f"[cam_{i:0{width}d}]",
                  tomli_w.dumps({"name": cam.name}).rstrip("\n"),
                  f"size = {_array([float(cam.size[0]), float(cam.size[1])])}",
                  f"matrix = {_array(cam.K.tolist())}",
                  f"distortions = {_array(dist.tolist())}",
                  f"rotation = {_array(cam.rvec.tolist())}",
                  f"translation = {_array(t.tolist())}",
                  "fisheye = false", ""]
    try:
        text = "\n".join(lines) + "\n" + tomli_w.dumps({"metadata": dict(metadata)})
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"not TOML-serialisable ({exc})", source=path,
                           field="metadata") from None
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
