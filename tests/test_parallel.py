"""core/parallel.py: the same results as one after the other, errors raised, no deadlock."""

import threading

import numpy as np
import pytest

from dgcalib_gui.core import parallel


def test_results_in_task_order_and_equal_to_serial(monkeypatch):
    rng = np.random.default_rng(0)
    columns = [rng.normal(size=50_000) for _ in range(7)]
    got = parallel.map_arrays(np.argsort, columns)
    for col, order in zip(columns, got):
        np.testing.assert_array_equal(order, np.argsort(col))
    monkeypatch.setenv("DGCALIB_THREADS", "1")
    assert parallel.thread_count() == 1
    serial = parallel.map_arrays(np.argsort, columns)
    assert all(np.array_equal(a, b) for a, b in zip(got, serial))


def test_work_is_spread_over_threads(monkeypatch):
    monkeypatch.setenv("DGCALIB_THREADS", "2")
    seen = set()
    barrier = threading.Barrier(2, timeout=10)

    def task():  # both tasks must run at the same time to pass the barrier
        seen.add(threading.get_ident())
        barrier.wait()

    parallel.run(task, task)
    assert len(seen) == 2


def test_first_error_is_raised_after_all_tasks_ran(monkeypatch):
    monkeypatch.setenv("DGCALIB_THREADS", "2")
    done = []

    def bad(msg):
        def task():
            raise ValueError(msg)
        return task

    with pytest.raises(ValueError, match="first"):
        parallel.run(lambda: done.append(1), bad("first"), lambda: done.append(3), bad("second"))
    assert sorted(done) == [1, 3]


def test_nested_calls_run_inline(monkeypatch):
    monkeypatch.setenv("DGCALIB_THREADS", "2")
    inner = [lambda i=i: parallel.run(lambda: i, lambda: i + 10) for i in range(4)]
    assert parallel.run(*inner) == [[i, i + 10] for i in range(4)]


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs os.fork")
def test_forked_child_gets_a_pool_of_its_own(monkeypatch):
    import os

    monkeypatch.setenv("DGCALIB_THREADS", "2")
    parallel.run(lambda: 1, lambda: 2)  # the parent's pool exists now
    pid = os.fork()
    if pid == 0:  # child: the parent's pool threads are gone; must not hang
        ok = False
        try:
            ok = parallel.run(lambda: 1, lambda: 2) == [1, 2]
        finally:
            os._exit(0 if ok else 1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
