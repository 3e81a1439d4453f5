"""Property-based robustness checks shared by every parser's tests.

A parser given random bytes, or a valid file with bytes flipped, cut or inserted,
may only ever raise :class:`gaitscope.InvalidInput` (naming the file), never any
other exception.  ``FUZZ_EXAMPLES`` sets how many cases each test draws
(``GAITSCOPE_FUZZ_EXAMPLES`` in the environment raises it for long runs in bench/).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from gaitscope.errors import InvalidInput

FUZZ_EXAMPLES = int(os.environ.get("GAITSCOPE_FUZZ_EXAMPLES", "200"))

fuzz_settings = settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
                         suppress_health_check=list(HealthCheck))


@st.composite
def mutated(draw: st.DrawFn, valid: bytes, max_edits: int = 8) -> bytes:
    """A copy of ``valid`` with a few random flips, cuts, insertions or a truncation."""
    data = bytearray(valid)
    for _ in range(draw(st.integers(1, max_edits))):
        op = draw(st.sampled_from(["flip", "cut", "insert", "truncate", "dup"]))
        if not data:
            data += draw(st.binary(min_size=1, max_size=16))
            continue
        i = draw(st.integers(0, len(data) - 1))
        if op == "flip":
            data[i] = draw(st.integers(0, 255))
        elif op == "cut":
            del data[i:i + draw(st.integers(1, 64))]
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=32))
        elif op == "truncate":
            del data[i:]
        else:
            data[i:i] = data[i:i + draw(st.integers(1, 64))]
    return bytes(data)


def only_invalid_input(read: Callable[[Path], object], data: bytes, suffix: str) -> None:
    """Write ``data`` to a temporary ``*suffix`` file and read it with ``read``.

    Passes if the read succeeds or raises :class:`InvalidInput` naming that file;
    any other exception propagates and fails the test.
    """
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"fuzz{suffix}"
        path.write_bytes(data)
        try:
            read(path)
        except InvalidInput as exc:
            assert str(path) in str(exc), f"error does not name the file: {exc}"
