"""The calibration task and the thread that runs it.

:func:`run` is a plain function (Orange3 style): it only sees a
:class:`TaskState` progress/cancel handle, so it is tested without threads.
:class:`TaskRunner` runs one task at a time in a worker thread; the task talks
back through the signals of a ``QObject`` that lives in the GUI thread, so
every slot runs there (queued connections).

The worker is a Python ``threading.Thread`` per task, not a ``QThreadPool``:
pyproj keeps its PROJ contexts per Python thread state, and in a pool thread
(a thread Python did not create) that state is dropped and re-created between
tasks, after which pyproj crashed in ``CRS.is_projected`` (segmentation fault,
pyproj 3.7 / PySide6 6.12). A thread Python owns keeps one state for the task.

Large input files are read in a helper process (:func:`read_project`): numpy's
text parser (``np.loadtxt``) holds the GIL for the whole file, about 2 µs a
row (0.2 s for 100,000 rows), and the GUI thread cannot run a single Python
slot meanwhile. The helper process (forkserver, started on the first large
project and kept) reads and sends the arrays back (pickled, 30 MB in 0.03 s).
"""

from __future__ import annotations

import atexit
import concurrent.futures
import multiprocessing
import os
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from PySide6.QtCore import QObject, Signal, Slot

from ..core.calibration import (
    CalibrationResult,
    CalibrationSettings,
    assign_strips,
    calibrate,
    geometry_for,
)
from ..core.geometry import Geometry
from ..errors import Cancelled, InputError
from ..io.loader import ProjectData, load_project_data
from ..io.project import Project
from .plot_data import PlotData, build_plot_data


class TaskState:
    """The handle a task sees: report progress, ask whether to stop.

    Thread-safe; ``progress_callback(fraction, text)`` is called from the task's
    thread (the runner turns it into a queued signal), throttled to one call
    per ``min_interval_s`` unless the fraction reaches 1.
    """

    def __init__(self, progress_callback: Callable[[float, str], None] | None = None,
                 min_interval_s: float = 0.05) -> None:
        self._cancel = threading.Event()
        self._callback = progress_callback
        self._min_interval_s = min_interval_s
        self._last = -np.inf

    def cancel(self) -> None:
        self._cancel.set()

    def is_cancelled(self) -> bool:
        return self._cancel.is_set()

    def set_progress(self, fraction: float, text: str = "") -> None:
        if self._cancel.is_set():
            raise Cancelled()
        now = time.monotonic()
        if self._callback is not None and (fraction >= 1.0 or fraction <= 0.0
                                           or now - self._last >= self._min_interval_s):
            self._last = now
            self._callback(float(fraction), text)


@dataclass
class RunOutput:
    """What a task returns: the data (reused by the next run) and the result."""

    data: ProjectData
    geometry: Geometry | None
    geometry_key: tuple | None
    strip_ids: list[str]
    strip_index: np.ndarray           # (N,) int, -1 for no strip
    result: CalibrationResult | None  # None for a load-only task
    warnings: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0
    loaded: bool = False              # True when the files were read by this task
    plots: PlotData | None = None     # the plots' arrays, built in the worker


#: A project with an input file larger than this is read in the helper process
#: (about 30,000 rows: np.loadtxt would hold the GIL for about 60 ms).
PROCESS_READ_MIN_BYTES = 2_000_000
_pool: concurrent.futures.ProcessPoolExecutor | None = None
_pool_lock = threading.Lock()
#: The niceness added to the worker thread and the helper process: on a machine with
#: fewer cores than busy threads, the GUI thread gets the core first (on two cores a
#: calibration, the helper's reading and the GUI thread took turns, and the window
#: stood still 30-40 ms at a time without running).
BACKGROUND_NICENESS = 5


def background_niceness() -> int | None:
    """The niceness of the background work: the main (GUI) thread's plus
    :data:`BACKGROUND_NICENESS` (None where a thread has no niceness of its own)."""
    if not sys.platform.startswith("linux") or not hasattr(os, "setpriority"):
        return None
    try:  # (on Linux the process id is the main thread's own)
        return min(os.getpriority(os.PRIO_PROCESS, os.getpid()) + BACKGROUND_NICENESS, 19)
    except OSError:
        return None


def background_priority(niceness: int | None = None) -> None:
    """Give the calling thread the niceness ``niceness`` (default
    :func:`background_niceness`) when its own is lower: only ever lowered (a helper
    process forked from a worker thread already has it), never an error."""
    if niceness is None:
        niceness = background_niceness()
    if niceness is None:
        return
    try:
        tid = threading.get_native_id()
        if os.getpriority(os.PRIO_PROCESS, tid) < niceness:
            os.setpriority(os.PRIO_PROCESS, tid, niceness)
    except OSError:
        pass


