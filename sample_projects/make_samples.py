"""(Re)generate every sample project deterministically.

Usage: ``python sample_projects/make_samples.py [OUTPUT_DIR]`` (default: the folder
of this script). Each sample gets ``project.dgcal``, ``at_eo.txt``,
``gnss_imu.txt`` and a ``README.md`` with the truth; ``OUTPUT_DIR/README.md``
lists them. Rerunning writes identical bytes.
"""

from __future__ import annotations

import json
import math
import re
import sys
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from dgcalib_gui.core.frames import GridFrame  # noqa: E402
from dgcalib_gui.simulation.block import (  # noqa: E402
    SimConfig,
    Simulation,
    simulate,
    write_at_file,
    write_nav_file,
)


@dataclass(frozen=True)
class Sample:
    """One sample project: the simulation and how its files are written."""

    name: str
    title: str
    config: SimConfig
    nav_crs: str = "EPSG:32632"
    nav_angle_unit: str = "deg"
    at_angle_unit: str = "deg"
    note: str = ""


# Company 1 and company 2: two installations (lever arms, noise levels differ).
# Angle gross errors are at least ~7 sigma of the AT - IMU residual of each company.
C1 = dict(lever_cam_m=(0.05, -0.02, 0.25), lever_gnss_m=(-0.30, 0.10, -1.55),
          sigma_at_deg=(0.0025, 0.0025, 0.0025), sigma_imu_deg=(0.005, 0.005, 0.007),
          sigma_at_pos_m=(0.03, 0.03, 0.04), sigma_nav_m=(0.05, 0.05, 0.08),
          gross_angle_deg=(0.05, 0.10))
C2 = dict(lever_cam_m=(0.02, 0.03, 0.21), lever_gnss_m=(0.15, -0.05, -1.80),
          sigma_at_deg=(0.003, 0.003, 0.003), sigma_imu_deg=(0.006, 0.006, 0.008),
          sigma_at_pos_m=(0.04, 0.04, 0.05), sigma_nav_m=(0.07, 0.07, 0.10),
          gross_angle_deg=(0.06, 0.10))
B5 = dict(scale=5000.0)
B10 = dict(scale=10000.0)

C1_5000 = SimConfig(**B5, **C1, n_strips=7, images_per_strip=14, n_cross_strips=2,
                    boresight_deg=(0.092727, -0.008713, 0.059715), n_gross=3, seed=15001)
C2_5000 = SimConfig(**B5, **C2, n_strips=8, images_per_strip=13, n_cross_strips=2,
                    boresight_deg=(0.118764, 0.053499, -0.183298), n_gross=4, seed=25001)

SAMPLES = (
    Sample("oeepe_c1_5000", "Fredrikstad 1:5000, company 1 (simulated)", C1_5000),
    Sample("oeepe_c1_10000", "Fredrikstad 1:10000, company 1 (simulated)",
           SimConfig(**B10, **C1, n_strips=5, images_per_strip=9, n_cross_strips=2,
                     boresight_deg=(0.090267, -0.008550, 0.059147), n_gross=2, seed=110002)),
    Sample("oeepe_c2_5000", "Fredrikstad 1:5000, company 2 (simulated)", C2_5000),
    Sample("oeepe_c2_10000", "Fredrikstad 1:10000, company 2 (simulated)",
           SimConfig(**B10, **C2, n_strips=4, images_per_strip=10, n_cross_strips=1,
                     boresight_deg=(0.121590, 0.057073, -0.177990), n_gross=2, seed=210001)),
    Sample("oeepe_c1_5000_ltp",
           "Fredrikstad 1:5000, company 1, AT in the tangent plane (simulated)",
           replace(C1_5000, at_frame="ltp", ltp_origin=(59.25, 10.95, 0.0)),
           note="Same flight, truth, noise and navigation file as `oeepe_c1_5000`; only the "
                "AT is expressed in the tangent plane at 59.25 N 10.95 E, h 0 (earth "
                "curvature included)."),
    Sample("oeepe_c2_5000_geographic_gon",
           "Fredrikstad 1:5000, company 2, geographic navigation in gon (simulated)",
           C2_5000, nav_crs="EPSG:4979", nav_angle_unit="gon",
           note="Same flight, truth, noise and AT file as `oeepe_c2_5000`; the navigation "
                "file gives latitude, longitude (degrees, 9 decimals) and ellipsoidal "
                "height (EPSG:4979), roll, pitch, heading in gon."),
)


