"""Benchmark: the project tree's layout of a large project (offscreen, no window).

Usage: ``QT_QPA_PLATFORM=offscreen python bench/bench_tree.py [--images N] [--per-strip K]
[--runs R] [--cameras C] [--json]``.

Times :meth:`dgcalib_gui.gui.project_tree.ProjectTreeModel.set_layout` for ``N`` images
(default 100,000) in strips of ``K`` (default 500): the strips are built, the images are
not (they are fetched lazily when a strip is expanded), so this should stay well under a
second. Then it times the first ``fetchMore`` of one strip. Prints one Markdown table
row (median and worst of ``R`` runs); ``--json`` adds the figures as JSON. ``--cameras C``
(C >= 2): a rig of C heads (images dealt round the heads), the tree's camera level
(:class:`dgcalib_gui.gui.camera_tree.CameraTreeModel`), and the fetch is of one head's strip.

This was a ``< 2.0 s`` assertion in ``tests/test_gui_tree_worker.py`` (issue 15: no wall
time in the tests); the test keeps the laziness check.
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

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

HEADER = "| case | set_layout median (s) | worst (s) | first fetchMore (ms) |"
RULE = "|---|---:|---:|---:|"


def measure(n: int = 100_000, per_strip: int = 500, runs: int = 5, cameras: int = 0) -> dict:
    """Seconds of ``set_layout`` per run and milliseconds of the first ``fetchMore``."""
    import numpy as np
    from PySide6.QtCore import QCoreApplication  # noqa: TID251

    from dgcalib_gui.gui.camera_tree import CameraTreeModel
    from dgcalib_gui.gui.project_tree import ProjectTreeModel
    from dgcalib_gui.io.project import Project

    _app = QCoreApplication.instance() or QCoreApplication([])
    ids = np.char.add("img", np.arange(n).astype(str))
    strip_index = np.arange(n) // per_strip
    strip_ids = [str(s) for s in range(int(strip_index[-1]) + 1)] if n else []
    project = Project({"dgcalib_project": 1, "crs": "EPSG:32632",
                       "at": {"path": "a"}, "navigation": {"path": "b"}})
    camera = None
    if cameras >= 2:
        heads = [f"C{k}" for k in range(cameras)]
        project.data["cameras"] = [{"id": h, "mounting": np.eye(3).tolist()} for h in heads]
        camera = np.array(heads)[np.arange(n) % cameras]
    layout_s, fetch_ms = [], []
    for _ in range(runs):
        model = ProjectTreeModel() if camera is None else CameraTreeModel()
        t0 = time.perf_counter()
        model.set_layout(project, ids, np.arange(n, dtype=float), np.zeros(n), strip_ids,
                         strip_index, **({} if camera is None else {"camera": camera}))
        layout_s.append(time.perf_counter() - t0)
        strip = model.index(0, 0) if camera is None else model.index(0, 0, model.index(0, 0))
        t0 = time.perf_counter()
        model.fetchMore(strip)
        fetch_ms.append(1000.0 * (time.perf_counter() - t0))
    return {"images": n, "per_strip": per_strip, "runs": runs, "cameras": cameras,
            "set_layout_median_s": statistics.median(layout_s),
            "set_layout_worst_s": max(layout_s),
            "fetch_more_median_ms": statistics.median(fetch_ms)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=100_000)
    ap.add_argument("--per-strip", type=int, default=500)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cameras", type=int, default=0, help="a rig of this many heads")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    r = measure(args.images, args.per_strip, args.runs, args.cameras)
    print(HEADER)
    print(RULE)
    print(f"| tree {r['images']:,} images, strips of {r['per_strip']}"
          + (f", {r['cameras']} cameras" if r["cameras"] >= 2 else "")
          + f" | {r['set_layout_median_s']:.3f} | {r['set_layout_worst_s']:.3f} "
          f"| {r['fetch_more_median_ms']:.1f} |")
    if args.json:
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
