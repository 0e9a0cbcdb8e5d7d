"""Benchmark: ``dgcalib calibrate`` end to end on blocks of 1,000 to 1,000,000 images.

Usage: ``python bench/bench_calibrate.py [--sizes N ...] [--runs N] [--cache DIR]
[--no-sbet] [--no-gui]``.

Each block is simulated (``simulate_n_images(n, seed=SEED)``: strips of 100
images re-flying 40 lines, three gross errors) and written once as a project
(``project.dgcal``, ``at_eo.txt``, ``gnss_imu.txt``) into the cache folder
(default ``$XDG_CACHE_HOME/dgcalib-bench`` or ``~/.cache/dgcalib-bench``), so
reruns do not regenerate it. Each run is a fresh process ``python -m
dgcalib_gui.cli calibrate PROJECT -o OUT``: process start, imports, reading both
text files, frames, estimation, outliers, per-strip figures, system
calibration, writing the calibration file and the summary. Wall time is
measured around the child process; its peak resident memory is the child's
``ru_maxrss`` from ``os.wait4``. One untimed warm-up run per case puts the
files in the page cache (as in ``bench_sbet.py``, the figures are for files in
the page cache, not a cold disk).

Prints one table: median wall time over the runs, the fastest run, the median
CPU time (user + system: steadier than wall time on a loaded machine), peak RSS
(the largest over the runs) and images per second (from the median wall time). The SBET
row is ``bench_sbet.run`` (720,000 records + 20,000 events, its own fresh
processes); the GUI row runs ``bench/bench_gui.py --json`` once (offscreen, its
own figures: open + calibrate time, longest event-loop stall, strip toggle
replot) when that script exists, else it is a placeholder.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = Path(__file__).resolve().parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SEED = 20261213
#: Bump when the generated files change (simulator or project layout), to
#: invalidate the cache.
CACHE_VERSION = 1
DEFAULT_SIZES = (1_000, 10_000, 100_000, 1_000_000)


@dataclass
class Row:
    """One line of the table."""

    case: str
    runs: int
    median_s: float | None
    min_s: float | None
    cpu_s: float | None
    peak_rss_mib: float | None
    per_s: float | None
    unit: str = "images/s"
    note: str = ""

    def cells(self) -> list[str]:
        def f(v, fmt):
            return "-" if v is None else format(v, fmt)
        return [self.case, str(self.runs) if self.runs else "-", f(self.median_s, ".3f"),
                f(self.min_s, ".3f"), f(self.cpu_s, ".2f"), f(self.peak_rss_mib, ".0f"),
                "-" if self.per_s is None else f"{self.per_s:,.0f} {self.unit}", self.note]


HEADER = ["case", "runs", "median wall (s)", "min (s)", "CPU (s)", "peak RSS (MiB)",
          "throughput",
          "note"]


def default_cache() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "dgcalib-bench"


def project_dict(sim, what: str = "benchmark block") -> dict:
    """The project file of a simulated block (same layout as the sample projects)."""
    cfg = sim.config
    return {
        "dgcalib_project": 1,
        "name": f"{what}, {sim.n_images} images (simulated, seed {cfg.seed})",
        "crs": cfg.crs,
        "at": {"path": "at_eo.txt", "format": "opk", "frame": cfg.at_frame,
               "angle_unit": "deg"},
        "navigation": {"path": "gnss_imu.txt", "format": "text", "crs": cfg.crs,
                       "angle_unit": "deg"},
        "mounting": [list(r) for r in cfg.mounting],
        "lever_arm": {"gnss_antenna_m": list(cfg.lever_gnss_m),
                      "camera_m": list(cfg.lever_cam_m)},
        "strips": {"mode": "auto", "max_gap_s": 30, "max_turn_deg": 30, "disabled": []},
        "images": {"exclude": [], "include": []},
        "outliers": {"k": 3.0},
        "method": "iterated",
    }


def ensure_block(n: int, cache: Path, seed: int = SEED, log=print, prefix: str = "block",
                 what: str = "benchmark block") -> Path:
    """The project file of the ``n``-image block, generated into ``cache`` once."""
    folder = cache / f"{prefix}_{n}_seed{seed}_v{CACHE_VERSION}"
    project = folder / "project.dgcal"
    if (folder / "complete").is_file() and project.is_file():
        return project
    from dgcalib_gui.simulation.block import simulate_n_images, write_at_file, write_nav_file

    folder.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    sim = simulate_n_images(n, seed=seed)
    write_at_file(sim, folder / "at_eo.txt")
    write_nav_file(sim, folder / "gnss_imu.txt")
    project.write_text(json.dumps(project_dict(sim, what), indent=2) + "\n",
                       encoding="utf-8")
    (folder / "complete").write_text("ok\n", encoding="utf-8")
    log(f"generated {n} images in {time.perf_counter() - t:.1f} s: {folder}")
    return project


#: The speed-only code paths and the variables that turn each off in the children
#: (``--plain``): the bulk text tokenizer (plain path: ``np.loadtxt``) and the
#: column-wise JSON writer of the calibration file (plain path: ``json.dumps`` per image).
PLAIN_SWITCHES = {"readers": "DGCALIB_PLAIN_READERS", "json": "DGCALIB_PLAIN_JSON"}
PLAIN_ENV: dict[str, str] = {}


def child_env(cache: Path) -> dict[str, str]:
    """The environment of the timed children: this checkout first on the path, and
    bytecode cached as an installed program has it.

    An install (pip) compiles the package's bytecode once; some environments (this
    project's machine among them) set ``PYTHONDONTWRITEBYTECODE=1``, which would make
    every run compile the package from source again (about 0.15 s). The children
    write and reuse their bytecode under ``cache/pycache`` (``PYTHONPYCACHEPREFIX``);
    the warm-up run writes it.
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(cache / "pycache")
    env.update(PLAIN_ENV)
    return env