def _read_pool() -> concurrent.futures.ProcessPoolExecutor:
    global _pool
    with _pool_lock:
        if _pool is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(["dgcalib_gui.io.loader"])
            _pool = concurrent.futures.ProcessPoolExecutor(  # (the GUI's niceness + 5, not
                1, mp_context=ctx, initializer=background_priority,  # that of the thread
                initargs=(background_niceness(),))  # that starts it)
        return _pool


def _drop_pool(wait: bool = False) -> None:
    global _pool
    with _pool_lock:
        if _pool is not None:
            _pool.shutdown(wait=wait, cancel_futures=True)
        _pool = None


# Stop the helper process before the interpreter tears down concurrent.futures
# (else its manager thread prints an ignored AttributeError at exit).
atexit.register(_drop_pool, True)


def _load_in_child(project: Project):
    """The helper process's task; an InputError travels as its fields (it does not pickle)."""
    try:
        return "ok", load_project_data(project)
    except InputError as exc:
        return "input", (exc.path, exc.message, exc.line, exc.column)


def _largest_input(project: Project) -> int:
    size = 0
    for block in project.blocks:
        try:  # (a rig's at.files: every one)
            paths = [p for _, p, _ in block.at_paths] + [block.navigation_path,
                                                         block.events_path]
            for path in paths:
                size = max(size, os.path.getsize(path) if path is not None else 0)
        except (OSError, KeyError, TypeError):
            return 0  # let the reader in this thread report it
    return size


def read_project(project: Project, state: TaskState) -> ProjectData:
    """Read the project's files; large ones in the helper process (cancellable wait)."""
    if _largest_input(project) < PROCESS_READ_MIN_BYTES:
        return load_project_data(project)
    try:
        future = _read_pool().submit(_load_in_child, project)
        while True:
            try:
                kind, value = future.result(timeout=0.05)
                break
            except concurrent.futures.TimeoutError:
                if state.is_cancelled():
                    future.cancel()
                    raise Cancelled() from None
    except (concurrent.futures.process.BrokenProcessPool, OSError, RuntimeError):
        _drop_pool()
        return load_project_data(project)  # no helper process: read here
    if kind == "input":
        raise InputError(*value)
    return value


def strip_layout(data: ProjectData, settings: CalibrationSettings,
                 warnings: list[str]) -> tuple[list[str], np.ndarray]:
    """Strip ids and the strip index of each image, without calibrating."""
    labels, ids = assign_strips(data.obs, settings.strips, warnings)
    index_of = {sid: i for i, sid in enumerate(ids)}
    index = np.array([index_of.get(str(s), -1) for s in labels], dtype=np.intp)
    return ids, index


def run(source: Project | ProjectData, settings: CalibrationSettings, state: TaskState,
        geometry: Geometry | None = None, geometry_key: tuple | None = None,
        do_calibrate: bool = True) -> RunOutput:
    """Read the project's files (when ``source`` is a :class:`Project`) and calibrate.

    Parameters
    ----------
    source : Project or ProjectData
        A project to read, or data read before (checkbox reruns reuse it).
    settings : CalibrationSettings
    state : TaskState
    geometry, geometry_key : optional
        A geometry computed before and the ``settings.geometry_key()`` it was
        computed for; reused when the key still matches.
    do_calibrate : bool
        False: only read the files and find the strips (opening a project).

    Raises
    ------
    InputError, ValueError, Cancelled
    """
    t0 = time.perf_counter()
    loaded = isinstance(source, Project)
    if loaded:
        state.set_progress(0.0, "reading files")
        data = read_project(source, state)
    else:
        data = source
    state.set_progress(0.1, "strips")
    warnings: list[str] = []
    if not do_calibrate:
        ids, index = strip_layout(data, settings, warnings)
        out = RunOutput(data, geometry, geometry_key, ids, index, None, warnings,
                        time.perf_counter() - t0, loaded)
        out.plots = build_plot_data(out)
        state.set_progress(1.0, "loaded")
        return out
    key = settings.geometry_key()
    if geometry is None or geometry_key != key:
        state.set_progress(0.15, "frames")
        geometry = geometry_for(data.obs, settings)  # a rig: each image its head's lever arm

    def progress(fraction: float, text: str) -> None:
        state.set_progress(0.2 + 0.8 * fraction, text)

    result = calibrate(data.obs, settings, progress=progress, is_cancelled=state.is_cancelled,
                       geometry=geometry)
    ids = [s.id for s in result.strips]
    out = RunOutput(data, geometry, key, ids, np.asarray(result.strip_index, dtype=np.intp),
                    result, warnings, 0.0, loaded)
    state.set_progress(1.0, "plot arrays")
    out.plots = build_plot_data(out)
    out.elapsed_s = time.perf_counter() - t0
    return out