def project_dict(s: Sample) -> dict:
    """The ``project.dgcal`` content of a sample."""
    c = s.config
    at = {"path": "at_eo.txt", "format": "opk", "frame": c.at_frame,
          "angle_unit": s.at_angle_unit}
    if c.at_frame == "ltp":
        at["ltp_origin"] = [float(v) for v in c.ltp_origin]
    return {
        "dgcalib_project": 1,
        "name": s.title,
        "crs": c.crs,
        "at": at,
        "navigation": {"path": "gnss_imu.txt", "format": "text", "crs": s.nav_crs,
                       "angle_unit": s.nav_angle_unit},
        "mounting": [[int(v) if float(v).is_integer() else v for v in row] for row in c.mounting],
        "lever_arm": {"gnss_antenna_m": list(c.lever_gnss_m), "camera_m": list(c.lever_cam_m)},
        "strips": {"mode": "auto", "max_gap_s": 30, "max_turn_deg": 30, "disabled": []},
        "images": {"exclude": [], "include": []},
        "outliers": {"k": 3.0},
        "method": "iterated",
    }


def dumps_project(d: dict) -> str:
    """JSON with two-space indent and short number lists kept on one line."""
    text = json.dumps(d, indent=2)
    text = re.sub(r"\[\s+([^\[\]{}\"]*?)\s+\]",
                  lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]",
                  text)
    text = re.sub(r"\[\s+(\[[^{}]*?\])\s+\]",
                  lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text)
    return text + "\n"


def _v(x, fmt: str = "{:+.4f}") -> str:
    return ", ".join(fmt.format(float(v)) for v in x)


def readme(s: Sample, sim: Simulation) -> str:
    """The truth of a sample, as Markdown."""
    c = s.config
    lat0, lon0 = math.radians(c.centre_lat_deg), math.radians(c.centre_lon_deg)
    gamma0 = math.degrees(float(GridFrame(c.crs).convergence(lat0, lon0)))
    frame = ("grid (" + c.crs + ": easting, northing, ellipsoidal height)"
             if c.at_frame == "grid" else
             f"tangent plane l0 at {c.ltp_origin[0]} N {c.ltp_origin[1]} E, h {c.ltp_origin[2]} m")
    lines = [
        f"# {s.name}: {s.title}", "",
        "Generated by `sample_projects/make_samples.py` with `dgcalib_gui.simulation.block` "
        "(do not edit by hand). Everything below is the truth the simulation used.", "",
    ]
    if s.note:
        lines += [s.note, ""]
    lines += [
        "## Calibration (truth)", "",
        f"- boresight ex, ey, ez: {_v(c.boresight_deg, '{:.6f}')} deg "
        "(`R_c^b = Rx(ex) Ry(ey) Rz(ez) M`)",
        f"- mounting M: {[[int(v) for v in row] for row in c.mounting]}",
        f"- lever arm camera (IMU centre to projection centre, body frame): "
        f"{_v(c.lever_cam_m, '{:.3f}')} m",
        f"- lever arm GNSS antenna (IMU centre to antenna, body frame): "
        f"{_v(c.lever_gnss_m, '{:.3f}')} m",
        "",
        "## Block", "",
        f"- image scale 1:{c.scale:.0f}, c = {c.focal_m * 1000:.0f} mm, format "
        f"{c.format_m * 100:.0f} x {c.format_m * 100:.0f} cm, flying height "
        f"{c.flying_height_m:.0f} m above terrain at {c.terrain_h_m:.0f} m (ellipsoidal)",
        f"- centre {c.centre_lat_deg} N {c.centre_lon_deg} E, meridian convergence there "
        f"{gamma0:.4f} deg in {c.crs}",
        f"- photo base {c.base_m:.0f} m (overlap {c.overlap:.0%}), strip spacing "
        f"{c.strip_spacing_m:.0f} m (side overlap {c.side_overlap:.0%}), speed "
        f"{c.speed_m_s:.0f} m/s, exposure interval {c.interval_s:.3f} s, turns {c.turn_s:.0f} s",
        f"- {sim.n_images} images, {len(sim.strip_number)} strips "
        f"({c.n_strips} parallel in alternating directions, {c.n_cross_strips} cross)",
        f"- times: GPS seconds of week from {c.t0_s:.1f}",
        f"- AT frame: {frame}; angles omega, phi, kappa in {s.at_angle_unit}",
        f"- navigation: GNSS antenna position in {s.nav_crs}, roll, pitch, heading in "
        f"{s.nav_angle_unit}",
        "",
        "## Strips and GNSS shifts (truth)", "",
        "The shift is added to the navigation antenna position, in the local ENU frame "
        "of each image, so the strip mean of `PC_nav - PC_AT` (ENU) is this shift.", "",
        "| strip | kind | grid course (deg) | images | crab (deg) | shift E, N, U (m) |",
        "|---|---|---|---|---|---|",
    ]
    for k in range(len(sim.strip_number)):
        a, b = sim.strip_ids(k)
        kind = "cross" if sim.strip_is_cross[k] else "parallel"
        lines.append(f"| {sim.strip_number[k]:02d} | {kind} | {sim.strip_course_grid_deg[k]:.0f} "
                     f"| {a} .. {b} ({sim.strip_count[k]}) | {sim.strip_crab_deg[k]:+.2f} "
                     f"| {_v(sim.strip_shift_enu_m[k])} |")
    lines += [
        "", "## Noise (1 sigma, truth)", "",
        f"- AT attitude: {_v(c.sigma_at_deg, '{:.4f}')} deg (rotation vector in the camera "
        "frame, `R_c^m exp([n]x)`)",
        f"- IMU attitude: {_v(c.sigma_imu_deg, '{:.4f}')} deg (body frame, `R_b^n exp([n]x)`)",
        f"- AT projection centre: {_v(c.sigma_at_pos_m, '{:.3f}')} m (E, N, U)",
        f"- navigation position: {_v(c.sigma_nav_m, '{:.3f}')} m (E, N, U)",
        f"- roll and pitch within +-{c.max_tilt_deg:g} deg, crab up to {c.max_crab_deg:g} deg",
        "", "## Gross errors (truth)", "",
        "| image | kind | error |", "|---|---|---|",
    ]
    for g in sim.gross_errors:
        frame_txt = {"at_angle": "deg, camera frame", "imu_angle": "deg, body frame",
                     "nav_position": "m, E N U"}[g.kind]
        fmt = "{:+.4f}" if g.unit == "deg" else "{:+.3f}"
        lines.append(f"| {g.image_id} | {g.kind} | [{_v(g.vector, fmt)}] {frame_txt} "
                     f"(norm {g.magnitude:.4f} {g.unit}) |")
    lines += ["", f"Seed: {c.seed}.", ""]
    return "\n".join(lines)


