"""One way to get a Dask cluster, shared by the batch runner and the classification folds.

:func:`dask_client` returns a ``distributed.Client`` — to a running scheduler when an
address is given (a real cluster: ``dask scheduler`` + ``dask worker`` on the
machines), else on a new :class:`distributed.LocalCluster` of worker processes that
closes with the client.  :func:`client` is the same as a context manager.

``distributed`` is the ``[dist]`` extra; it is imported only when a client is made.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:                                  # the [dist] extra; not imported at run time
    from distributed import Client

from gaitscope.errors import InvalidInput, MissingDependency

__all__ = ["dask_client", "client"]


def dask_client(scheduler: str | None = None, *, n_workers: int | None = None,
                threads_per_worker: int = 1, processes: bool = True) -> Client:
    """A ``dask.distributed.Client``: to ``scheduler`` if given, else on a new LocalCluster.

    Parameters
    ----------
    scheduler
        Address of a running scheduler (``"tcp://host:8786"``).
    n_workers, threads_per_worker
        Size of the LocalCluster (default: one worker per core, one thread each).
    processes
        LocalCluster workers are processes (``True``, the default: NumPy code holding
        the GIL runs in parallel) or threads of this process.

    Returns
    -------
    distributed.Client
        Close it (or use it as a context manager) when done; a LocalCluster it started
        closes with it.
    """
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - the [dist] extra is missing
        raise MissingDependency("distributed", "dist") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="10s")
        except (OSError, ValueError, TypeError) as e:   # unreachable, or a malformed address
            raise InvalidInput(f"cannot reach the Dask scheduler ({e})", source=scheduler,
                               field="scheduler") from None
    if n_workers is not None and n_workers < 1:
        raise InvalidInput(f"expected n_workers >= 1, got {n_workers}", source="cluster",
                           field="n_workers")
    # a Client given cluster keywords starts its own LocalCluster and closes it with itself
    return Client(n_workers=n_workers, threads_per_worker=threads_per_worker,
                  processes=processes, dashboard_address=":0")   # any free port


@contextmanager
def client(scheduler: str | None = None, *, n_workers: int | None = None,
           threads_per_worker: int = 1, processes: bool = True) -> Iterator[Client]:
    """:func:`dask_client` as a context manager: the client (and a LocalCluster it
    started) is closed on exit; a remote scheduler and its workers keep running.

    Parameters
    ----------
    scheduler, n_workers, threads_per_worker, processes
        As for :func:`dask_client`.

    Yields
    ------
    distributed.Client

    Examples
    --------
    >>> with client(n_workers=2) as c:                       # doctest: +SKIP
    ...     result = run_batch(jobs, "out", client=c)
    ...     evaluate(SVMClassifier(), X, y, subjects, "loso", client=c)
    """
    c = dask_client(scheduler, n_workers=n_workers, threads_per_worker=threads_per_worker,
                    processes=processes)
    try:
        yield c
    finally:
        c.close()