class _TaskSignals(QObject):
    progress = Signal(int, float, str)   # generation, fraction, text
    done = Signal(int, object)
    failed = Signal(int, object, str)    # generation, exception, traceback text
    cancelled = Signal(int)


class _Task:
    def __init__(self, generation: int, fn: Callable[..., Any], args: tuple, kwargs: dict,
                 state: TaskState, signals: _TaskSignals) -> None:
        self.generation = generation
        self.fn, self.args, self.kwargs = fn, args, kwargs
        self.state = state
        self.signals = signals

    def run(self) -> None:  # worker thread
        background_priority()
        try:
            out = self.fn(*self.args, state=self.state, **self.kwargs)
        except Cancelled:
            self.signals.cancelled.emit(self.generation)
        except Exception as exc:  # reported to the GUI, never lost
            self.signals.failed.emit(self.generation, exc, traceback.format_exc())
        else:
            if self.state.is_cancelled():
                self.signals.cancelled.emit(self.generation)
            else:
                self.signals.done.emit(self.generation, out)


class TaskRunner(QObject):
    """Runs one task at a time off the GUI thread; results arrive as signals.

    ``fn`` is called as ``fn(*args, state=TaskState, **kwargs)``. Outputs of a
    task that was superseded or cancelled are dropped.
    """

    started = Signal()
    progressChanged = Signal(float, str)
    resultReady = Signal(object)
    errorOccurred = Signal(object, str)
    cancelled = Signal()
    finished = Signal()  # after resultReady, errorOccurred or cancelled

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._thread: threading.Thread | None = None
        self._signals = _TaskSignals(self)
        self._signals.progress.connect(self._on_progress)
        self._signals.done.connect(self._on_done)
        self._signals.failed.connect(self._on_failed)
        self._signals.cancelled.connect(self._on_cancelled)
        self._generation = 0
        self._state: TaskState | None = None  # of the running task

    @property
    def running(self) -> bool:
        return self._state is not None

    def start(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        if self._state is not None:
            raise RuntimeError("a task is already running; cancel it first")
        self._generation += 1
        gen = self._generation
        signals = self._signals
        self._state = TaskState(lambda f, t: signals.progress.emit(gen, f, t))
        task = _Task(gen, fn, args, kwargs, self._state, signals)
        self._thread = threading.Thread(target=task.run, name=f"dgcalib-task-{gen}", daemon=True)
        self.started.emit()
        self._thread.start()

    @Slot()
    def cancel(self) -> None:
        if self._state is not None:
            self._state.cancel()

    def wait(self, msecs: int = 10000) -> bool:
        """Block until the worker thread has ended (closing the window, tests)."""
        if self._thread is not None:
            self._thread.join(msecs / 1000)
            return not self._thread.is_alive()
        return True

    def _current(self, generation: int) -> bool:
        return self._state is not None and generation == self._generation

    def abandon(self, msecs: int = 10000) -> None:
        """Cancel the running task, wait for its thread and drop whatever it sends."""
        if self._state is None:
            return
        self._state.cancel()
        self.wait(msecs)
        self._state = None
        self.finished.emit()

    @Slot(int, float, str)
    def _on_progress(self, generation: int, fraction: float, text: str) -> None:
        if self._current(generation):
            self.progressChanged.emit(fraction, text)

    @Slot(int, object)
    def _on_done(self, generation: int, out: object) -> None:
        if self._current(generation):
            if self._state.is_cancelled():  # cancelled after it had sent its result: a
                self._on_cancelled(generation)  # stale result, never shown
                return
            self._state = None
            self.resultReady.emit(out)
            self.finished.emit()

    @Slot(int, object, str)
    def _on_failed(self, generation: int, exc: object, tb: str) -> None:
        if self._current(generation):
            self._state = None
            self.errorOccurred.emit(exc, tb)
            self.finished.emit()

    @Slot(int)
    def _on_cancelled(self, generation: int) -> None:
        if self._current(generation):
            self._state = None
            self.cancelled.emit()
            self.finished.emit()
