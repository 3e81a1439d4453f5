"""Run ezc3d on a C3D file, optionally in a forked worker so a crash cannot kill us.

ezc3d is native code: on some malformed files it segfaults (ezc3d 1.7.2 does on an
``ANALOG:SCALE`` or ``ANALOG:OFFSET`` shorter than the channel count, which the
``c3d`` package writes) or could loop.  :func:`load` therefore runs :func:`extract` in
a worker process made with :func:`os.fork` and gets plain NumPy arrays and dicts back
through a pipe; if the worker dies by a signal or runs past the timeout,
:class:`InvalidInput` names the file.

The worker is forked at the first isolated read and reused (a new one after a crash,
a timeout, an interruption, a fork of this process, or when :func:`extract` is
replaced): a fresh child per file pays copy-on-write page faults on every read
(≈ +60–100 % on a 1.5 MB Vicon trial), a warm worker only the pickling (a few ms).
Being a fork, it shares the memory this process had when it started; :func:`shutdown`
stops it (it also stops at exit, or when this process dies: its request pipe closes).
``os.fork`` rather than :mod:`multiprocessing` because it also works inside daemonic
workers (``multiprocessing.Pool``, Dask), which may not start ``Process`` children.
Without ``fork`` (Windows) each read runs in a ``spawn`` process.
"""

from __future__ import annotations

import atexit
import fcntl
import os
import pickle
import selectors
import signal
import struct
import threading
import time
from typing import Any

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["extract", "load", "shutdown"]

TIMEOUT_S = 60.0
_HEAD = struct.Struct("<Q")  # length prefix of each pickled message


def extract(path: str) -> dict[str, Any]:
    """Read ``path`` with ezc3d into plain, picklable objects.

    Returns
    -------
    dict
        ``first_frame`` (0-based, as ezc3d gives it), ``points`` ``(3, points,
        frames)`` with NaN where the residual is negative, ``analogs`` ``(channels,
        samples)`` after scale and offset, and ``parameters`` ``{group: {name: value}}``
        (array, or list of strings).
    """
    import ezc3d

    c = ezc3d.c3d(path)
    params = {g: {k: v["value"] for k, v in grp.items() if k != "__METADATA__"}
              for g, grp in c["parameters"].items()}
    return {
        "first_frame": int(c["header"]["points"]["first_frame"]),
        "points": c["data"]["points"][:3],
        "analogs": c["data"]["analogs"][0],
        "parameters": params,
    }


def _compact(payload: tuple[str, Any]) -> tuple[str, Any]:
    """Ship the data as float32 where that loses nothing (C3D stores float32): ⅓ the bytes."""
    status, value = payload
    if status == "ok" and isinstance(value, dict):
        for key in ("points", "analogs"):
            arr = value.get(key)
            if isinstance(arr, np.ndarray) and arr.dtype == np.float64:
                with np.errstate(over="ignore"):
                    small = arr.astype(np.float32)
                if np.array_equal(small, arr, equal_nan=True):
                    value[key] = small
    return status, value


def _payload(path: str) -> tuple[str, Any]:
    try:
        return "ok", extract(path)
    except Exception as exc:  # any failure of the native reader is reported as such
        return "error", str(exc).strip().splitlines()[0] if str(exc).strip() \
            else type(exc).__name__


def load(path: str, *, isolate: bool, timeout_s: float = TIMEOUT_S) -> dict[str, Any]:
    """:func:`extract` ``path``, in the worker process when ``isolate``.

    Raises
    ------
    InvalidInput
        ezc3d raised, crashed (``"signal 11"``) or did not finish within ``timeout_s``.
    """
    import ezc3d  # noqa: F401  (imported here, so the worker inherits it)

    full = os.path.abspath(path)       # the worker keeps the folder it was started in
    if not isolate:
        status, value = _payload(full)
    elif hasattr(os, "fork"):
        with _STATE.lock:
            status, value = _in_worker(full, timeout_s)
    else:  # pragma: no cover - platforms without fork
        status, value = _spawned(full, timeout_s)
    if status != "ok":
        raise InvalidInput(f"not a valid C3D file ({value})", source=path)
    return value


# --- the forked worker -------------------------------------------------------------------
def _write_msg(fd: int, blob: bytes) -> None:
    view = memoryview(_HEAD.pack(len(blob)) + blob)
    while view:
        view = view[os.write(fd, view):]


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes | None:
    """``n`` bytes from ``fd``; None at end of file; TimeoutError past ``deadline``."""
    chunks, got = [], 0
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while got < n:
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0 or not sel.select(left):
                    raise TimeoutError
            chunk = os.read(fd, min(n - got, 1 << 22))
            if not chunk:
                return None
            chunks.append(chunk)
            got += len(chunk)
    return b"".join(chunks)


def _read_msg(fd: int, deadline: float | None = None) -> bytes | None:
    head = _read_exact(fd, _HEAD.size, deadline)
    return None if head is None else _read_exact(fd, _HEAD.unpack(head)[0], deadline)


