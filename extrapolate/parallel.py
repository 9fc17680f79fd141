"""Work spread over processes of this machine, stopped whole on an error."""
from __future__ import annotations

import contextlib
import multiprocessing
import signal
from concurrent.futures import ProcessPoolExecutor


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the parent's to handle


@contextlib.contextmanager
def mapper(workers):
    """A map over `workers` spawned processes (the built-in map for one).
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
                               initializer=_ignore_sigint)
    try:
        yield pool.map
    except BaseException:
        for child in set(multiprocessing.active_children()) - others:
            child.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)    # its processes reaped
