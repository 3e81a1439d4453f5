"""One computation per trial when several batches share an output folder: claim files.

Before computing a trial, a worker creates ``out/.<trial_id>.claim`` atomically
(``os.open`` with ``O_CREAT | O_EXCL``: of two workers, exactly one succeeds), holding
its process id, host name, start time and the batch's token (JSON).  Whoever finds the
claim there leaves the trial to its holder, unless the claim is stale:

- made on this host: fresh while its process lives (a process id that was reused by a
  later process does not count, on Linux, where the process' start is compared);
- made on another host (its process cannot be seen from here): fresh for
  ``stale_after_s`` after it was made (default one hour).

A stale claim is taken over (renamed aside, checked to be the very file judged stale,
removed, and created anew), so a batch that was killed holds its trials only until
its process is gone — on another host, for up to an hour.  The claim is removed when
its trial's folder is published or the trial fails (:meth:`Claim.release`).

Limits, as assumed here:

- a trial that runs longer than ``stale_after_s`` on another host may be computed a
  second time (its result is still published whole, once after the other);
- host names tell hosts apart, and the processes of one host share one process-id
  space (containers that share a host name but not their process ids should not share
  an output folder);
- the hosts' clocks agree to well within ``stale_after_s``;
- the output folder's file system honours ``O_EXCL`` (local disks and NFS v3 and
  later do).
"""

from __future__ import annotations

import json
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gaitscope.errors import InvalidInput

__all__ = ["Claim", "claim_path", "claim_state", "claim_trial", "describe"]

CLAIM = ".claim"
"""Marks a claim file: ``.<trial_id>.claim`` in the output folder."""
_ASIDE = ".stale-"


@dataclass(frozen=True)
class Claim:
    """A claim this process holds on one trial.

    Attributes
    ----------
    path
        The claim file.
    inode
        ``(st_dev, st_ino)`` of the file this process created: a claim taken over by
        another (after this one went stale) is not removed by :meth:`release`.
    """

    path: Path
    inode: tuple[int, int]

    def release(self) -> None:
        """Remove the claim if it is still this one."""
        try:
            st = os.stat(self.path)
            if (st.st_dev, st.st_ino) == self.inode:
                os.unlink(self.path)
        except FileNotFoundError:
            pass


def claim_path(out_dir: str | os.PathLike[str], trial_id: str) -> Path:
    """The claim file of ``trial_id`` in the output folder ``out_dir``."""
    return Path(out_dir) / f".{trial_id}{CLAIM}"


def _process_start(pid: int) -> str | None:
    """When process ``pid`` started, in clock ticks since boot (Linux), else None."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            return fh.read().rpartition(")")[2].split()[19]
    except (OSError, IndexError):
        return None


def _alive(pid: int, started: Any) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:                       # another user's process: alive
        pass
    except (OSError, OverflowError):
        return False
    now = _process_start(pid)
    return started is None or now is None or str(started) == now


def _read(path: Path) -> dict[str, Any]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}                                 # being written, or damaged
    return doc if isinstance(doc, dict) else {}


def claim_state(path: str | os.PathLike[str], *, stale_after_s: float = 3600.0
                ) -> tuple[str, dict[str, Any], tuple[int, int] | None]:
    """Whether the claim file ``path`` is ``"free"`` (none), ``"fresh"`` or ``"stale"``
    (module notes), with what it holds and its ``(st_dev, st_ino)``.

    A claim that cannot be read (being written, or damaged) is judged by its file's
    age alone, as one from another host.
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "free", {}, None
    doc = _read(path)
    made_s = doc.get("started_s", st.st_mtime)
    pid = doc.get("pid")
    if doc.get("host") == socket.gethostname() and isinstance(pid, int):
        fresh = _alive(pid, doc.get("process_start"))
    else:
        fresh = isinstance(made_s, int | float) and time.time() - made_s < stale_after_s
    return ("fresh" if fresh else "stale"), doc, (st.st_dev, st.st_ino)


def describe(doc: dict[str, Any]) -> str:
    """How a claim reads in a message: ``process 4242 on lab-pc since 14:03:07 UTC``."""
    made = doc.get("started_s")
    when = (time.strftime(" since %H:%M:%S UTC", time.gmtime(made))
            if isinstance(made, int | float) else "")
    return f"process {doc.get('pid', '?')} on {doc.get('host', '?')}{when}"


def _create(path: Path, batch: str) -> Claim | None:
    doc = {"pid": os.getpid(), "host": socket.gethostname(),
           "process_start": _process_start(os.getpid()), "started_s": time.time(),
           "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "batch": batch}
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return None
    try:
        os.write(fd, json.dumps(doc).encode())
        st = os.fstat(fd)
    finally:
        os.close(fd)
    return Claim(path, (st.st_dev, st.st_ino))


def _set_aside(path: Path, inode: tuple[int, int]) -> None:
    """Remove the stale claim ``path`` if it is still the file judged stale (``inode``);
    a claim made anew in between (by a batch that took it over first) is put back."""
    aside = path.with_name(f"{path.name}{_ASIDE}{os.urandom(4).hex()}")
    try:
        os.rename(path, aside)
    except FileNotFoundError:                     # another batch removed it first
        return
    st = os.stat(aside)
    if (st.st_dev, st.st_ino) != inode:
        try:
            os.link(aside, path)                  # fails if yet another claim is there
        except OSError:
            pass
    os.unlink(aside)


def claim_trial(out_dir: str | os.PathLike[str], trial_id: str, *, batch: str = ""
                ) -> tuple[Claim | None, dict[str, Any]]:
    """Claim ``trial_id`` in the output folder ``out_dir`` (module notes).

    Parameters
    ----------
    out_dir
        The batch's output folder (it exists).
    trial_id
        The trial (a safe id: :func:`gaitscope.naming.is_safe_id`).
    batch
        The claiming batch's token, kept in the claim.

    Returns
    -------
    claim, holder
        The :class:`Claim` and ``{}`` when this process now holds the trial; else
        ``None`` and what the fresh claim of its holder says (:func:`describe`).

    Raises
    ------
    InvalidInput
        When the claim cannot be written (naming the file).
    """
    path = claim_path(out_dir, trial_id)
    try:
        for _ in range(3):                        # free, or stale and taken over
            claim = _create(path, batch)
            if claim is not None:
                return claim, {}
            state, doc, inode = claim_state(path)
            if state == "fresh":
                return None, doc
            if inode is not None:
                _set_aside(path, inode)
    except OSError as exc:
        raise InvalidInput(f"cannot claim the trial ({exc.strerror or exc})", source=path,
                           field="out") from None
    state, doc, _ = claim_state(path)             # three batches took it over in turn
    return None, doc