def _serve(requests: int, results: int) -> None:  # pragma: no cover - runs in the worker
    """Worker loop: a path in, a pickled :func:`_payload` out, until end of file."""
    try:
        import faulthandler

        faulthandler.disable()  # die silently by the signal, no traceback dump
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's business
        # drop every other descriptor inherited from the parent (sockets, files), so
        # that closing them there really closes them
        low, high = sorted((requests, results))
        os.closerange(3, low)
        os.closerange(low + 1, high)
        os.closerange(high + 1, max(os.sysconf("SC_OPEN_MAX"), high + 1))
        while (msg := _read_msg(requests)) is not None:
            try:
                blob = pickle.dumps(_compact(_payload(msg.decode())),
                                    protocol=pickle.HIGHEST_PROTOCOL)
            except Exception as exc:
                blob = pickle.dumps(("error", f"result not transferable: {exc}"))
            _write_msg(results, blob)
    finally:
        os._exit(0)


class _Worker:
    """A forked process serving :func:`_payload` over two pipes."""

    def __init__(self) -> None:
        req_r, self.requests = os.pipe()
        self.results, res_w = os.pipe()
        if hasattr(fcntl, "F_SETPIPE_SZ"):  # Linux: fewer round trips for a large result
            try:
                fcntl.fcntl(res_w, fcntl.F_SETPIPE_SZ, 1 << 20)
            except OSError:
                pass
        self.extract = extract
        self.owner = os.getpid()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - worker
            os.close(self.requests)
            os.close(self.results)
            _serve(req_r, res_w)
        os.close(req_r)
        os.close(res_w)
        self.pid = pid

    def close_fds(self) -> None:
        for fd in (self.requests, self.results):
            if fd >= 0:
                os.close(fd)
        self.requests = self.results = -1  # closed numbers get reused: never close twice

    def stop(self) -> int:
        """Kill (if alive) and reap the worker; its wait status."""
        self.close_fds()
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        return os.waitpid(self.pid, 0)[1]

    def reap(self) -> int:
        """Wait status of a worker that closed its end (it crashed)."""
        self.close_fds()
        return os.waitpid(self.pid, 0)[1]


class _State:
    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.worker: _Worker | None = None


_STATE = _State()


def _forget_in_child() -> None:  # pragma: no cover - runs in forked children
    """A forked child must neither share the parent's worker nor keep its pipes open."""
    if _STATE.worker is not None:
        _STATE.worker.close_fds()
    _STATE.worker = None
    _STATE.lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_in_child)


@atexit.register
def shutdown() -> None:
    """Stop the worker process now (the next isolated read starts a new one)."""
    with _STATE.lock:
        if _STATE.worker is not None and _STATE.worker.owner == os.getpid():
            _STATE.worker.stop()
        _STATE.worker = None


def _worker() -> _Worker:
    """The running worker, or a new one (none yet, or :func:`extract` was replaced)."""
    w = _STATE.worker
    if w is not None and w.extract is extract:
        return w
    _STATE.worker = None
    if w is not None:
        w.stop()
    _STATE.worker = _Worker()
    return _STATE.worker


def _in_worker(path: str, timeout_s: float) -> tuple[str, Any]:
    w = _worker()
    try:
        try:
            _write_msg(w.requests, os.fsencode(path))
        except BrokenPipeError:  # died since the last read (killed from outside): once more
            _STATE.worker = None
            w.reap()
            w = _worker()
            _write_msg(w.requests, os.fsencode(path))
        blob = _read_msg(w.results, time.monotonic() + timeout_s)
    except TimeoutError:
        _STATE.worker = None
        w.stop()
        raise InvalidInput(f"the C3D reader did not finish within {timeout_s:g} s on this file",
                           source=path) from None
    except BaseException:  # interrupted (Ctrl-C …): its answer must not reach the next call
        _STATE.worker = None
        w.stop()
        raise
    if blob is None:
        _STATE.worker = None
        status = w.reap()
        sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else 0
        if sig:
            raise InvalidInput(f"the C3D reader crashed on this file (signal {sig})",
                               source=path)
        raise InvalidInput(f"the C3D reader exited (status {os.WEXITSTATUS(status)}) "
                           "without a result on this file", source=path)
    return pickle.loads(blob)


# --- no fork: one spawned process per read ------------------------------------------------
def _spawned(path: str, timeout_s: float) -> tuple[str, Any]:  # pragma: no cover - no fork
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_send_payload, args=(path, send))
    proc.start()
    send.close()
    try:
        if not recv.poll(timeout_s):
            proc.kill()
            proc.join()
            raise InvalidInput(f"the C3D reader did not finish within {timeout_s:g} s on "
                               "this file", source=path)
        try:
            result = recv.recv()
        except (EOFError, OSError):
            result = None
    finally:
        recv.close()
    proc.join()
    if result is None:
        code = proc.exitcode or 0
        message = (f"crashed on this file (signal {-code})" if code < 0 else
                   f"exited (status {code}) without a result on this file")
        raise InvalidInput(f"the C3D reader {message}", source=path)
    return result


def _send_payload(path: str, conn: Any) -> None:  # pragma: no cover - spawn child
    conn.send(_payload(path))
    conn.close()
