"""A small simulated three-head rig for the rig io tests (tests/test_rig_io*.py).

The heads are dgcalib_gui.simulation.rig's (one flight: shared navigation, strips and
GNSS shifts; AT noise per head): a nadir head and 45 deg forward and backward
obliques, ids ``1``, ``2``, ``3`` (numbers written as text: a camera column read as a
float would say ``1.0``), image ids ``HEAD_ID`` (``"2_01003"``). The heads are listed
in the project in the order ``1, 3, 2`` (not the AT's ``1, 2, 3``), so that an output
in file order or sorted order is caught.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from dgcalib_gui.simulation.block import SimConfig, nav_positions
from dgcalib_gui.simulation.rig import Head, RigConfig, RigSimulation, simulate_rig

HEADS = (
    Head("1", "nadir", (0.09, -0.01, 0.06), (0.05, -0.02, 0.25)),
    Head("2", "forward", (-0.05, 0.12, 0.03), (0.25, 0.0, 0.20)),
    Head("3", "back", (0.02, 0.04, -0.15), (-0.15, 0.0, 0.20)),
)
NADIR = HEADS[0].mounting
FORWARD = HEADS[1].mounting
PROJECT_ORDER = ("1", "3", "2")
PATTERN = r"(?P<camera>\d)_\d+"
FLIGHT = SimConfig(n_strips=3, images_per_strip=10, n_cross_strips=1, n_gross=0, seed=4)


def simulate(heads=HEADS, seed: int = 7, **flight) -> RigSimulation:
    return simulate_rig(RigConfig(block=replace(FLIGHT, **flight), heads=tuple(heads),
                                  seed=seed))


def write_rig(folder: Path, assignment: str = "column", sim: RigSimulation | None = None,
              **project_keys) -> Path:
    """Write the rig's AT, navigation and project (``assignment``: ``column``,
    ``files`` or ``pattern``) into ``folder``; the project file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    sim = sim or simulate()
    heads = sim.heads
    f = sim.flight
    pos = nav_positions(f, f.config.crs)
    rph = np.degrees(f.rph_imu_rad)
    at_header = "image_id X Y Z omega phi kappa camera\n"
    rows: dict[str, list[str]] = {}
    nav = []
    for h, head in enumerate(heads):
        ids = sim.image_ids(h).tolist()
        opk = np.degrees(sim.opk_at_rad[h])
        rows[head.id] = [f"{i} {x:.4f} {y:.4f} {z:.4f} {o:.7f} {p:.7f} {k:.7f} {head.id}\n"
                         for i, (x, y, z), (o, p, k) in zip(ids, sim.pc_at_m[h].tolist(),
                                                            opk.tolist())]
        nav += [f"{i} {t:.4f} {e:.4f} {n:.4f} {hh:.4f} {r:.7f} {p:.7f} {k:.7f}\n"
                for i, t, (e, n, hh), (r, p, k) in zip(ids, f.time_s.tolist(), pos.tolist(),
                                                        rph.tolist())]
    at: dict = {"format": "opk", "frame": "grid", "angle_unit": "deg"}
    if assignment == "files":
        at["files"] = []
        for head in heads:
            name = f"at_{head.id}.txt"
            (folder / name).write_text(at_header + "".join(rows[head.id]), encoding="utf-8")
            at["files"].append({"camera": head.id, "path": name})
    else:
        (folder / "at.txt").write_text(
            at_header + "".join(r for head in heads for r in rows[head.id]), encoding="utf-8")
        at["path"] = "at.txt"
        if assignment == "column":
            at["columns"] = {"camera": 7}
        elif assignment == "pattern":
            at["camera_pattern"] = PATTERN
    (folder / "nav.txt").write_text("image_id time E N h roll pitch heading\n" + "".join(nav),
                                    encoding="utf-8")
    by_id = {head.id: head for head in heads}
    order = [i for i in PROJECT_ORDER if i in by_id] + [i for i in by_id
                                                        if i not in PROJECT_ORDER]
    project = {
        "dgcalib_project": 1, "name": "rig", "crs": "EPSG:32632", "at": at,
        "navigation": {"path": "nav.txt", "format": "text", "angle_unit": "deg"},
        "cameras": [{"id": i, "mounting": by_id[i].mounting.tolist(),
                     "lever_arm_m": list(by_id[i].lever_cam_m)} for i in order],
        "lever_arm": {"gnss_antenna_m": list(f.config.lever_gnss_m)},
    }
    project.update(project_keys)
    path = folder / "project.dgcal"
    path.write_text(json.dumps(project, indent=1), encoding="utf-8")
    return path
