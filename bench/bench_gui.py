"""Benchmark: the GUI with a large project, offscreen. Does the event loop ever freeze?

Usage: ``QT_QPA_PLATFORM=offscreen python bench/bench_gui.py [--images N] [--toggles N]``.

A block of ``N`` images (default 100,000; ``simulate_n_images(N, seed=SEED)``,
strips of 100 images) is written once into a cache folder (``--cache``) as an AT
file, a navigation file and a ``project.dgcal``. Then, in this process, the main
window is shown at 1400x900 (offscreen platform) and a ``QTimer`` ticking every
``TICK_MS`` records the gaps between its ticks while

1. the project is opened and calibrated (``open_project(path, run_calibration=True)``)
   until the result is shown and the plots have been painted once;
2. a strip is switched off and on again ``--toggles`` times from the tree's
   check box: the *replot* time is from the click (``setData`` on the model) to
   the end of the next paint of the plot view (the strip drawn faded, or again
   in its colour; a view holds its paint while it draws its layers, so this is
   the paint that shows the change), the *new result* time to the end of the
   last paint after the rerun's result is shown (debounce of ``RERUN_DELAY_MS``
   included; after a run longer than ``AUTO_RERUN_MAX_S`` the window does not
   rerun by itself, and the benchmark presses Run as the user would).

The empty window's first paint (start-up, 25-45 ms here, the same for any project) is
left to finish before the project is opened and reported apart (``stall_startup_ms``,
JSON). The longest gap between two ticks is the longest the event loop was blocked
(reported in ms, the tick interval included); ``stall_open_cpu_ms`` and
``stall_toggle_cpu_ms`` (JSON) are the largest CPU times of the GUI thread between
two ticks: on a busy machine the gaps also hold the time other processes had the
core. The *angle plot* column says
how Fig. 5 drew the block: ``boxes`` (the per-strip distribution view above
``plot_stats.DISTRIBUTION_MIN_IMAGES`` images: box plots, the points beyond
the whiskers and the markers) or ``points``; a block above that threshold
drawn as points is an error. Prints one Markdown table row (and ``--json`` the
figures as JSON). ``--stalls`` also prints to stderr the longest gaps with the
step of showing the result that ran in them (``MainWindow._apply_*`` and the
plots' layer turns), to find what blocks.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_calibrate  # noqa: E402  (the shared cache folder and project layout)

SEED = 7
TICK_MS = 5
TIMEOUT_S = float(os.environ.get("BENCH_GUI_TIMEOUT_S", 300))
HEADER = ("| case | open + calibrate (s) | longest stall (ms) | strip toggle replot (ms) "
          "| toggle to new result (ms) | stall while toggling (ms) | angle plot |")
RULE = "|---|---:|---:|---:|---:|---:|---|"


def ensure_project(n: int, cache: Path, seed: int = SEED) -> Path:
    """The ``project.dgcal`` of the ``n``-image block, generated into ``cache`` once."""
    return bench_calibrate.ensure_block(
        n, cache, seed, log=lambda text: print(text, file=sys.stderr), prefix="gui_block",
        what="GUI benchmark block")


def measure(project: Path, toggles: int = 3, stalls: bool = False) -> dict:
    """Open, calibrate and toggle a strip in a shown main window; the figures in ms / s."""
    import pyqtgraph as pg  # noqa: TID251 (a GUI benchmark)
    from PySide6.QtCore import QEventLoop, QLocale, QObject, Qt, QTimer, Slot  # noqa: TID251
    from PySide6.QtWidgets import QApplication  # noqa: TID251

    from dgcalib_gui.gui.main_window import MainWindow

    QLocale.setDefault(QLocale.c())
    app = QApplication.instance() or QApplication([])

    class Meter(QObject):
        """Gaps between the ticks of a precise timer: the event loop's stalls."""

        def __init__(self) -> None:
            super().__init__()
            self.timer = QTimer(self)
            self.timer.setTimerType(Qt.TimerType.PreciseTimer)
            self.timer.setInterval(TICK_MS)
            self.timer.timeout.connect(self.tick)
            self.gaps: list[tuple[float, str]] = []  # (with --stalls: every long gap)
            self.reset()

        def reset(self) -> None:
            self.last = time.perf_counter()
            self.last_cpu = time.thread_time()
            self.max_gap = 0.0
            self.max_cpu = 0.0
            self.doing = ""

        @Slot()
        def tick(self) -> None:
            now, cpu = time.perf_counter(), time.thread_time()
            self.max_gap = max(self.max_gap, now - self.last)
            # the GUI thread's own CPU time in the gap: without the time another
            # process had the core (a loaded machine) or another thread the GIL
            self.max_cpu = max(self.max_cpu, cpu - self.last_cpu)
            if stalls and now - self.last > 0.03:
                self.gaps.append((now - self.last, f"(cpu {1000 * (cpu - self.last_cpu):.0f} "
                                                   f"ms) " + (self.doing or "?")))
            self.doing = ""
            self.last, self.last_cpu = now, cpu

    # the end of each paint of a plot view (every item of the visible plot drawn):
    # "the plots are drawn"
    painted = {"t": 0.0, "n": 0}
    original_paint = pg.GraphicsView.paintEvent

    def paint(self, *args, **kwargs):
        result = original_paint(self, *args, **kwargs)
        painted["t"] = time.perf_counter()
        painted["n"] += 1
        return result

    pg.GraphicsView.paintEvent = paint

    def spin_until(condition, timeout_s: float = TIMEOUT_S) -> None:
        loop = QEventLoop()
        poll = QTimer()
        poll.setInterval(1)
        poll.timeout.connect(lambda: condition() and loop.quit())
        poll.start()
        deadline = QTimer()
        deadline.setSingleShot(True)
        deadline.timeout.connect(loop.quit)
        deadline.start(int(timeout_s * 1000))
        loop.exec()
        poll.stop()
        if not condition():
            raise TimeoutError("the GUI did not get there in time")

    try:  # the recovery copy of the data-safety feature: no modal question here
        from dgcalib_gui.gui import recovery

        recovery.RecoveryFile.ask_restore = classmethod(lambda cls, *a: False)
        recovery.recovery_path(project).unlink(missing_ok=True)
    except ImportError:
        recovery = None
    results: list = []
    from dgcalib_gui.gui.app import garbage_collected_in_gui_thread

    collector = garbage_collected_in_gui_thread()  # noqa: F841 - as dgcalib-gui runs it
    if stalls:  # the plots' layer turns (before the window connects its timers)
        from dgcalib_gui.gui import plot_prerender

        layers = plot_prerender.PrerenderMixin._prerender_next

        def timed_layers(self):
            t = time.perf_counter()
            layers(self)
            ms = 1000 * (time.perf_counter() - t)
            meter.doing += f"layers({type(self).__name__}) {ms:.0f}ms; "
        plot_prerender.PrerenderMixin._prerender_next = timed_layers
        from dgcalib_gui.gui import turns

        next_turn = turns.Turns._next

        def timed_turn(self):
            what = (self._chores[0] if self._chores else
                    self._steps[0][1] if self._steps else None)
            name = getattr(what, "__qualname__", "?").replace(".<locals>.<lambda>", "")
            t = time.perf_counter()
            next_turn(self)
            ms = 1000 * (time.perf_counter() - t)
            if ms >= 1:
                meter.doing += f"turn {name} {ms:.0f}ms; "
        turns.Turns._next = timed_turn
    window = MainWindow(remember_layout=False)
    window.ask_save_changes = lambda *a: "discard"
    window.show_error = lambda *a, **k: results.append(("error", a[2] if len(a) > 2 else a))
    applied = {"t": 0.0}

    def on_result(out) -> None:
        applied["t"] = time.perf_counter()
        results.append(out)

    window.resultApplied.connect(on_result)
    window.resize(1400, 900)
    window.show()
    meter = Meter()
    if stalls:  # name what ran in each long gap
        def named(obj, name, label):
            original = getattr(obj, name)

            def wrapper(*a, **k):
                t = time.perf_counter()
                r = original(*a, **k)
                meter.doing += f"{label} {1000 * (time.perf_counter() - t):.0f}ms; "
                return r
            setattr(obj, name, wrapper)

        for name in ("_apply_tree_and_log", "_apply_results_panel", "_apply_plots",
                     "_apply_done", "_on_result"):
            named(window, name, name)
        from dgcalib_gui.gui.tree_view import ProjectTreeView

        def timed_tree(name):
            original = getattr(ProjectTreeView, name)

            def wrapper(self, *a):
                t = time.perf_counter()
                r = original(self, *a)
                meter.doing += f"tree {name} {1000 * (time.perf_counter() - t):.0f}ms; "
                return r
            setattr(ProjectTreeView, name, wrapper)

        for name in ("paintEvent", "doItemsLayout"):
            timed_tree(name)
        import gc

        gc_start = {}

        def gc_callback(phase, info):
            if phase == "start":
                gc_start["t"] = time.perf_counter()
            elif "t" in gc_start:
                meter.doing += f"gc {1000 * (time.perf_counter() - gc_start['t']):.0f}ms; "
        gc.callbacks.append(gc_callback)
        paint_view = pg.GraphicsView.paintEvent

        def timed_paint(self, *a, **k):
            t = time.perf_counter()
            r = paint_view(self, *a, **k)
            ms = 1000 * (time.perf_counter() - t)
            meter.doing += f"paint({type(self).__name__}) {ms:.0f}ms; "
            return r
        pg.GraphicsView.paintEvent = timed_paint
    meter.timer.start()
    spin_until(lambda: window.isVisible())

    def painted_after(t: float):
        return lambda: painted["t"] > t

    def settle(ms: int = 400) -> float:
        """Run the loop ``ms`` more (the last steps and paints); the end of the last paint."""
        end = time.perf_counter() + ms / 1000
        spin_until(lambda: time.perf_counter() >= end)
        return max(painted["t"], applied["t"])

    def result_after(k: int):
        return lambda: len(results) > k and getattr(results[-1], "result", None) is not None

    # 0. the empty window's first paint (start-up, before any project: the same for every
    # project, so reported on its own and not in the open's stall)
    settle(300)
    stall_startup = meter.max_gap
    # 1. open + calibrate until the plots are painted
    meter.reset()
    t0 = time.perf_counter()
    window.open_project(project, run_calibration=True)
    spin_until(result_after(0))
    t_open = settle() - t0
    stall_open = meter.max_gap
    stall_open_cpu = meter.max_cpu
    if any(isinstance(r, tuple) for r in results):
        raise RuntimeError(f"the GUI reported an error: {results}")

    # 2. strip toggles
    model = window.tree_model
    replot, recal, stall_toggle, stall_toggle_cpu = [], [], 0.0, 0.0
    for k in range(2 * toggles):
        spin_until(lambda: not window.runner.running and not window.rerun_timer.isActive())
        n_results = len(results)
        meter.reset()
        state = Qt.CheckState.Unchecked if k % 2 == 0 else Qt.CheckState.Checked
        t = time.perf_counter()
        model.setData(model.index(0, 0), state, Qt.ItemDataRole.CheckStateRole)
        spin_until(painted_after(t))
        replot.append(painted["t"] - t)
        if not window.rerun_timer.isActive() and not window.runner.running:
            window.run_calibration()  # no automatic rerun after a long run: press Run
        spin_until(result_after(n_results))
        recal.append(settle() - t)
        stall_toggle = max(stall_toggle, meter.max_gap)
        stall_toggle_cpu = max(stall_toggle_cpu, meter.max_cpu)
    meter.timer.stop()
    if stalls:
        for gap, what in sorted(meter.gaps, reverse=True)[:12]:
            print(f"stall {1000 * gap:.0f} ms: {what}", file=sys.stderr)
    from dgcalib_gui.gui.plot_stats import DISTRIBUTION_MIN_IMAGES

    n_images = int(window.output.data.obs.image_id.shape[0])
    view = "boxes" if window.angle_plot.distribution else "points"
    if n_images > DISTRIBUTION_MIN_IMAGES and view != "boxes":
        raise RuntimeError(f"{n_images} images drawn as points, not as the strips' boxes")
    window.setWindowModified(False)
    window.close()
    pg.GraphicsView.paintEvent = original_paint
    app.processEvents()
    if recovery is not None:
        recovery.recovery_path(project).unlink(missing_ok=True)
    return {
        "images": n_images,
        "stall_startup_ms": 1000 * stall_startup,
        "open_calibrate_s": t_open,
        "stall_open_ms": 1000 * stall_open,
        "stall_open_cpu_ms": 1000 * stall_open_cpu,
        "toggle_replot_ms": 1000 * max(replot),
        "toggle_replot_median_ms": 1000 * statistics.median(replot),
        "toggle_result_ms": 1000 * max(recal),
        "stall_toggle_ms": 1000 * stall_toggle,
        "stall_toggle_cpu_ms": 1000 * stall_toggle_cpu,
        "angle_plot": view,
    }


def row(fig: dict) -> str:
    return (f"| GUI {fig['images']:,} images | {fig['open_calibrate_s']:.2f} "
            f"| {fig['stall_open_ms']:.0f} | {fig['toggle_replot_ms']:.0f} "
            f"| {fig['toggle_result_ms']:.0f} | {fig['stall_toggle_ms']:.0f} "
            f"| {fig['angle_plot']} |")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--images", type=int, default=100_000, help="images in the block")
    p.add_argument("--toggles", type=int, default=3, help="strip off/on pairs to time")
    p.add_argument("--seed", type=int, default=SEED)
    p.add_argument("--cache", type=Path, default=bench_calibrate.default_cache(),
                   help="folder for the generated block (default ~/.cache/dgcalib-bench)")
    p.add_argument("--json", action="store_true", help="also print the figures as JSON")
    p.add_argument("--stalls", action="store_true",
                   help="print the longest gaps and what ran in them (stderr)")
    args = p.parse_args(argv)
    project = ensure_project(args.images, args.cache, args.seed)
    fig = measure(project, args.toggles, args.stalls)
    print(HEADER)
    print(RULE)
    print(row(fig))
    if args.json:
        print(json.dumps(fig))
    return 0


if __name__ == "__main__":
    sys.exit(main())