def write_sample(s: Sample, out_dir: Path) -> Simulation:
    d = out_dir / s.name
    d.mkdir(parents=True, exist_ok=True)
    sim = simulate(s.config)
    write_at_file(sim, d / "at_eo.txt", s.at_angle_unit)
    write_nav_file(sim, d / "gnss_imu.txt", s.nav_crs, s.nav_angle_unit)
    (d / "project.dgcal").write_text(dumps_project(project_dict(s)), encoding="utf-8",
                                     newline="\n")
    (d / "README.md").write_text(readme(s, sim), encoding="utf-8", newline="\n")
    return sim


def index_readme(rows: list[tuple[Sample, Simulation]]) -> str:
    lines = [
        "# Sample projects", "",
        "Simulated GPS/IMU calibration blocks over the Fredrikstad test field, with the "
        "boresight values of the paper's Table 1 as truth. Regenerate with "
        "`python sample_projects/make_samples.py` (deterministic; identical bytes). "
        "Each folder's README.md gives the truth (boresight, lever arms, GNSS shifts "
        "per strip, noise, gross errors, seed).", "",
        "| project | scale | AT frame | navigation | images | strips | ex, ey, ez (deg) |",
        "|---|---|---|---|---|---|---|",
    ]
    for s, sim in rows:
        c = s.config
        lines.append(f"| [{s.name}]({s.name}/README.md) | 1:{c.scale:.0f} | {c.at_frame} "
                     f"| {s.nav_crs}, {s.nav_angle_unit} | {sim.n_images} "
                     f"| {len(sim.strip_number)} | {_v(c.boresight_deg, '{:.6f}')} |")
    lines += [
        "", "Generated by their own scripts, each with its README:", "",
        "- [oeepe_c1_two_heights](oeepe_c1_two_heights/README.md) "
        "(`make_system_sample.py`): two blocks of one installation, a common GNSS shift, "
        "a lever-arm and a camera-constant error.",
        "- [oeepe_sbet](oeepe_sbet/README.md) (`make_sbet_sample.py`): an SBET trajectory "
        "with exposure events; `late_events.dgcal` is the same flight with its events 30 ms "
        "late (the time-delay diagnostic).",
        "- [oeepe_rig_5heads](oeepe_rig_5heads/README.md) (`make_rig_sample.py`): a nadir "
        "and four 45 deg oblique heads on one IMU, a boresight and lever arm each.",
    ]
    return "\n".join(lines + [""])


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out_dir = Path(argv[0]) if argv else Path(__file__).resolve().parent
    rows = [(s, write_sample(s, out_dir)) for s in SAMPLES]
    (out_dir / "README.md").write_text(index_readme(rows), encoding="utf-8", newline="\n")
    for s, sim in rows:
        print(f"{s.name}: {sim.n_images} images")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
