"""Benchmark: a one-hour 200 Hz SBET (720,000 records, 98 MB) and 20,000 events.

Usage: ``python bench/bench_sbet.py [--records N] [--events N] [--runs N]``.

The SBET (an analytic steady turn, heading through 0/360 every 10 minutes) and
the events file are generated on the fly into a temporary folder, then each run
starts a fresh Python process that imports dgcalib, calls
``load_trajectory_navigation`` (memory-map, time column, checks, events text,
interpolation, wander range) and reports its wall time and its peak resident
memory. The files are in the page cache (just written): a cold read from disk
adds the disk's time to read the pages around the events and the time column.
Prints the median wall time over the runs and the peak RSS (with the RSS of the
same process just after the imports, for reference).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from dgcalib_gui.simulation.trajectory import (  # noqa: E402
    write_events_file,
    write_synthetic_sbet,
)

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {root!r})
import numpy as np
from dgcalib_gui.io.trajectory import load_trajectory_navigation
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t = time.perf_counter()
nav = load_trajectory_navigation({sbet!r}, {events!r}, format="sbet")
wall = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps(dict(wall_s=wall, peak_kib=peak, import_kib=base,
                      n=int(nav.image_id.shape[0]),
                      left_out=int(nav.facts.left_out_id.shape[0]))))
"""


def run(n_records: int = 720_000, n_events: int = 20_000, runs: int = 5,
        folder: str | None = None) -> dict:
    """Generate the files, time ``runs`` fresh processes; return the figures."""
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        sbet = Path(tmp) / "hour.sbet"
        events = Path(tmp) / "events.txt"
        t0, t1 = write_synthetic_sbet(sbet, n_records)
        rng = np.random.default_rng(1)
        times = np.sort(rng.uniform(t0, t1, n_events))
        ids = np.char.zfill(np.arange(1, n_events + 1).astype(str), 6)
        write_events_file(events, ids, times)
        code = CHILD.format(root=str(ROOT), sbet=str(sbet), events=str(events))
        results = []
        for _ in range(runs):
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True)
            results.append(json.loads(out.stdout.strip().splitlines()[-1]))
        size_mb = sbet.stat().st_size / 1e6
    walls = [r["wall_s"] for r in results]
    return dict(records=n_records, events=n_events, size_mb=size_mb, runs=runs,
                median_s=statistics.median(walls), min_s=min(walls),
                peak_rss_mib=max(r["peak_kib"] for r in results) / 1024,
                import_rss_mib=max(r["import_kib"] for r in results) / 1024,
                interpolated=results[0]["n"], left_out=results[0]["left_out"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=720_000)
    ap.add_argument("--events", type=int, default=20_000)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args(argv)
    r = run(a.records, a.events, a.runs)
    print(f"SBET {r['records']} records ({r['size_mb']:.1f} MB), {r['events']} events "
          f"({r['interpolated']} interpolated, {r['left_out']} left out)")
    print(f"load_trajectory_navigation: median {r['median_s'] * 1000:.0f} ms over "
          f"{r['runs']} runs (min {r['min_s'] * 1000:.0f} ms); peak RSS "
          f"{r['peak_rss_mib']:.0f} MiB (after imports {r['import_rss_mib']:.0f} MiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
