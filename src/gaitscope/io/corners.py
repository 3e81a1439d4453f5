"""The walkway frame's corners in the camera image (seed 000): a small JSON file.

``{"a": [u, v], "b": [u, v], "c": [u, v], "d": [u, v]}`` — the frame corners a', b',
c', d' in pixels, as a user clicks them on one image of the camera facing the walkway.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.io.files import atomic_text

__all__ = ["read_frame_corners", "write_frame_corners", "CORNER_NAMES"]

CORNER_NAMES = ("a", "b", "c", "d")
"""The keys, in order."""


def read_frame_corners(path: str | os.PathLike[str]) -> np.ndarray:
    """The corners a', b', c', d' as ``(4, 2)`` pixels.

    Raises
    ------
    InvalidInput
        Naming the file when it is unreadable, lacks a corner or holds a non-finite one.
    """
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        px = np.array([doc[k] for k in CORNER_NAMES], dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInput(f"expected corners a, b, c, d as [u, v] ({exc})", source=path,
                           field="corners") from None
    if px.shape != (4, 2) or not np.isfinite(px).all():
        raise InvalidInput(f"expected corners a, b, c, d as finite [u, v], got shape "
                           f"{px.shape}", source=path, field="corners")
    return px


def write_frame_corners(path: str | os.PathLike[str], corners_px: np.ndarray) -> Path:
    """Write ``(4, 2)`` pixels as the corners file, atomically."""
    px = np.asarray(corners_px, dtype=float)
    if px.shape != (4, 2) or not np.isfinite(px).all():
        raise InvalidInput(f"expected (4, 2) finite pixels, got {px.shape}", source=path,
                           field="corners")
    doc = {name: px[i].tolist() for i, name in enumerate(CORNER_NAMES)}
    return atomic_text(path, json.dumps(doc, indent=1))
