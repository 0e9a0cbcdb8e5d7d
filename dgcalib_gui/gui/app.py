"""``dgcalib-gui [PROJECT] [--run] [--screenshot OUT.png] [--tab N] [--residuals VIEW]``.

The desktop application.

Start-up hygiene (silx style): the arguments are parsed before Qt is imported,
numbers use the C locale (decimal point), Ctrl-C in the terminal quits (a
timer lets Python see the signal), and uncaught exceptions go to a dialog and
the log instead of killing the application.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

SCREENSHOT_SIZE = (1400, 900)
#: The keys of result_view.RESIDUAL_VIEWS (not imported here: no Qt before the arguments).
RESIDUAL_VIEW_KEYS = ("enu", "enu-direction", "track")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    p = argparse.ArgumentParser(prog="dgcalib-gui",
                                description="GPS/IMU boresight calibration: the desktop tool.")
    p.add_argument("project", nargs="?", help="project file (.dgcal) to open")
    p.add_argument("--run", action="store_true", help="calibrate as soon as the project is open")
    p.add_argument("--screenshot", metavar="OUT.png",
                   help=f"render the window at {SCREENSHOT_SIZE[0]}x{SCREENSHOT_SIZE[1]} to a "
                        "PNG once the project is loaded (and calibrated with --run), then exit")
    p.add_argument("--tab", type=int, default=0,
                   help="plot tab shown in the screenshot (0 angles, 1 centres, 2 plan)")
    p.add_argument("--residuals", choices=RESIDUAL_VIEW_KEYS, default="enu",
                   help="components of the projection-centre residuals (tab 1): enu, "
                        "enu-direction (strips coloured by flight direction), track "
                        "(along-track, across-track, dU)")
    p.add_argument("--results-tab", type=int, default=0,
                   help="results tab shown in the screenshot (0 strips, 1 blocks, 2 system, "
                        "3 cameras of a rig)")
    p.add_argument("--version", action="version", version=f"dgcalib-gui {__version__}")
    return p


#: Qt messages that say nothing to a user: the offscreen platform (the screenshot
#: runs) cannot propagate size hints, which a window never needs there.
QUIET_QT_MESSAGES = ("This plugin does not support propagateSizeHints",)


def garbage_collected_in_gui_thread():
    """Python's garbage collected in the GUI thread only, on a timer (keep the object).

    A widget collected in a worker thread (where the calibration allocates) has its
    deletion deferred to the GUI thread by PySide6, which can then run inside another
    widget's destruction and deadlock on Qt's connection lock.
    """
    from pyqtgraph.util.garbage_collector import GarbageCollector

    return GarbageCollector(interval=1.0)


def _qt_message(mode, context, message: str) -> None:
    """Qt's messages on stderr, as Qt writes them, but for :data:`QUIET_QT_MESSAGES`."""
    if not message.startswith(QUIET_QT_MESSAGES):
        sys.stderr.write(message + "\n")


def set_app_icon(app) -> None:
    """The application's icon on ``app`` (its windows inherit it) and its desktop entry.

    The desktop file name ties the windows to ``resources/<APP_ID>.desktop`` (Wayland
    takes the window's icon and name from it).
    """
    from ..resource_files import APP_ID
    from .icons import app_icon

    app.setDesktopFileName(APP_ID)
    app.setWindowIcon(app_icon())


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.screenshot and args.project is None:
        print("dgcalib-gui: --screenshot needs a PROJECT", file=sys.stderr)
        return 2
    os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

    from PySide6.QtCore import QLocale, QTimer, qInstallMessageHandler
    from PySide6.QtWidgets import QApplication

    qInstallMessageHandler(_qt_message)
    QLocale.setDefault(QLocale.c())
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setOrganizationName("dgcalib")
    app.setApplicationName("dgcalib-gui")
    app.setApplicationDisplayName("dgcalib")
    set_app_icon(app)

    from .main_window import MainWindow

    collector = garbage_collected_in_gui_thread()  # noqa: F841 - kept for the loop's life
    window = MainWindow(remember_layout=not args.screenshot)
    window.residual_view.setCurrentIndex(window.residual_view.findData(args.residuals))
    window.results.tabs.setCurrentIndex(args.results_tab)
    previous_hook = sys.excepthook
    sys.excepthook = window.handle_exception
    signal.signal(signal.SIGINT, lambda *_: app.quit())
    from ..io.atomic import install_signal_cleanup

    install_signal_cleanup()  # SIGTERM, SIGINT: no half-written export left behind
    tick = QTimer()
    tick.timeout.connect(lambda: None)  # lets the interpreter run and see SIGINT
    tick.start(200)

    status = {"code": 0}
    if args.screenshot:
        window.resize(*SCREENSHOT_SIZE)
        shooter = _Screenshot(window, args.screenshot, args.tab, status)
        window.resultApplied.connect(shooter.shoot)
        window.runner.errorOccurred.connect(shooter.fail_error)
        window.runner.cancelled.connect(shooter.fail)
        window.show_error = _print_error  # no modal dialog in a batch run
    window.show()
    if args.project:
        if not window.open_project(args.project, run_calibration=args.run):
            if args.screenshot:
                return 2
    elif args.run:
        print("dgcalib-gui: --run needs a PROJECT", file=sys.stderr)
    try:
        app.exec()
    finally:
        sys.excepthook = previous_hook
    return status["code"]


def _print_error(parent, title: str, text: str, details: str = "") -> None:
    print(f"dgcalib-gui: {title}: {text}", file=sys.stderr)


def _make_screenshot_class():
    from PySide6.QtCore import QObject, QTimer, Slot
    from PySide6.QtWidgets import QApplication

    class Screenshot(QObject):
        """Waits for the result, renders the window, writes the PNG and quits."""

        def __init__(self, window, path: str, tab: int, status: dict) -> None:
            super().__init__(window)
            self.window, self.path, self.tab, self.status = window, path, tab, status

        @Slot(object)
        def shoot(self, out) -> None:
            self.window.tabs.setCurrentIndex(self.tab)
            self.window.resize(*SCREENSHOT_SIZE)
            self.window._default_docks()
            QTimer.singleShot(150, self._write)

        @Slot()
        def _write(self) -> None:
            QApplication.processEvents()
            if any(plot.prerender_pending() for plot in self.window.plots.values()):
                QTimer.singleShot(20, self._write)  # a plot still draws its layers
                return
            image = self.window.grab().toImage()
            w, h = SCREENSHOT_SIZE
            if image.width() != w or image.height() != h:
                image = image.scaled(w, h)
            folder = os.path.dirname(os.path.abspath(self.path))
            os.makedirs(folder, exist_ok=True)
            if not image.save(self.path, "PNG"):
                print(f"dgcalib-gui: cannot write {self.path}", file=sys.stderr)
                self.status["code"] = 1
            else:
                print(f"written: {self.path}")
            self.window.setWindowModified(False)
            self.window.close()
            QApplication.quit()

        @Slot(object, str)
        def fail_error(self, exc, tb: str) -> None:
            self.fail()

        @Slot()
        def fail(self) -> None:
            self.status["code"] = 1
            self.window.setWindowModified(False)
            self.window.close()
            QApplication.quit()

    return Screenshot


def _Screenshot(window, path: str, tab: int, status: dict):  # noqa: N802
    return _make_screenshot_class()(window, path, tab, status)


if __name__ == "__main__":
    sys.exit(main())