def run_once(project: Path, output: Path) -> tuple[float, float, float]:
    """One fresh ``dgcalib calibrate``: wall time (s), CPU time (user + system, s) and
    peak RSS (MiB) of the child."""
    cmd = [sys.executable, "-m", "dgcalib_gui.cli", "calibrate", str(project), "-o", str(output)]
    env = child_env(project.parent.parent)
    with tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        # in this checkout's folder: `-m` puts the working folder first on the path, so
        # a run started from another checkout would time that one's code
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env, cwd=ROOT)
        _, status, usage = os.wait4(proc.pid, 0)  # this child's own rusage
        wall = time.perf_counter() - t
        proc.returncode = code = os.waitstatus_to_exitcode(status)
        if code != 0:
            err.seek(0)
            raise RuntimeError(f"{' '.join(cmd)} failed ({code}):\n"
                               + err.read().decode(errors="replace"))
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0  # KiB on Linux


def bench_block(n: int, runs: int, cache: Path, warmup: int = 1, log=print) -> Row:
    project = ensure_block(n, cache, log=log)
    output = project.with_name("out.calibration.json")
    for _ in range(warmup):
        run_once(project, output)
    walls, cpus, peaks = [], [], []
    for _ in range(runs):
        w, c, p = run_once(project, output)
        walls.append(w)
        cpus.append(c)
        peaks.append(p)
    med = statistics.median(walls)
    return Row(f"calibrate {n:,} images", runs, med, min(walls), statistics.median(cpus),
               max(peaks), n / med)


def bench_sbet_row(runs: int) -> Row:
    sys.path.insert(0, str(BENCH))
    import bench_sbet

    r = bench_sbet.run(runs=runs)
    return Row(f"SBET {r['records']:,} records + {r['events']:,} events", r["runs"],
               r["median_s"], r["min_s"], None, r["peak_rss_mib"], r["events"] / r["median_s"],
               unit="events/s",
               note=f"load_trajectory_navigation only; RSS after imports "
                    f"{r['import_rss_mib']:.0f} MiB")


