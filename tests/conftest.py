"""Shared fixtures: where the sample projects and the real data live."""

import os
import sys
import threading
from pathlib import Path

# Byte code cached (__pycache__, git-ignored) even where the environment says not to
# (PYTHONDONTWRITEBYTECODE): else each xdist worker and each of the tests' CLI and GUI
# subprocesses compiles every module again, and pytest rewrites every test module's
# asserts on every run (together a fifth of the suite's CPU time here).
sys.dont_write_bytecode = False
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)

# The GUI tests need no display; without one Qt would abort.
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# Preferences of their own: a test run never touches the user's recent files and layout
# (gui/preferences.py; a fixture may still point QSettings at its own folder).
import tempfile  # noqa: E402

os.environ["DGCALIB_SETTINGS_DIR"] = tempfile.mkdtemp(prefix="dgcalib-test-settings-")

import pytest  # noqa: E402

from dgcalib_gui.errors import Cancelled  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SAMPLES = REPO / "sample_projects"
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    if not SHARED_DATA.is_dir():
        pytest.skip("../shared/data is not here")
    return SHARED_DATA


def sample_project(name: str) -> Path:
    return SAMPLES / name / "project.dgcal"


def slow_calibrate(obs, settings, progress=None, is_cancelled=None, geometry=None):
    """Stands in for the engine: reports progress until cancelled (at most 10 s)."""
    wait = threading.Event()
    for k in range(1000):
        if is_cancelled():
            raise Cancelled()
        progress(min(k / 100, 0.99), "waiting")
        wait.wait(0.01)
    raise AssertionError("never cancelled")


# ---- GUI test fixtures (Qt is imported only when a GUI test asks for them) ----
def copy_sample(tmp_path: Path, name: str = "oeepe_c1_5000") -> Path:
    """A copy of a sample project in ``tmp_path``; its ``project.dgcal``."""
    import shutil

    src = SAMPLES / name
    if not (src / "project.dgcal").exists():
        pytest.skip(f"sample project {name} not available")
    dest = tmp_path / name
    shutil.copytree(src, dest)
    return dest / "project.dgcal"


@pytest.fixture
def private_qsettings(tmp_path, monkeypatch):
    """QSettings in ``tmp_path``: the developer's own settings stay untouched."""
    from PySide6.QtCore import QSettings

    folder = tmp_path / "qsettings"
    folder.mkdir(exist_ok=True)
    monkeypatch.setenv("DGCALIB_SETTINGS_DIR", str(folder))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(folder))


def new_window(qtbot, register: bool = True):
    """A shown main window without a remembered layout; ``register=False`` leaves it out
    of qtbot's clean-up (a test that lets it go as a crash would)."""
    from dgcalib_gui.gui.main_window import MainWindow

    w = MainWindow(remember_layout=False)
    w.rerun_timer.setInterval(0)  # an edit reruns at once (the delay is for clicking)
    if register:
        qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


def module_window():
    """A shown 1400x900 main window for the tests of one module (a generator: yields it
    once, then closes it): errors recorded in ``w.errors``, closing discards, an edit
    reruns at once."""
    from dgcalib_gui.gui.main_window import MainWindow

    w = MainWindow(remember_layout=False)
    w.ask_save_changes = lambda *a: "discard"
    w.errors = []
    w.show_error = lambda *a, **k: w.errors.append(a)
    w.rerun_timer.setInterval(0)  # (the edits' debounce is not what these tests are about)
    w.resize(1400, 900)
    w.show()
    yield w
    w.runner.abandon()
    w.setWindowModified(False)
    w.close()


@pytest.fixture
def project_path(tmp_path) -> Path:
    return copy_sample(tmp_path)


@pytest.fixture
def errors(monkeypatch, private_qsettings) -> list:
    """The main window's error dialogs, recorded instead of shown; close discards."""
    from dgcalib_gui.gui.main_window import MainWindow

    found: list = []

    def show_error(cls, parent, title, text, details=""):
        found.append((title, text))

    monkeypatch.setattr(MainWindow, "show_error", classmethod(show_error))
    monkeypatch.setattr(MainWindow, "ask_save_changes", classmethod(lambda cls, parent: "discard"))
    return found


@pytest.fixture
def window(qtbot, errors):
    """A shown 1400x900 main window; its worker is abandoned at the end."""
    from dgcalib_gui.gui.main_window import MainWindow

    w = MainWindow()
    w.rerun_timer.setInterval(0)  # an edit reruns at once (the delay is for clicking)
    qtbot.addWidget(w)
    w.resize(1400, 900)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.runner.abandon()


@pytest.fixture(autouse=True)
def _garbage_collected_in_the_main_thread(request):
    """No automatic garbage collection during a GUI test (one with ``qtbot``); its
    garbage is collected in the main thread when it ends (as the application does:
    gui/app.py). Other tests make no Qt objects and are left alone (a full collection
    costs some 70 ms with Qt loaded).

    Left to Python's cyclic collector, a window of an earlier test may be collected in
    a calibration worker thread; PySide6 then defers its deletion to the main thread,
    where it can run inside another widget's destruction and deadlock on Qt's
    connection lock (seen with PySide6 6.12: test_toggle_image_from_tree hung).
    """
    import gc

    if "qtbot" not in request.fixturenames:
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.collect()
        gc.enable()
