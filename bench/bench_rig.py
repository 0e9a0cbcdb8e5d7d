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

``--cli`` adds the end-to-end ``dgcalib calibrate`` of both as projects, a fresh
process per run (``bench_calibrate.run_once``: reading the files, the calibration,
writing the calibration file and the summary): the one-camera block of
``bench_calibrate.py`` and a rig of as many images (one AT file per head, a navigation
line per image), written once into ``--cache`` (default: ``bench_calibrate``'s).
"""

from __future__ import annotations

import argparse
import json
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


def ensure_rig_project(n: int, cache: Path, log=print) -> Path:
    """The ``n``-image five-head rig as a project in ``cache`` (written once)."""
    from dataclasses import replace

    import numpy as np

    from dgcalib_gui.simulation.block import SimConfig, write_nav_file
    from dgcalib_gui.simulation.rig import RigConfig, simulate_rig, write_rig_at_files

    folder = cache / f"rig5_{n}_seed{SEED}_v1"
    project = folder / "project.dgcal"
    if (folder / "complete").is_file() and project.is_file():
        return project
    folder.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    exposures = n // 5
    n_strips = -(-exposures // 100)
    block = SimConfig(n_strips=n_strips, images_per_strip=100, n_cross_strips=0,
                      n_lines=min(40, n_strips), n_images=exposures, seed=SEED, n_gross=3)
    sim = simulate_rig(RigConfig(block, seed=SEED))
    write_rig_at_files(sim, folder)
    f = sim.flight
    e = np.tile(np.arange(sim.n_exposures), len(sim.heads))
    write_nav_file(replace(f, image_id=np.concatenate([sim.image_ids(h) for h in
                                                       range(len(sim.heads))]),
                           time_s=f.time_s[e], nav_ecef_m=f.nav_ecef_m[e],
                           rph_imu_rad=f.rph_imu_rad[e]), folder / "gnss_imu.txt")
    c = sim.flight.config
    project.write_text(json.dumps({
        "dgcalib_project": 1, "name": f"five-head rig, {n} images (simulated)", "crs": c.crs,
        "at": {"files": [{"camera": h.id, "path": f"at_{h.id}.txt"} for h in sim.heads],
               "format": "opk", "frame": "grid", "angle_unit": "deg"},
        "navigation": {"path": "gnss_imu.txt", "format": "text", "crs": c.crs,
                       "angle_unit": "deg"},
        "cameras": [{"id": h.id, "mounting": h.mounting.tolist(),
                     "lever_arm_m": list(h.lever_cam_m)} for h in sim.heads],
        "lever_arm": {"gnss_antenna_m": list(c.lever_gnss_m)},
        "strips": {"mode": "auto", "max_gap_s": 30, "max_turn_deg": 30},
        "outliers": {"k": 3.0}, "method": "iterated"}, indent=1) + "\n", encoding="utf-8")
    (folder / "complete").write_text("ok\n", encoding="utf-8")
    log(f"generated the {n}-image rig in {time.perf_counter() - t:.1f} s: {folder}")
    return project


def time_cli(n: int, runs: int, cache: Path | None, log=print):
    """Both cases end to end (``bench_calibrate.run_once``): ``(name, walls, cpus)``."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_calibrate as bc

    cache = cache or bc.default_cache()
    projects = [("one camera (CLI)", bc.ensure_block(n, cache, log=log)),
                ("rig (5 heads, CLI)", ensure_rig_project(n, cache, log=log))]
    for _, p in projects:  # warm-up: page cache, bytecode
        bc.run_once(p, p.with_name("out.calibration.json"))
    out = {name: ([], []) for name, _ in projects}
    for _ in range(runs):
        for name, p in projects:
            w, c, _ = bc.run_once(p, p.with_name("out.calibration.json"))
            out[name][0].append(w)
            out[name][1].append(c)
    return [(name, *out[name]) for name, _ in projects]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=100_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cli", action="store_true", help="also end to end (fresh processes)")
    ap.add_argument("--cache", type=Path, default=None)
    args = ap.parse_args(argv)
    if args.cli:
        cli = time_cli(args.images, args.runs, args.cache)
        print("| case | runs | median wall (s) | min (s) | median CPU (s) |")
        print("|---|---|---|---|---|")
        for name, walls, cpus in cli:
            print(f"| {name} | {len(walls)} | {statistics.median(walls):.3f} | "
                  f"{min(walls):.3f} | {statistics.median(cpus):.2f} |")
        med = [[statistics.median(v) for v in row[1:]] for row in cli]
        print(f"\nCLI rig / one camera: wall {med[1][0] / med[0][0]:.2f}, "
              f"CPU {med[1][1] / med[0][1]:.2f}\n")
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
