"""The process map of study and sweep: results in order, a dead worker is
an error (not a wait), and no worker outlives the block."""
import multiprocessing
import os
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


def test_an_error_in_the_block_stops_the_workers():
    before = set(multiprocessing.active_children())
    with pytest.raises(ZeroDivisionError):
        with mapper(2) as map_:
            for y in map_(_square, range(1000)):
                if y == 4:
                    1 / 0
    assert set(multiprocessing.active_children()) == before
