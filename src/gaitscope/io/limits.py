"""Sizes a real laboratory never reaches: files that declare more are refused before
anything is decoded.

A few bytes can declare gigabytes: a PNG header of 20000 × 20000 pixels, an archive
member whose array header says 10⁹ elements, a JSON frame listing a million people.
Each reader checks what a file declares against these limits first and refuses it in
one line naming the file, so that a hostile or damaged file costs milliseconds, not
gigabytes.  The limits are module attributes: raise one (``gaitscope.io.limits.
MAX_IMAGE_PIXELS = …``) for data beyond them.

- :data:`MAX_IMAGE_PIXELS` — 40 million pixels: an 8K frame is 33 M, a depth camera
  about 1 M; decoded as metres (8 bytes a pixel) it is 320 MB;
- :data:`MAX_ARRAY_BYTES` — 400 MB per array of an ``.npz`` archive: four cameras ×
  10 minutes at 60 fps × 133 keypoints × 2 coordinates is 0.15 GB;
- :data:`MAX_PEOPLE_PER_FRAME` — 100 people in one camera frame;
- :data:`MAX_JSON_BYTES` — 20 MB for one frame's JSON file (100 whole-body people take
  about 0.5 MB).
"""

from __future__ import annotations

import io as _io
import os
import struct
import warnings
import zipfile
from pathlib import Path

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["MAX_IMAGE_PIXELS", "MAX_ARRAY_BYTES", "MAX_PEOPLE_PER_FRAME", "MAX_JSON_BYTES",
           "check_image_bytes", "check_npz", "check_file_size"]

MAX_IMAGE_PIXELS = 40_000_000
MAX_ARRAY_BYTES = 400 * 2**20
MAX_PEOPLE_PER_FRAME = 100
MAX_JSON_BYTES = 20 * 2**20

_RAISE = "raise gaitscope.io.limits.{} for larger"


def _image_size(data: bytes) -> tuple[int, int] | None:
    """``(width, height)`` an image's header declares, without decoding it; ``None``
    when the header is not one Pillow knows (OpenCV then judges the file)."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR" and len(data) >= 24:
        return struct.unpack(">II", data[16:24])
    try:
        from PIL import Image

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with Image.open(_io.BytesIO(data)) as img:
                return img.size
    except Exception as exc:  # noqa: BLE001 - a header Pillow cannot read: not ours to judge
        if type(exc).__name__ == "DecompressionBombError":    # Pillow's own: > 179 M
            return (-1, -1)
        return None


def check_image_bytes(data: bytes, source: str | os.PathLike[str]) -> None:
    """Refuse an image whose header declares more than :data:`MAX_IMAGE_PIXELS`."""
    size = _image_size(data)
    if size == (-1, -1):
        raise InvalidInput(f"declares more than 179 million pixels, more than a camera gives "
                           f"({_RAISE.format('MAX_IMAGE_PIXELS')})", source=source,
                           field="size")
    if size is not None and size[0] * size[1] > MAX_IMAGE_PIXELS:
        raise InvalidInput(f"declares {size[0]} × {size[1]} pixels, more than a camera gives "
                           f"({MAX_IMAGE_PIXELS / 1e6:g} M; "
                           f"{_RAISE.format('MAX_IMAGE_PIXELS')})", source=source,
                           field="size")


def check_npz(path: str | os.PathLike[str]) -> None:
    """Refuse an ``.npz`` archive with an array larger than :data:`MAX_ARRAY_BYTES`, from
    each member's ``.npy`` header (shape and type), before any array is read."""
    p = Path(path)
    try:
        with zipfile.ZipFile(p) as z:
            for info in z.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                with z.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                size = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
                if size > MAX_ARRAY_BYTES:
                    raise InvalidInput(
                        f"declares a {' × '.join(map(str, shape))} array of {dtype} "
                        f"({size / 2**30:.1f} GiB), more than a recording holds "
                        f"({MAX_ARRAY_BYTES / 2**20:g} MiB; "
                        f"{_RAISE.format('MAX_ARRAY_BYTES')})", source=p,
                        field=info.filename[:-4])
    except InvalidInput:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError):
        return                                 # the reader itself says what is wrong


def check_file_size(path: str | os.PathLike[str], limit: int, name: str) -> None:
    """Refuse a file larger than ``limit`` bytes (``name``: the limit's attribute)."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError:
        return
    if size > limit:
        raise InvalidInput(f"is {size / 2**20:.0f} MiB, more than such a file holds "
                           f"({limit / 2**20:g} MiB; {_RAISE.format(name)})", source=p,
                           field="size")
