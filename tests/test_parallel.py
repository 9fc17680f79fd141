"""The process map of study and sweep: results in order, a dead worker is
an error (not a wait), and no worker outlives the block."""
import multiprocessing
import os
import time
from concurrent.futures.process import BrokenProcessPool

import pytest

from extrapolate.parallel import mapper


def _square(x):
    return x * x


def _die(x):
    if x == 3:
        os._exit(9)              # as a worker killed for memory would vanish
    return x


def test_results_in_order_as_the_builtin_map():
    before = set(multiprocessing.active_children())
    jobs = list(range(20))
    with mapper(2) as map_:
        assert list(map_(_square, jobs)) == list(map(_square, jobs))
    with mapper(1) as map_:
        assert map_ is map
    assert set(multiprocessing.active_children()) == before


def test_a_dead_worker_fails_the_map_and_no_worker_is_left():
    before = set(multiprocessing.active_children())
    with pytest.raises(BrokenProcessPool):
        with mapper(2) as map_:
            list(map_(_die, range(8)))
    assert set(multiprocessing.active_children()) == before


def _slow(job):
    k, folder = job
    if k:                        # the others work long, then leave a mark
        time.sleep(5)
        open(os.path.join(folder, f"done{k}"), "w").close()
    return k


def test_an_error_in_the_block_kills_the_running_work(tmp_path):
    """Ctrl-C (a KeyboardInterrupt in the block) while workers are busy: it ends
    without waiting for them to finish, so none leaves its mark."""
    before = set(multiprocessing.active_children())
    with pytest.raises(KeyboardInterrupt):
        with mapper(2) as map_:
            for k in map_(_slow, [(k, str(tmp_path)) for k in range(6)]):
                raise KeyboardInterrupt
    assert set(multiprocessing.active_children()) == before
    time.sleep(6)                # were any still running, they would have finished by now
    assert os.listdir(tmp_path) == []


def _pid(x):
    return os.getpid()


def test_fresh_runs_every_job_in_a_process_of_its_own():
    """fresh=True: no two jobs share a process (a job that leaves HDF5 broken
    in its process, as a write to a full disk does, cannot crash the next);
    without it the two workers take all the jobs."""
    with mapper(2, fresh=True) as map_:
        pids = list(map_(_pid, range(5)))
    assert len(set(pids)) == 5 and os.getpid() not in pids
    with mapper(2) as map_:
        assert len(set(map_(_pid, range(5)))) <= 2


def _raise(k):
    import signal
    from extrapolate.errors import SettingError
    from extrapolate.errors import DiskFull
    from extrapolate.files.outputs import Interrupted
    raise [SettingError("save_every", "{setting} too small"), DiskFull("a.h5: the disk is full"),
           Interrupted(signal.SIGTERM)][k]


@pytest.mark.parametrize("k", [0, 1, 2])
def test_the_project_s_errors_reach_the_parent_as_raised(k):
    """An error a worker raises is the parent's to report: it arrives with its
    class and fields (an error that cannot be rebuilt from its pickle breaks
    the pool instead)."""
    from extrapolate.errors import SettingError
    from extrapolate.errors import DiskFull
    from extrapolate.files.outputs import Interrupted
    with pytest.raises((SettingError, DiskFull, Interrupted)) as e:
        with mapper(2) as map_:
            list(map_(_raise, [k]))
    assert type(e.value) is (SettingError, DiskFull, Interrupted)[k]
    assert str(e.value) == ["save_every too small", "a.h5: the disk is full",
                            "interrupted by SIGTERM"][k]
    if k == 0:
        assert e.value.naming("--save-every") == "--save-every too small"
