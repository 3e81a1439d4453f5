"""Pure-Python check of a C3D file's layout, run before any native code sees it.

The layout follows the C3D User Guide (C3D.ORG, "The C3D File Format", chapters 2–3):

* The file is a sequence of 512-byte blocks.  Block 1 is the **header**, 256 16-bit
  words.  Byte 1 is the block number of the parameter section (normally 2), byte 2
  the key ``0x50``.  Word 2: number of 3D points per frame; word 3: analog
  measurements per frame (channels × samples per frame); words 4–5: first and last
  frame, 1-based; word 6: maximum interpolation gap; words 7–8: point scale factor
  (float; negative means the 3D data are floats); word 9: first block of the data
  section; word 10: analog samples per 3D frame; words 11–12: 3D frame rate (float).
* The **parameter section** starts with 4 bytes: two reserved, the number of
  parameter blocks, and the processor type (84 Intel, 85 DEC, 86 MIPS/SGI), which
  fixes the byte order and float format of the whole file.  Then come group and
  parameter records: name length (signed byte, negative = locked), group id
  (signed byte, negative for a group, positive for a parameter of that group), the
  name, a signed 16-bit offset from itself to the next record (0 = last record);
  a group then has a description; a parameter has a type (-1 char, 1 byte, 2 int16,
  4 float), a dimension count (≤ 7), the dimensions, the values in column-major
  order and a description.
* The **data section** holds, per frame, ``points × 4`` values (x, y, z, residual
  word) then ``analog measurements`` values, each 4 bytes (float) or 2 bytes (int16).

:func:`scan` checks all of this in Python and raises :class:`InvalidInput` naming the
header word or parameter that is wrong, so a malformed file never reaches ezc3d.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from typing import BinaryIO

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["C3DLayout", "RawParameter", "read_head", "scan"]

BLOCK = 512
PROCESSORS = {84: "intel", 85: "dec", 86: "mips"}
_TYPES = {-1: 1, 1: 1, 2: 2, 4: 4}  # C3D type code -> bytes per element


@dataclass(frozen=True)
class RawParameter:
    """One parameter as stored: type code, dimensions and decoded values.

    ``value`` is a list of strings for char parameters (the first dimension is the
    string length), else an array of shape ``dims`` (column-major, as stored).
    """

    type: int
    dims: tuple[int, ...]
    value: object


@dataclass(frozen=True)
class C3DLayout:
    """What the header and parameter section declare (header frames 1-based).

    ``parameters`` holds the last record of each ``GROUP:NAME`` (names upper-cased),
    as ezc3d does; ``repeated`` every record of a parameter the file holds more than
    once, in file order (Vicon Nexus 1.4 repeats its ``PROCESSING`` parameters).
    """

    processor: str
    parameter_block: int
    n_parameter_blocks: int
    n_points: int
    n_analog_measurements: int
    analog_per_frame: int
    first_frame: int
    last_frame: int
    n_frames: int
    scale: float
    data_start: int
    rate_hz: float
    parameters: dict[str, dict[str, RawParameter]] = field(default_factory=dict)
    repeated: dict[str, dict[str, list[RawParameter]]] = field(default_factory=dict)

    @property
    def n_analog_channels(self) -> int:
        return self.n_analog_measurements // self.analog_per_frame if self.analog_per_frame else 0

    def get(self, group: str, name: str) -> RawParameter | None:
        return self.parameters.get(group, {}).get(name)


class _Decoder:
    """Integers and floats in the byte order and float format of one processor type."""

    def __init__(self, processor: str) -> None:
        self.processor = processor
        self.endian = ">" if processor == "mips" else "<"

    def u16(self, data: bytes, pos: int) -> int:
        return struct.unpack_from(self.endian + "H", data, pos)[0]

    def i16(self, data: bytes, pos: int) -> int:
        return struct.unpack_from(self.endian + "h", data, pos)[0]

    def floats(self, raw: bytes) -> np.ndarray:
        if self.processor == "dec":  # VAX F: swap 16-bit halves, exponent bias 2 higher
            b = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 4)[:, [2, 3, 0, 1]]
            return np.frombuffer(b.tobytes(), dtype="<f4").astype(np.float64) / 4.0
        return np.frombuffer(raw, dtype=self.endian + "f4").astype(np.float64)

    def f32(self, data: bytes, pos: int) -> float:
        return float(self.floats(data[pos:pos + 4])[0])

    def ints(self, raw: bytes) -> np.ndarray:
        return np.frombuffer(raw, dtype=self.endian + "i2").astype(np.int64)


def _fail(message: str, field: str) -> InvalidInput:
    return InvalidInput(message, field=field)


def read_head(f: BinaryIO) -> bytes:
    """The header and parameter section of an open C3D file (no data section)."""
    head = f.read(BLOCK)
    if len(head) == BLOCK and head[0] >= 2:
        poff = (head[0] - 1) * BLOCK
        head += f.read(poff + 4 - len(head))
        if len(head) == poff + 4:
            head += f.read(max(head[poff + 2] * BLOCK - 4, 0))
    return head


def scan(data: bytes, size: int | None = None) -> C3DLayout:
    """Check the header and parameter section of a C3D file.

    Parameters
    ----------
    data
        The file, or at least its header and parameter section (:func:`read_head`).
    size
        Length of the whole file in bytes (default ``len(data)``).

    Returns
    -------
    C3DLayout
        The declared counts, frame range, rate and every parameter, decoded.

    Raises
    ------
    InvalidInput
        With ``field`` naming the header word (``"header:last_frame"``) or the
        parameter (``"POINT:RATE"``) that is wrong.
    """
    size = len(data) if size is None else size
    if len(data) < BLOCK:
        raise _fail(f"file has {size} bytes, shorter than the 512-byte C3D header", "header")
    if data[1] != 0x50:
        raise _fail(f"byte 2 must be the C3D key 0x50, got 0x{data[1]:02x} (not a C3D file)",
                    "header:key")
    pblock = data[0]
    if pblock < 2:
        raise _fail(f"parameter section must start at block ≥ 2, got {pblock}",
                    "header:parameter_block")
    poff = (pblock - 1) * BLOCK
    if poff + 4 > len(data):
        raise _fail(f"parameter section at block {pblock} lies beyond the end of the file "
                    f"({size} bytes)", "header:parameter_block")
    n_blocks = data[poff + 2]
    proc_code = data[poff + 3]
    if proc_code not in PROCESSORS:
        raise _fail(f"processor type must be 84 (Intel), 85 (DEC) or 86 (MIPS), got {proc_code}",
                    "parameters:processor_type")
    if n_blocks < 1:
        raise _fail("parameter section declares 0 blocks", "parameters:n_blocks")
    dec = _Decoder(PROCESSORS[proc_code])

    n_points = dec.u16(data, 2)
    n_analog = dec.u16(data, 4)
    first = dec.u16(data, 6)
    last = dec.u16(data, 8)
    scale = dec.f32(data, 12)
    data_start = dec.u16(data, 16)
    per_frame = dec.u16(data, 18)
    rate = dec.f32(data, 20)

    params, repeated = _parameters(data, poff, n_blocks, dec)

    if not math.isfinite(scale) or scale == 0:
        raise _fail(f"point scale factor must be finite and non-zero, got {scale!r}",
                    "header:scale_factor")
    if n_analog and (per_frame == 0 or n_analog % per_frame):
        raise _fail(f"{n_analog} analog measurements per frame is not a multiple of "
                    f"{per_frame} samples per frame", "header:analog_samples_per_frame")
    if (n_points or n_analog) and not (math.isfinite(rate) and rate > 0):
        raise _fail(f"frame rate must be finite and > 0, got {rate!r}", "header:frame_rate")
    # ezc3d: a 0 first frame means the writer forgot the 1-based convention
    first0 = first - 1 if first else 0
    last0 = last - 1 if (last and first) else last
    if last == 0xFFFF:  # > 65535 frames: the count lives in POINT:FRAMES
        frames_param = params.get("POINT", {}).get("FRAMES")
        if frames_param is not None and np.size(frames_param.value) == 1:
            n = int(np.ravel(frames_param.value)[0])
            last0 = first0 + (n + 65536 if n < 0 else n) - 1
    if last0 < first0 and (n_points or n_analog):
        raise _fail(f"last frame {last} is before first frame {first}", "header:last_frame")
    n_frames = last0 - first0 + 1 if (n_points or n_analog) else 0
    end_params = pblock - 1 + n_blocks
    if (n_points or n_analog) and data_start <= end_params:
        raise _fail(f"data must start after the parameter section (block {end_params + 1} or "
                    f"later), got block {data_start}", "header:data_start")
    width = 4 if scale < 0 else 2
    need = (max(data_start, end_params + 1) - 1) * BLOCK + \
        n_frames * (4 * n_points + n_analog) * width
    if need > size:
        raise _fail(f"file has {size} bytes but the header declares {n_frames} frames of "
                    f"{n_points} points and {n_analog} analog values ending at byte {need} "
                    f"(truncated file?)", "data")

    layout = C3DLayout(PROCESSORS[proc_code], pblock, n_blocks, n_points, n_analog, per_frame,
                       first, last, n_frames, scale, data_start, rate, params, repeated)
    _check_parameters(layout)
    return layout


def _parameters(data: bytes, poff: int, n_blocks: int, dec: _Decoder) -> tuple[
        dict[str, dict[str, RawParameter]], dict[str, dict[str, list[RawParameter]]]]:
    """Walk the group and parameter records: the parameters, and every repeated one."""
    end = min(len(data), poff + n_blocks * BLOCK)
    if end < poff + n_blocks * BLOCK:
        raise _fail(f"parameter section declares {n_blocks} blocks but the file ends at byte "
                    f"{len(data)}", "parameters:n_blocks")
    pos = poff + 4
    groups: dict[int, str] = {}
    pending: list[tuple[int, str, RawParameter]] = []
    while pos + 2 <= end:
        name_len = abs(struct.unpack_from("b", data, pos)[0])
        gid = struct.unpack_from("b", data, pos + 1)[0]
        if name_len == 0 or gid == 0:
            break
        p = pos + 2
        if p + name_len + 2 > end:
            raise _fail(f"record at byte {pos} runs past the parameter section",
                        "parameters")
        name = data[p:p + name_len].decode("latin-1").strip().upper()
        p += name_len
        offset = dec.i16(data, p)
        nxt = p + offset if offset else end
        if offset and (offset < 2 or nxt > end):
            raise _fail(f"record {name!r} points to byte {nxt}, outside the parameter section "
                        f"(bytes {poff}–{end})", "parameters")
        p += 2
        if gid < 0:
            _description(data, p, nxt, name)
            if -gid in groups and groups[-gid] != name:
                raise _fail(f"group id {-gid} is used by both {groups[-gid]!r} and {name!r}",
                            "parameters")
            groups[-gid] = name
        else:
            pending.append((gid, name, _parameter(data, p, nxt, name, dec)))
        if not offset:
            break
        pos = nxt
    out: dict[str, dict[str, RawParameter]] = {g: {} for g in groups.values()}
    repeated: dict[str, dict[str, list[RawParameter]]] = {}
    for gid, name, param in pending:
        if gid not in groups:
            raise _fail(f"parameter {name!r} belongs to group id {gid}, which is not defined",
                        "parameters")
        group = out[groups[gid]]
        if name in group:  # Vicon repeats PROCESSING parameters; the last one counts,
            repeated.setdefault(groups[gid], {}).setdefault(name, [group[name]])
            repeated[groups[gid]][name].append(param)  # as for ezc3d
        group[name] = param
    return out, repeated


def _description(data: bytes, p: int, end: int, name: str) -> None:
    """The description (length byte + text) at ``p`` must end within its record."""
    if p + 1 > end or p + 1 + data[p] > end:
        raise _fail(f"the description of {name!r} runs past the end of its record",
                    "parameters")


def _parameter(data: bytes, p: int, end: int, name: str, dec: _Decoder) -> RawParameter:
    if p + 2 > end:
        raise _fail(f"parameter {name!r} is cut short", "parameters")
    ptype = struct.unpack_from("b", data, p)[0]
    if ptype not in _TYPES:
        raise _fail(f"parameter {name!r} has unknown data type {ptype} (expected -1, 1, 2 or 4)",
                    "parameters")
    ndim = data[p + 1]
    if ndim > 7:
        raise _fail(f"parameter {name!r} has {ndim} dimensions (at most 7)", "parameters")
    p += 2
    if p + ndim > end:
        raise _fail(f"parameter {name!r} is cut short", "parameters")
    dims = tuple(data[p:p + ndim])
    p += ndim
    nbytes = math.prod(dims) * _TYPES[ptype]
    if p + nbytes + 1 > end:
        raise _fail(f"parameter {name!r} declares {nbytes} bytes of values, more than its "
                    "record holds", "parameters")
    raw = data[p:p + nbytes]
    _description(data, p + nbytes, end, name)
    value: object
    if ptype == -1:
        if ndim <= 1:
            value = [raw.decode("latin-1").rstrip(" \x00")]
        else:
            n = dims[0]
            value = [raw[i:i + n].decode("latin-1").rstrip(" \x00")
                     for i in range(0, len(raw), n)] if n else [""] * math.prod(dims[1:])
    else:
        if ptype == 1:
            arr = np.frombuffer(raw, dtype=np.uint8).astype(np.int64)
        elif ptype == 2:
            arr = dec.ints(raw)
        else:
            arr = dec.floats(raw)
        value = arr.reshape(dims, order="F") if ndim else arr.reshape(())
    return RawParameter(ptype, dims, value)


def _scalar(layout: C3DLayout, group: str, name: str) -> float | None:
    p = layout.get(group, name)
    if p is None or p.type == -1 or np.size(p.value) == 0:
        return None
    return float(np.ravel(p.value)[0])


def _count(layout: C3DLayout, group: str, name: str) -> int:
    """Total entries of ``GROUP:NAME`` plus its continuations ``NAME2``, ``NAME3`` …"""
    total, i = 0, 1
    while (p := layout.get(group, name if i == 1 else f"{name}{i}")) is not None:
        total += len(p.value) if isinstance(p.value, list) else int(np.size(p.value))
        i += 1
    return total


# parameters ezc3d reads as numbers or as strings without checking their type
_NUMERIC = {"POINT": ("USED", "FRAMES", "DATA_START", "SCALE", "RATE"),
            "ANALOG": ("USED", "RATE", "GEN_SCALE", "SCALE", "OFFSET"),
            "FORCE_PLATFORM": ("USED", "TYPE", "ZERO", "CORNERS", "ORIGIN", "CHANNEL",
                               "CAL_MATRIX"),
            "ROTATION": ("USED", "DATA_START", "RATIO", "RATE"),
            "EVENT": ("USED", "TIMES")}
_TEXT = {"POINT": ("LABELS", "UNITS"), "ANALOG": ("LABELS", "UNITS"), "EVENT": ("LABELS",)}


def _check_parameters(layout: C3DLayout) -> None:
    """Consistency of the parameters a reader relies on with the header."""
    for group, names in _NUMERIC.items():
        for name in names:
            p = layout.get(group, name)
            if p is not None and p.type == -1:
                raise _fail("must be numeric, got a character parameter", f"{group}:{name}")
    for group, names in _TEXT.items():
        for name in names:
            p = layout.get(group, name)
            if p is not None and p.type != -1:
                raise _fail(f"must be characters, got data type {p.type}", f"{group}:{name}")
    rate = _scalar(layout, "POINT", "RATE")
    if rate is not None and layout.n_points and not (math.isfinite(rate) and rate > 0):
        raise _fail(f"must be finite and > 0, got {rate!r}", "POINT:RATE")
    used = _scalar(layout, "POINT", "USED")
    if used is not None and int(used) % 65536 != layout.n_points:
        raise _fail(f"says {int(used)} points but the header says {layout.n_points}", "POINT:USED")
    n_ch = layout.n_analog_channels
    if not n_ch:
        return
    arate = _scalar(layout, "ANALOG", "RATE")
    if arate is not None and not (math.isfinite(arate) and arate > 0):
        raise _fail(f"must be finite and > 0, got {arate!r}", "ANALOG:RATE")
    aused = _scalar(layout, "ANALOG", "USED")
    if aused is not None and int(aused) % 65536 != n_ch:
        raise _fail(f"says {int(aused)} channels but the header says {n_ch}", "ANALOG:USED")
    # ezc3d 1.7.2 reads one SCALE and OFFSET per channel unchecked: segfaults if short
    for name in ("SCALE", "OFFSET"):
        if layout.get("ANALOG", name) is None:
            raise _fail(f"is missing; {n_ch} analog channels need one each", f"ANALOG:{name}")
        if _count(layout, "ANALOG", name) < n_ch:
            raise _fail(f"has {_count(layout, 'ANALOG', name)} entries for {n_ch} channels",
                        f"ANALOG:{name}")
    gen = _scalar(layout, "ANALOG", "GEN_SCALE")
    if gen is not None and not math.isfinite(gen):
        raise _fail(f"must be finite, got {gen!r}", "ANALOG:GEN_SCALE")
