"""A small, defensive reader of MATLAB MAT-file v5 (v6, v7) numeric variables.

``scipy.io.loadmat`` crashes the interpreter (segfault) on some corrupted files (its
Cython reader trusts the element types), and a gaitscope reader must only ever raise
:class:`~gaitscope.errors.InvalidInput`.  This reader handles real numeric arrays,
compressed or not, and bounds how far a compressed variable may expand.  Writing is
left to ``scipy.io.savemat``, which is safe.
"""

from __future__ import annotations

import math
import struct
import zlib

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["read_mat5"]

_MI = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8",
       13: "u8"}
_INFLATE_MAX = 1 << 24  # bytes one compressed variable may expand to


def _elements(buf: bytes, order: str, pad: bool):
    """``(type, payload)`` of each data element in ``buf`` (small elements included)."""
    off = 0
    while off < len(buf):
        if len(buf) - off < 8:
            raise InvalidInput("truncated data element")
        (word,) = struct.unpack_from(order + "I", buf, off)
        if word >> 16:  # small data element: type and size in one word, data in 4 bytes
            if word >> 16 > 4:
                raise InvalidInput("corrupt small data element")
            yield word & 0xFFFF, buf[off + 4:off + 4 + (word >> 16)]
            off += 8
            continue
        n = struct.unpack_from(order + "I", buf, off + 4)[0]
        if off + 8 + n > len(buf):
            raise InvalidInput("truncated data element")
        yield word, buf[off + 8:off + 8 + n]
        off += 8 + n + ((-n) % 8 if pad else 0)


def _matrix(payload: bytes, order: str, want: frozenset[str]
            ) -> tuple[str, np.ndarray | None]:
    """Name and (if wanted) flattened values of one miMATRIX element."""
    sub = _elements(payload, order, pad=True)
    try:
        (t_flags, flags), (t_dims, dims), (t_name, name) = next(sub), next(sub), next(sub)
    except StopIteration:
        raise InvalidInput("truncated array header") from None
    if t_flags != 6 or len(flags) != 8 or t_dims != 5 or len(dims) % 4 or t_name not in (1, 2):
        raise InvalidInput("corrupt array header")
    label = name.decode("latin-1")
    if label not in want:
        return label, None
    word = struct.unpack(order + "I", flags[:4])[0]
    if not 6 <= word & 0xFF <= 15 or word & 0x800:
        raise InvalidInput("expected a real numeric array", field=label)
    t_real, real = next(sub, (0, b""))
    if t_real not in _MI or len(real) % np.dtype(_MI[t_real]).itemsize:
        raise InvalidInput("corrupt numeric data", field=label)
    values = np.frombuffer(real, dtype=order + _MI[t_real]).astype(float)
    if values.size != math.prod(struct.unpack(f"{order}{len(dims) // 4}i", dims)):
        raise InvalidInput("data size does not match the array dimensions", field=label)
    return label, values


def read_mat5(data: bytes, want: frozenset[str]) -> dict[str, np.ndarray]:
    """Real numeric variables named in ``want`` of a MAT-file v5 (v6, v7) image."""
    if data[:4] == b"\x89HDF" or data[:19] == b"MATLAB 7.3 MAT-file":
        raise InvalidInput("MATLAB v7.3 (HDF5) .mat files are not supported; save with "
                           "save(..., '-v7')")
    if len(data) < 128 or data[126:128] not in (b"IM", b"MI") or data[:6] != b"MATLAB":
        raise InvalidInput("not a MATLAB 5/7 .mat file (no 'MATLAB' header)")
    order = "<" if data[126:128] == b"IM" else ">"
    out: dict[str, np.ndarray] = {}
    for kind, payload in _elements(data[128:], order, pad=False):
        if kind == 15:  # miCOMPRESSED: one zlib-compressed miMATRIX element
            inflate = zlib.decompressobj()
            try:
                payload = inflate.decompress(payload, _INFLATE_MAX)
            except zlib.error as exc:
                raise InvalidInput(f"corrupt compressed variable ({exc})") from None
            if len(payload) < 8:
                raise InvalidInput("corrupt compressed variable")
            kind, n = struct.unpack_from(order + "II", payload)
            if inflate.eof and not inflate.unconsumed_tail and len(payload) != 8 + n:
                raise InvalidInput("corrupt compressed variable")
            # A variable larger than _INFLATE_MAX is cut short: its header still names it,
            # and reading its values (only if wanted) fails as truncated.
            payload = payload[8:8 + n]
        if kind == 14:
            label, values = _matrix(payload, order, want)
            if values is not None:
                out[label] = values
    return out
