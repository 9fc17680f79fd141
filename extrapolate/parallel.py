"""Work spread over processes of this machine, or over a Dask cluster,
stopped whole on an error."""
from __future__ import annotations

import atexit
import contextlib
import multiprocessing
import os
import signal
from concurrent.futures import ProcessPoolExecutor

from .files import outputs


def _start_worker():
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the parent's to handle
    atexit.register(_end_worker)


def _end_worker():
    # a write to a full disk failed here: HDF5 crashes at its own shutdown
    # (see outputs.hdf5_left_open); the result is sent, so end here
    if outputs.hdf5_left_open:
        os._exit(0)


@contextlib.contextmanager
def mapper(workers, fresh=False):
    """A map over `workers` spawned processes (the built-in map for one).
    With fresh=True each job runs in a process of its own, started for it:
    for jobs whose failure can leave a library broken in their process
    (HDF5, after a write to a full disk, crashes the next file it closes).
    A worker that dies (killed for memory, say) fails the map with
    BrokenProcessPool instead of leaving it waiting.  Leaving the block
    shuts the pool down and waits for its workers to end; on an error or
    Ctrl-C they are killed first (not the other child processes this one
    may have), so that no running work is waited for."""
    if workers <= 1:
        yield map
        return
    others = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start_worker,
                               max_tasks_per_child=1 if fresh else None)
    try:
        yield pool.map
    except BaseException:
        for child in set(multiprocessing.active_children()) - others:
            child.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)    # its processes reaped


@contextlib.contextmanager
def dask_mapper(scheduler):
    """A map over the Dask cluster at `scheduler` (an address, or a
    distributed.Client / LocalCluster), results in order; leaving the
    block cancels what is left on the cluster."""
    try:
        from distributed import Client
    except ImportError:
        raise RuntimeError("a Dask scheduler needs Dask's distributed package "
                           "(Debian: apt-get install python3-distributed)") from None
    try:
        client = Client(scheduler)
    except OSError as e:
        raise OSError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from None
    futures = []

    def map_(fn, jobs):
        futures.extend(client.map(fn, jobs, pure=False))
        return (fut.result() for fut in futures)
    try:
        yield map_
    finally:
        client.cancel(futures)
        client.close()
