"""Where the independent solves of a parameter study run: serially, a local process pool, or dask.

``open_executor(kind, workers, scheduler)`` is a context manager giving a
``concurrent.futures.Executor`` (or None for serial runs):

``process``  a spawned ``ProcessPoolExecutor`` with ``workers`` processes ('spawn': a forked child
             of a process whose OpenMP runtime (SuperLU_MT) is up can deadlock), one thread each;
``dask``     a ``dask.distributed`` client's executor: on the scheduler at ``scheduler``
             (``tcp://host:8786``, a real cluster) or, without an address, on a ``LocalCluster`` of
             ``workers`` single-threaded worker processes on the loopback.

Every study submits picklable work (models are frozen dataclasses, a ``SteadySolver`` pickles as
its options) and collects results in submission order, so the rows equal the serial run's.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from concurrent.futures import Executor

EXECUTORS = ("process", "dask")


@contextlib.contextmanager
def open_executor(kind: str = "process", workers: int = 1, scheduler: str | None = None) -> Iterator[Executor | None]:
    """The executor of ``kind`` (see the module docstring); None for a serial run (process, 1 worker)."""
    if kind not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {kind!r}")
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # the workers are the parallelism (children read it at start)
    if kind == "process":
        if workers <= 1:
            yield None
            return
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            try:
                yield pool
            finally:  # an interrupted study must not wait for the solves still queued
                pool.shutdown(wait=True, cancel_futures=True)
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise RuntimeError("the dask executor needs 'dask[distributed]' (pip install 'dask[distributed]')") from exc
    with contextlib.ExitStack() as stack:
        if scheduler:
            client = stack.enter_context(Client(scheduler))
        else:
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=max(workers, 1),
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                )
            )
            client = stack.enter_context(Client(cluster))
        yield client.get_executor()
