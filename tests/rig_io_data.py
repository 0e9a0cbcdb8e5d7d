"""A small simulated three-head rig for the rig io tests (tests/test_rig_io*.py).

Each head is a block simulated with its own mounting, boresight and lever arm
(dgcalib_gui.simulation.block, the same seed: one flight, the same strips, shifts and
navigation noise); its image ids are ``HEAD_ID`` (``"2_01003"``). The heads are
listed in the project in the order ``1, 3, 2`` (not the AT's ``1, 2, 3``), so that
an output in file order or sorted order is caught.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dgcalib_gui.core.rotations import rot_y
from dgcalib_gui.simulation.block import SimConfig, Simulation, simulate

NADIR = np.diag([1.0, -1.0, -1.0])
#: the forward oblique: the nadir camera turned 45 deg about the body's y (right wing)
FORWARD = rot_y(np.radians(45.0)) @ NADIR
BACKWARD = rot_y(np.radians(-45.0)) @ NADIR


@dataclass(frozen=True)
class Head:
    id: str
    mounting: np.ndarray
    boresight_deg: tuple[float, float, float]
    lever_m: tuple[float, float, float]


HEADS = (
    Head("1", NADIR, (0.09, -0.01, 0.06), (0.05, -0.02, 0.25)),
    Head("2", FORWARD, (-0.05, 0.12, 0.03), (0.25, 0.0, 0.20)),
    Head("3", BACKWARD, (0.02, 0.04, -0.15), (-0.15, 0.0, 0.20)),
)
PROJECT_ORDER = ("1", "3", "2")
PATTERN = r"(?P<camera>\d)_\d+"


def simulate_head(head: Head, **overrides) -> Simulation:
    kw = dict(n_strips=3, images_per_strip=10, n_cross_strips=1, n_gross=0, seed=4,
              boresight_deg=head.boresight_deg, mounting=tuple(map(tuple, head.mounting)),
              lever_cam_m=head.lever_m)
    kw.update(overrides)
    return simulate(SimConfig(**kw))


def _at_rows(head: Head, sim: Simulation) -> list[str]:
    opk = np.degrees(sim.opk_at_rad)
    xyz = sim.pc_at_m
    return [f"{head.id}_{i} {x:.4f} {y:.4f} {z:.4f} {o:.7f} {p:.7f} {k:.7f} {head.id}\n"
            for i, (x, y, z), (o, p, k) in zip(sim.image_id.tolist(), xyz.tolist(),
                                                opk.tolist())]


def _nav_rows(head: Head, sim: Simulation) -> list[str]:
    from dgcalib_gui.simulation.block import nav_positions

    pos = nav_positions(sim, sim.config.crs)
    rph = np.degrees(sim.rph_imu_rad)
    return [f"{head.id}_{i} {t:.4f} {e:.4f} {n:.4f} {h:.4f} {r:.7f} {p:.7f} {k:.7f}\n"
            for i, t, (e, n, h), (r, p, k) in zip(sim.image_id.tolist(), sim.time_s.tolist(),
                                                   pos.tolist(), rph.tolist())]


def write_rig(folder: Path, assignment: str = "column", heads=HEADS, sims=None,
              **project_keys) -> Path:
    """Write the rig's AT, navigation and project (``assignment``: ``column``,
    ``files`` or ``pattern``) into ``folder``; the project file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    sims = sims or {h.id: simulate_head(h) for h in heads}
    at_header = "image_id X Y Z omega phi kappa camera\n"
    rows = {h.id: _at_rows(h, sims[h.id]) for h in heads}
    at: dict = {"format": "opk", "frame": "grid", "angle_unit": "deg"}
    if assignment == "files":
        at["files"] = []
        for h in heads:
            name = f"at_{h.id}.txt"
            (folder / name).write_text(at_header + "".join(rows[h.id]), encoding="utf-8")
            at["files"].append({"camera": h.id, "path": name})
    else:
        (folder / "at.txt").write_text(at_header + "".join(r for h in heads for r in rows[h.id]),
                                       encoding="utf-8")
        at["path"] = "at.txt"
        if assignment == "column":
            at["columns"] = {"camera": 7}
        elif assignment == "pattern":
            at["camera_pattern"] = PATTERN
    nav = "".join(r for h in heads for r in _nav_rows(h, sims[h.id]))
    (folder / "nav.txt").write_text("image_id time E N h roll pitch heading\n" + nav,
                                    encoding="utf-8")
    by_id = {h.id: h for h in heads}
    order = [i for i in PROJECT_ORDER if i in by_id] + [h.id for h in heads
                                                        if h.id not in PROJECT_ORDER]
    project = {
        "dgcalib_project": 1, "name": "rig", "crs": "EPSG:32632", "at": at,
        "navigation": {"path": "nav.txt", "format": "text", "angle_unit": "deg"},
        "cameras": [{"id": i, "mounting": by_id[i].mounting.tolist(),
                     "lever_arm_m": list(by_id[i].lever_m)} for i in order],
        "lever_arm": {"gnss_antenna_m": list(sims[heads[0].id].config.lever_gnss_m)},
    }
    project.update(project_keys)
    path = folder / "project.dgcal"
    path.write_text(json.dumps(project, indent=1), encoding="utf-8")
    return path