def _wait(proc: subprocess.Popen, timeout_s: float):
    """``os.wait4`` of ``proc`` (status, rusage), killing it after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            return status, usage
        if time.monotonic() > deadline:
            proc.kill()
            _, status, usage = os.wait4(proc.pid, 0)
            return status, usage
        time.sleep(0.05)


def bench_gui_rows(cache: Path, timeout_s: float = 600.0, log=print) -> list[Row]:
    """The GUI engineer's case (``bench/bench_gui.py --json``, one fresh offscreen
    process, killed after ``timeout_s``); a placeholder row when the script is
    absent or fails."""
    path = BENCH / "bench_gui.py"
    case = "GUI 100,000-image project (offscreen)"
    if not path.is_file():
        return [Row(case, 0, None, None, None, None, None, note="see bench/bench_gui.py")]
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen",
           "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        proc = subprocess.Popen([sys.executable, str(path), "--json", "--cache", str(cache)],
                                stdout=out, stderr=err, env=env)
        status, usage = _wait(proc, timeout_s)
        wall = time.perf_counter() - t
        proc.returncode = code = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        lines = out.read().decode(errors="replace").splitlines()
        error = err.read().decode(errors="replace").strip().splitlines()[-1:]
        if wall > timeout_s:
            error = [f"killed after {timeout_s:.0f} s"]
    try:
        if code != 0:
            raise ValueError(f"exit {code}: {' '.join(error)}")
        fig = json.loads(lines[-1])
    except (ValueError, IndexError) as exc:
        log(f"bench_gui.py: {exc}")
        return [Row(case, 0, None, None, None, None, None,
                    note=f"see bench/bench_gui.py (failed here: {exc})"[:160])]
    log(f"bench_gui.py: {wall:.1f} s in all")
    return [Row(f"GUI {fig['images']:,}-image project (offscreen)", 1,
                fig["open_calibrate_s"], None, usage.ru_utime + usage.ru_stime,
                usage.ru_maxrss / 1024.0, fig["images"] / fig["open_calibrate_s"],
                note=f"open + calibrate; longest event-loop stall {fig['stall_open_ms']:.0f} "
                     f"ms; strip toggle replot {fig['toggle_replot_ms']:.0f} ms, to new "
                     f"result {fig['toggle_result_ms']:.0f} ms, stall while toggling "
                     f"{fig['stall_toggle_ms']:.0f} ms (CPU and RSS: whole process)")]


def format_table(rows: list[Row]) -> str:
    """A Markdown table."""
    cells = [HEADER] + [r.cells() for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(HEADER))]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(row, widths)) + " |"
             for row in cells]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES))
    ap.add_argument("--runs", type=int, default=5, help="timed runs per case (default 5)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed runs first (default 1)")
    ap.add_argument("--cache", type=Path, default=None, help="folder of the generated blocks")
    ap.add_argument("--no-sbet", action="store_true", help="leave out the SBET case")
    ap.add_argument("--no-gui", action="store_true", help="leave out the GUI row")
    ap.add_argument("--gui-timeout", type=float, default=600.0,
                    help="seconds before bench_gui.py is stopped (default 600)")
    ap.add_argument("--plain", nargs="+", choices=sorted(PLAIN_SWITCHES), default=[],
                    help="run the children with these speed-only paths turned off (the plain "
                    "paths they replace), to measure what each gains end to end")
    a = ap.parse_args(argv)
    PLAIN_ENV.update({PLAIN_SWITCHES[p]: "1" for p in a.plain})
    cache = a.cache or default_cache()

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    rows = []
    for n in a.sizes:
        rows.append(bench_block(n, a.runs, cache, a.warmup, log=log))
        log(" | ".join(rows[-1].cells()))
    if not a.no_sbet:
        rows.append(bench_sbet_row(a.runs))
    if not a.no_gui:
        rows.extend(bench_gui_rows(cache, a.gui_timeout, log=log))
    print(f"# dgcalib benchmark, {time.strftime('%Y-%m-%d')}, Python "
          f"{sys.version.split()[0]}, {os.cpu_count()} CPUs"
          + (f"; plain paths: {', '.join(a.plain)}" if a.plain else ""))
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
