"""Independent numpy work on the machine's cores, in threads.

numpy releases the GIL inside its loops (ufuncs, sorting, indexing, copies), so
array work on large arrays runs in parallel in plain threads: two blocks of
float-to-text conversion take 0.08 s on two cores where they take 0.18 s on one.
:func:`run` and :func:`map_arrays` hand independent tasks to a small shared pool
of worker threads; the results are the same as when run one after the other
(each task computes its own values; nothing is summed across threads).

- The pool has ``min(cpu_count, 4)`` threads, created on first use. Set the
  environment variable ``DGCALIB_THREADS`` to ``1`` to run everything in the
  calling thread (or to another number for that many threads).
- A task run by the pool that asks for parallel work gets it run inline, so
  tasks never wait for the pool they occupy (no deadlock).
- The caller works through the tasks too, beside the pool's threads.
- An exception in a task is raised in the caller (the first one, in task order).
- A forked child process starts with no pool (it has none of the threads).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")

_pool: ThreadPoolExecutor | None = None
_pool_lock = threading.Lock()
_in_pool = threading.local()


def thread_count() -> int:
    """Threads used for parallel work (1: none beside the caller's)."""
    text = os.environ.get("DGCALIB_THREADS", "").strip()
    if text:
        try:
            return max(1, int(text))
        except ValueError:
            pass
    return max(1, min(os.cpu_count() or 1, 4))


def _mark_pool_thread() -> None:
    _in_pool.active = True


def _get_pool(n: int) -> ThreadPoolExecutor:
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max(1, n - 1), thread_name_prefix="dgcalib-numpy",
                                       initializer=_mark_pool_thread)
        return _pool


def _forget_pool_in_child() -> None:
    """After ``fork`` the child has none of the parent's threads: start afresh."""
    global _pool, _pool_lock
    _pool = None
    _pool_lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool_in_child)


def run(*tasks: Callable[[], Any]) -> list[Any]:
    """Call each task (no arguments); their results in order.

    Runs them in parallel (see the module docstring) when there are several and
    the machine has more than one core; else one after the other. The caller and
    the pool threads take the next task from one shared list until it is empty.
    """
    n = min(thread_count(), len(tasks))
    if n < 2 or getattr(_in_pool, "active", False):
        return [task() for task in tasks]
    results: list[Any] = [None] * len(tasks)
    errors: list[BaseException | None] = [None] * len(tasks)
    next_task = iter(range(len(tasks)))
    take = threading.Lock()

    def drain() -> None:
        while True:
            with take:
                i = next(next_task, None)
            if i is None:
                return
            try:
                results[i] = tasks[i]()
            except BaseException as exc:  # noqa: BLE001 - raised in the caller below
                errors[i] = exc

    pool = _get_pool(thread_count())
    helpers: list[Future] = [pool.submit(drain) for _ in range(n - 1)]
    drain()
    for future in helpers:
        future.result()
    for exc in errors:
        if exc is not None:
            raise exc
    return results


def map_arrays(fn: Callable[[T], R], items: Iterable[T] | Sequence[T]) -> list[R]:
    """``[fn(item) for item in items]``, the calls spread over the threads."""
    items = list(items)
    return run(*(lambda item=item: fn(item) for item in items))
