"""gaitscope's multi-camera 2D track file (``.npz``).

One NumPy ``.npz`` archive holds every camera's 2D tracks of a recording:

========================  ==========================================================
key                       content
========================  ==========================================================
``xy``                    ``(cameras, frames, points, 2)`` float pixels, NaN = unseen
``names``                 ``(points,)`` point names
``rate_hz``               scalar frame rate (every camera)
``camera_names``          ``(cameras,)`` (optional; default ``cam0``, ``cam1`` …)
``confidence``            ``(cameras, frames, points)`` (optional; default 1 where seen)
``t0_s``                  scalar time of the first frame (optional; default 0)
========================  ==========================================================

Other keys are ignored (the digital twin stores its truth beside the tracks).  Frame
``k`` of every camera is at ``t0_s + k / rate_hz`` on that camera's own clock.
"""

from __future__ import annotations

import os

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_path, existing_file, reading
from gaitscope.io.limits import check_npz

__all__ = ["read_tracks", "write_tracks"]

_FMT = "gaitscope 2D tracks (.npz)"


def _names(value: np.ndarray, field: str, path: os.PathLike[str] | str) -> tuple[str, ...]:
    if value.dtype.kind not in "US" or value.ndim != 1:
        raise InvalidInput(f"expected a 1-D array of names, got {value.dtype} {value.shape}",
                           source=path, field=field)
    return tuple(str(v) for v in value)


def read_tracks(path: str | os.PathLike[str]) -> Keypoints2D:
    """Read a track file (layout in the module docstring).

    Returns
    -------
    Keypoints2D
        ``(cameras, frames, points, 2)`` pixels.

    Raises
    ------
    InvalidInput
        Naming the file and the key: not an archive, a missing or malformed key.
    """
    path = existing_file(path)
    check_npz(path)
    with reading(path, _FMT):
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        for key in ("xy", "names", "rate_hz"):
            if key not in data:
                raise InvalidInput("missing", source=path, field=key)
        xy = np.asarray(data["xy"])
        if xy.dtype.kind not in "fiu" or xy.ndim != 4 or xy.shape[-1] != 2:
            raise InvalidInput(f"expected numbers (cameras, frames, points, 2), got "
                               f"{xy.dtype} {xy.shape}", source=path, field="xy")
        xy = xy.astype(float)
        names = _names(np.asarray(data["names"]), "names", path)
        rate = np.asarray(data["rate_hz"])
        if rate.size != 1 or rate.dtype.kind not in "fiu" or not float(rate) > 0 \
                or not np.isfinite(float(rate)):
            raise InvalidInput(f"expected one finite number > 0, got {rate!r}", source=path,
                               field="rate_hz")
        cams = _names(np.asarray(data["camera_names"]), "camera_names", path) \
            if "camera_names" in data else tuple(f"cam{i}" for i in range(xy.shape[0]))
        if "confidence" in data:
            conf = np.asarray(data["confidence"], dtype=float)
        else:
            conf = np.where(np.isfinite(xy).all(axis=-1), 1.0, np.nan)
        t0 = float(np.asarray(data.get("t0_s", 0.0)))
        return Keypoints2D(xy, conf, names, float(rate), cams, t0_s=t0)


def write_tracks(path: str | os.PathLike[str], keypoints: Keypoints2D, **extra: np.ndarray
                 ) -> None:
    """Write ``keypoints`` (and ``extra`` arrays, e.g. truth) as a track file, atomically."""
    if not isinstance(keypoints, Keypoints2D):
        raise InvalidInput(f"expected Keypoints2D, got {type(keypoints).__name__}",
                           source=path, field="keypoints")
    clash = {"xy", "names", "rate_hz", "camera_names", "confidence", "t0_s"} & set(extra)
    if clash:
        raise InvalidInput(f"extra arrays may not reuse the keys {sorted(clash)}",
                           source=path, field="extra")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, xy=keypoints.xy, names=np.array(keypoints.names),
                                rate_hz=np.array(keypoints.rate_hz),
                                camera_names=np.array(keypoints.camera_names),
                                confidence=keypoints.confidence,
                                t0_s=np.array(keypoints.t0_s), **extra)
