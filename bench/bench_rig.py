"""Benchmark: the calibration of a five-head rig against one camera with as many images.

Usage: ``python bench/bench_rig.py [--images N] [--runs R] [--cli] [--cache DIR]``.

Two cases of ``N`` images (default 100,000), simulated once (in memory, seeded):

- ``one camera``: :func:`~dgcalib_gui.simulation.block.simulate_n_images` (strips
  of 100 images re-flying 40 lines);
- ``rig (5 heads)``: the same kind of flight with ``N / 5`` exposures
  (:mod:`dgcalib_gui.simulation.rig`, the Maltese-cross rig: nadir and four
  45-degree obliques), every exposure giving one image per head.

Each run is ``calibrate(obs, settings)`` in this process (frames, per-image
misalignments, strips, outlier rules, estimates, system estimate with the lever
arm(s) and per-strip shifts, diagnostics, and for the rig the per-head runs and the
rig check); the two cases alternate, the table gives the median and the fastest of
``R`` runs and the ratio rig / one camera of the medians (issue 19: at most 1.5).

``--cli`` adds the end-to-end ``dgcalib calibrate`` of both as projects (files
written once into ``--cache``; fresh process per run, as ``bench_calibrate.py``),
when the project reader knows ``cameras``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SEED = 20261217


def cases(n: int):
    """``(name, observations, settings)`` of the two cases."""
    import numpy as np

    from dgcalib_gui.core.calibration import CalibrationSettings
    from dgcalib_gui.core.frames import ecef_to_geodetic
    from dgcalib_gui.core.geometry import FrameSettings, Observations
    from dgcalib_gui.core.rig import CameraSettings
    from dgcalib_gui.core.system import SystemSettings
    from dgcalib_gui.simulation.block import SimConfig, simulate_n_images
    from dgcalib_gui.simulation.rig import RigConfig, rig_observations, simulate_rig

    system = SystemSettings(shift="strip", lever_arm=True, dc=False)
    one = simulate_n_images(n, seed=SEED)
    cfg = one.config
    obs1 = Observations(one.image_id, one.time_s, one.pc_at_m, one.opk_at_rad,
                        ecef_to_geodetic(one.nav_ecef_m), one.rph_imu_rad)
    s1 = CalibrationSettings(frame=FrameSettings("grid", cfg.crs), mounting=one.mounting,
                             lever_camera_m=cfg.lever_cam_m, lever_gnss_m=cfg.lever_gnss_m,
                             system=system)
    exposures = n // 5
    n_strips = -(-exposures // 100)
    block = SimConfig(n_strips=n_strips, images_per_strip=100, n_cross_strips=0,
                      n_lines=min(40, n_strips), n_images=exposures, seed=SEED, n_gross=3)
    rig = simulate_rig(RigConfig(block, seed=SEED))
    obs5 = rig_observations(rig)
    s5 = CalibrationSettings(
        frame=FrameSettings("grid", cfg.crs), lever_gnss_m=cfg.lever_gnss_m, system=system,
        cameras=[CameraSettings(h.id, h.mounting, h.lever_cam_m) for h in rig.heads])
    assert len(obs5) == 5 * exposures and np.unique(obs5.image_id).size == len(obs5)
    return [("one camera", obs1, s1), ("rig (5 heads)", obs5, s5)]


def time_cases(n: int, runs: int, log=print) -> list[tuple[str, int, list[float]]]:
    from dgcalib_gui.core.calibration import calibrate

    t = time.perf_counter()
    todo = cases(n)
    log(f"simulated {n:,} images per case in {time.perf_counter() - t:.1f} s")
    for _, obs, st in todo:  # warm-up (imports, first allocations)
        calibrate(obs, st)
    times: dict[str, list[float]] = {name: [] for name, _, _ in todo}
    for _ in range(runs):
        for name, obs, st in todo:
            t = time.perf_counter()
            calibrate(obs, st)
            times[name].append(time.perf_counter() - t)
    return [(name, len(obs), times[name]) for name, obs, _ in todo]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=100_000)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args(argv)
    rows = time_cases(args.images, args.runs)
    print("| case | images | runs | median (s) | min (s) |")
    print("|---|---|---|---|---|")
    for name, n, ts in rows:
        print(f"| {name} | {n:,} | {len(ts)} | {statistics.median(ts):.3f} | {min(ts):.3f} |")
    ratio = statistics.median(rows[1][2]) / statistics.median(rows[0][2])
    print(f"\nrig / one camera (medians): {ratio:.2f} (issue 19: at most 1.5)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
