"""The calibration report: one self-contained HTML file that prints well on A4.

Built from a calibration file's content (so its numbers are the file's), the
project (inputs) and the georef check. No Qt: the plots are inline SVG from
:mod:`.svg_plots`. Sections (``<section id=...>``): ``project``, ``inputs``,
``frames``, ``boresight``, ``strips``, ``system``, ``outliers``, ``figures``
(``fig5``, ``fig6``, ``fig6t``: along / across track, with ``track-table``),
``georef-check``, ``warnings``, ``software``; a rig's ``cameras`` and ``rig`` after
``boresight`` (:mod:`.report_rig`).
"""

from __future__ import annotations

import datetime as _dt
import os
from html import escape

import numpy as np

from .. import SOFTWARE
from ..core.along_track import along_track_components
from ..core.georef import GON_PER_DEG, GeorefCheck
from ..core.strips import compass
from .atomic import atomic_write_text
from .project_rig import at_files as at_files_of
from .svg_plots import (
    DIRECTION_HEX,
    DIRECTIONS,
    NO_DIRECTION_HEX,
    direction_legend,
    direction_octant,
    strip_series_svg,
)

SECTIONS = ("project", "inputs", "frames", "boresight", "strips", "system", "outliers",
            "figures", "georef-check", "warnings", "software")

CSS = """
@page { size: A4; margin: 14mm 12mm 16mm 12mm; }
body { font-family: "Helvetica Neue", Helvetica, Arial, sans-serif; font-size: 10pt;
       color: #111; max-width: 190mm; margin: 0 auto; line-height: 1.35; }
h1 { font-size: 16pt; margin: 0 0 2mm 0; }
h2 { font-size: 12.5pt; border-bottom: 1px solid #999; margin: 6mm 0 2mm 0;
     break-after: avoid; page-break-after: avoid; }
h3 { font-size: 10.5pt; margin: 3mm 0 1mm 0; break-after: avoid; page-break-after: avoid; }
table { border-collapse: collapse; margin: 1mm 0 2mm 0; font-size: 8.5pt; }
th, td { border: 1px solid #bbb; padding: 1px 4px; }
th { background: #eee; text-align: left; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
thead { display: table-header-group; }
tr, figure, .keep { break-inside: avoid; page-break-inside: avoid; }
figure { margin: 2mm 0; }
figcaption { font-size: 8.5pt; color: #333; }
svg.plot { max-width: 100%; height: auto; }
.nd { color: #8a4b00; }
.bad { color: #c00; font-weight: bold; }
.small { font-size: 8.5pt; color: #444; }
code { font-size: 8.5pt; }
@media print { body { font-size: 9pt; max-width: none; } a { color: inherit; } }
"""


def _n(v, digits: int = 6, sign: bool = False) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "&ndash;"
    return f"{v:+.{digits}f}" if sign else f"{v:.{digits}f}"


def _g(v) -> str:
    """``v`` in ``.3g``, or a dash when unknown (null)."""
    return "&ndash;" if v is None or not np.isfinite(v) else f"{v:.3g}"


def _table(head: list[str], rows: list[list[str]], tid: str = "", numeric_from: int = 1) -> str:
    h = "".join(f"<th>{c}</th>" for c in head)
    body = []
    for r in rows:
        cells = [f'<td class="n">{c}</td>' if i >= numeric_from else f"<td>{c}</td>"
                 for i, c in enumerate(r)]
        body.append("<tr>" + "".join(cells) + "</tr>")
    idattr = f' id="{tid}"' if tid else ""
    return f"<table{idattr}><thead><tr>{h}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _section(sid: str, title: str, body: str) -> str:
    return f'<section id="{sid}"><h2>{escape(title)}</h2>\n{body}\n</section>'


def _param_cell(p: dict | None, j: int | None, unit: str, digits: int = 4) -> str:
    if p is None:
        return "not estimated"
    value = p["value"] if j is None else p["value"][j]
    sigma = p["sigma"] if j is None else p["sigma"][j]
    det = p["determinable"] if j is None else p["determinable"][j]
    reason = p.get("reason", "") if j is None else (p.get("reason") or [""] * 3)[j]
    if not det or value is None:
        return f'<span class="nd">not determinable: {escape(reason or "")}</span>'
    return f"{value:+.{digits}f} &plusmn; {_n(sigma, digits)} {unit}"


def _inputs(calib: dict, project) -> str:
    images = calib.get("images") or []
    n = len(images)
    used = sum(1 for im in images if im.get("used"))
    outl = sum(1 for im in images if im.get("outlier"))
    um = calib.get("unmatched") or {}
    rows = [["images matched", str(n)], ["used in the block estimate", str(used)],
            ["flagged as outliers", str(outl)],
            ["AT only (no navigation)", str(len(um.get("at_only", [])))],
            ["navigation only (no AT)", str(len(um.get("navigation_only", [])))],
            ["strips", str(len(calib.get("strips") or []))],
            ["blocks", str(len(calib.get("blocks") or []) or 1)]]
    out = _table(["", "count"], rows, "counts")
    if project is not None:
        brows = []
        for b in project.blocks:
            at, nav = b.at, b.navigation
            at_files = "; ".join(str(p) if cam is None else f"camera {cam}: {p}"
                                 for cam, p, _ in at_files_of(b))  # (a rig's at.files)
            brows.append([escape(b.id), escape(at_files),
                          f"{escape(at['format'])}, {escape(at['angle_unit'])}",
                          escape(str(b.raw["navigation"]["path"])),
                          f"{escape(nav['format'])}, {escape(nav['crs'])}, "
                          f"{escape(nav['angle_unit'])}", _n(b.terrain_height_m, 1)])
        out += "<h3>Input files</h3>" + _table(
            ["block", "AT file", "AT format, unit", "navigation file",
             "navigation format, CRS, unit", "terrain height m"], brows, "files", 99)
    blocks = calib.get("blocks") or []
    if blocks:
        out += "<h3>Blocks</h3>" + _table(
            ["block", "images", "used", "terrain height m", "mean height above ground m"],
            [[escape(b["id"]), str(b["n_images"]), str(b["n_used"]),
              _n(b.get("terrain_height_m"), 1), _n(b.get("mean_height_above_ground_m"), 1)]
             for b in blocks], "blocks")
    return out


def _frames(calib: dict) -> str:
    lever = calib.get("lever_arm") or {}
    m = calib.get("mounting") or []
    rows = [["AT frame", escape(str(calib.get("frame")))],
            ["CRS", escape(str(calib.get("crs")))],
            ["tangent-plane origin", escape(str(calib.get("ltp_origin")))],
            ["boresight definition", f"<code>{escape(str(calib.get('definition')))}</code>"],
            ["mounting M", "<code>" + escape(str(m)) + "</code>"],
            ["lever arm IMU to camera (body, m)", escape(str(lever.get("camera_m")))],
            ["lever arm IMU to GNSS antenna (body, m)", escape(str(lever.get("gnss_antenna_m")))],
            ["method", escape(str(calib.get("method")))]]
    conv = (
        "<ul class='small'>"
        "<li>Body frame b: x forward, y right wing, z down; "
        "<code>R_b^n = Rz(heading) Ry(pitch) Rx(roll)</code>, NED, true heading.</li>"
        "<li>Camera c: x, y in the image plane, z toward the projection centre; "
        "<code>R_c^m = Rx(omega) Ry(phi) Rz(kappa)</code> maps camera to the AT frame m.</li>"
        "<li>Grid: x grid east, y grid north, z ellipsoid normal; "
        "<code>R_c^ENU = Rz(-gamma) R_c^grid</code> with the meridian convergence gamma at "
        "the image. Tangent plane: <code>R_b^l0 = R_e^l0 R_li^e R_NED-&gt;ENU R_b^n</code> "
        "(earth curvature included).</li>"
        "<li>Per image <code>R(e_i) = (R_b^m)^T R_c^m M^T = Rx(ex) Ry(ey) Rz(ez)</code>; "
        "projection centres <code>PC_nav = P_nav + R_b^e (l_cam - l_gnss)</code>, residual "
        "<code>PC_nav - PC_AT</code> in local ENU (dE, dN, dU).</li>"
        "<li>Angles in degrees (1 deg = 1.111111 gon), lengths in metres.</li></ul>")
    return _table(["", ""], rows, "frame-table", 99) + conv


def _boresight(calib: dict) -> str:
    bs = calib.get("boresight") or {}
    s = bs.get("sigma_deg") or [None] * 3
    rows = [["all", str(bs.get("n_images")), _n(bs.get("ex_deg")), _n(bs.get("ey_deg")),
             _n(bs.get("ez_deg")), _n(s[0]), _n(s[1]), _n(s[2])]]
    for b in calib.get("blocks") or []:
        sb = b.get("sigma_deg") or [None] * 3
        rows.append([f"block {escape(b['id'])}", str(b["n_used"]), _n(b.get("ex_deg")),
                     _n(b.get("ey_deg")), _n(b.get("ez_deg")), _n(sb[0]), _n(sb[1]), _n(sb[2])])
    gon = [bs.get(k) for k in ("ex_deg", "ey_deg", "ez_deg")]
    gon_line = ("<p class='small'>Block values in gon: " + ", ".join(
        _n(v * GON_PER_DEG if v is not None else None) for v in gon) + "</p>")
    return (_table(["estimate", "images", "ex deg", "ey deg", "ez deg", "&sigma; ex",
                    "&sigma; ey", "&sigma; ez"], rows, "boresight-table") + gon_line
            + "<p class='small'>Sigma: standard deviation of the per-image values over the "
              "square root of their count.</p>")


def _strips(calib: dict) -> str:
    rows = []
    for s in calib.get("strips") or []:
        sg = s.get("sigma_deg") or [None] * 3
        pc = s.get("pc_mean_m") or [None] * 3
        sd = s.get("pc_std_m") or [None] * 3
        h = s.get("track_deg") if s.get("track_deg") is not None else s.get("heading_deg")
        rows.append([escape(str(s["id"])), escape(str(s.get("block", ""))), _strip_state(s),
                     compass(h) if h is not None else "&ndash;", str(s["n_images"]),
                     str(s["n_used"]), _n(s.get("ex_deg")), _n(s.get("ey_deg")),
                     _n(s.get("ez_deg")), _n(sg[0]), _n(sg[1]), _n(sg[2]),
                     _n(pc[0], 3, True), _n(pc[1], 3, True), _n(pc[2], 3, True),
                     _n(sd[0], 3), _n(sd[1], 3), _n(sd[2], 3)])
    return _table(["strip", "block", "on", "dir", "n", "used", "ex", "ey", "ez", "&sigma;ex",
                   "&sigma;ey", "&sigma;ez", "s_x m", "s_y m", "s_z m", "std E", "std N",
                   "std U"], rows, "strip-table", 4) + \
        "<p class='small'>Angles in degrees; s_x, s_y, s_z: strip means of PC_nav - PC_AT " \
        "(dE, dN, dU), with their standard deviations.</p>"


def _strip_state(s: dict) -> str:
    """The strip table's "on" cell: yes, no (disabled), gross (left out) or forced."""
    if not s.get("enabled"):
        return "<b>no</b>"
    off = s.get("off_deg")
    title = (f' title="{off:.1f} deg off the other strips"'
             if isinstance(off, (int, float)) and not isinstance(off, bool) else "")
    if s.get("forced"):
        return f'<span class="bad"{title}>forced</span>'
    return f'<span class="bad"{title}>gross</span>' if s.get("gross") else "yes"


def _warnings(calib: dict, extra: list[str] | None) -> str:
    """The diagnostics (finding and what to check, as a table), then the other warnings.

    A diagnostic's text is also among the calibration file's ``warnings``
    (``"message; check: check"``); it is listed once, in the table.
    """
    diags = [d for d in calib.get("diagnostics") or [] if isinstance(d, dict)]
    shown = {f"{d.get('message')}; check: {d.get('check')}" if d.get("check")
             else str(d.get("message")) for d in diags}
    others = [w for w in list(calib.get("warnings") or []) + list(extra or [])
              if w not in shown]
    out = ""
    if diags:
        out += "<h3>Diagnostics</h3>" + _table(
            ["severity", "code", "finding", "what to check"],
            [[escape(str(d.get("severity", "warning"))), f"<code>{escape(str(d.get('code')))}"
              "</code>", escape(str(d.get("message"))), escape(str(d.get("check") or ""))]
             for d in diags], "diagnostics-table", 99)
    if others:
        out += ("<h3>Other warnings</h3>" if diags else "") + \
            "<ul>" + "".join(f"<li>{escape(w)}</li>" for w in others) + "</ul>"
    return out or "<p>None.</p>"


#: The sign convention of the time delay, stated wherever dt is shown.
TIME_DELAY_CONVENTION = ("positive: the exposure happened dt after the logged time; add dt to "
                         "navigation.time_offset_s to remove it")
TIME_DELAY_LABEL = "time delay dt (positive: exposure after the logged time)"


def _ms_cell(p: dict) -> str:
    """A time delay in seconds (the file's unit) shown in ms, or not determinable: reason."""
    if not p.get("determinable") or p.get("value") is None:
        return f'<span class="nd">not determinable: {escape(str(p.get("reason") or ""))}</span>'
    sigma = p.get("sigma")
    return (f"{p['value'] * 1e3:+.2f} &plusmn; {_n(None if sigma is None else sigma * 1e3, 2)}"
            " ms")


def _time_delay_rows(sy: dict) -> list[list[str]]:
    """The dt row(s) of the system table (``system.time_delay_s`` of the calibration file):
    one, or one per block; how the velocities were had; the attitude effect."""
    dt = sy.get("time_delay_s")
    if not isinstance(dt, dict):
        return []
    blocks = [b for b in dt.get("blocks") or [] if isinstance(b, dict)]
    rows = [] if blocks else [[TIME_DELAY_LABEL, _ms_cell(dt)]]
    rows += [[f"time delay dt, block {escape(str(b.get('block')))}", _ms_cell(b)]
             for b in blocks]
    if dt.get("velocity_source"):
        rows.append(["velocities for dt from", escape(str(dt["velocity_source"]))])
    change = dt.get("boresight_change_deg")
    if change is not None:
        rows.append(["boresight change from the attitude at t + dt (deg)",
                     ", ".join(f"{n} {_n(v, 6, True)}" for n, v in zip(("ex", "ey", "ez"),
                                                                       change))])
    elif dt.get("attitude_reinterpolated") is False:
        rows.append(["attitude at t + dt", "not taken again (no trajectory)"])
    return rows


def _system(calib: dict) -> str:
    sy = calib.get("system")
    if not sy:
        return "<p>No system calibration in this file.</p>"
    lever = sy.get("lever_arm_correction_m")
    rows = [["shift model", escape(str(sy.get("shift_model")))],
            ["sigma0", _n(sy.get("sigma0"), 3)], ["images", str(sy.get("n_images"))]]
    for j, n in enumerate("xyz"):
        rows.append([f"lever-arm correction d{n} (given minus true)",
                     _param_cell(lever, j, "m")])
    rows.append(["camera constant correction dc (add to c)", _param_cell(sy.get("dc_mm"), None,
                                                                          "mm")])
    rows += _time_delay_rows(sy)
    out = _table(["", ""], rows, "system-table", 99)
    if sy.get("time_delay_s") is not None:
        out += f"<p class='small'>Time delay dt: {escape(TIME_DELAY_CONVENTION)}.</p>"
    shifts = sy.get("shifts") or []
    if shifts:
        srows = []
        for sh in shifts[:300]:
            v, s = sh["value_m"], sh["sigma_m"]
            d = sh.get("drift_m_per_h")
            srows.append([escape(str(sh["id"]))] + [_n(x, 3, True) for x in v]
                         + [_n(x, 3) for x in s]
                         + ([_n(x, 3, True) for x in d] if d else ["&ndash;"] * 3))
        out += "<h3>GNSS shifts (local ENU, m)</h3>" + _table(
            ["id", "E", "N", "U", "&sigma;E", "&sigma;N", "&sigma;U", "drift E m/h",
             "drift N m/h", "drift U m/h"], srows, "shift-table")
        if len(shifts) > 300:
            out += f"<p class='small'>... {len(shifts) - 300} more in the calibration file.</p>"
    drift = sy.get("boresight_drift") or []
    if drift:
        drows = [[escape(d["block"]), _n(d.get("duration_h"), 2)]
                 + [f"{_n(v, 5, True)} &plusmn; {_n(s, 5)}"
                    for v, s in zip(d["value_deg_per_h"], d["sigma_deg_per_h"])]
                 + [", ".join(n for n, f in zip(("ex", "ey", "ez"), d["significant"]) if f)
                    or "none"] for d in drift]
        level = drift[0].get("level", 0.01)
        out += f"<h3>Boresight drift (deg/h; significant at {100 * level:g} %)</h3>" + _table(
            ["block", "hours", "ex", "ey", "ez", "significant"], drows, "drift-table", 1)
    sc = sy.get("strip_consistency")
    if sc and sc.get("dof"):
        out += ("<h3>Strip consistency</h3><p>chi-square " + _n(sc.get("chi2"), 1)
                + f" on {sc['dof']} degrees of freedom, p = {_g(sc.get('p_value'))}; worst "
                "strips: " + escape(", ".join(sc.get("worst_strips") or []))
                + ("; <span class='bad'>deviating: " + escape(", ".join(
                    sc["deviating_strips"])) + "</span>" if sc.get("deviating_strips") else "")
                + "</p>")
    notes = sy.get("notes") or []
    if notes:
        out += "<ul class='small'>" + "".join(f"<li>{escape(n)}</li>" for n in notes) + "</ul>"
    return out


def _outliers(calib: dict) -> str:
    o = calib.get("outliers") or {}
    flagged = [im for im in calib.get("images") or [] if im.get("outlier")]
    out = (f"<p>Rule: {escape(str(o.get('rule', '')))}; k = {o.get('k')}, per-value threshold "
           f"{o.get('threshold')}; robust scales {escape(str(o.get('scale_deg')))} deg, "
           f"{escape(str(o.get('scale_m')))} m. Flagged: {len(flagged)}.</p>")
    if flagged:
        rows = [[escape(im["id"]), escape(str(im.get("strip"))),
                 "yes" if im.get("used") else "no"]
                + [_n(a) for a in im["angles_deg"]] + [_n(p, 3, True) for p in
                                                       im["pc_residual_m"]]
                for im in flagged]
        out += _table(["image", "strip", "used", "ex deg", "ey deg", "ez deg", "dE m", "dN m",
                       "dU m"], rows, "outlier-table", 3)
    return out


def _figures(calib: dict) -> str:
    images = calib.get("images") or []
    if not images:
        return "<p>No images.</p>"
    strips = calib.get("strips") or []
    order = [str(s["id"]) for s in strips]
    strip = np.array([str(im.get("strip", "")) for im in images])
    used = np.array([bool(im.get("used")) for im in images])
    outl = np.array([bool(im.get("outlier")) for im in images])

    def arr(key):
        return np.array([[np.nan if v is None else v for v in im[key]] for im in images], float)

    ang, pc = arr("angles_deg"), arr("pc_residual_m")
    bs = calib.get("boresight") or {}
    block = np.array([np.nan if bs.get(k) is None else bs[k]
                      for k in ("ex_deg", "ey_deg", "ez_deg")])
    means_a = {str(s["id"]): np.array([np.nan if s.get(k) is None else s[k]
                                       for k in ("ex_deg", "ey_deg", "ez_deg")])
               for s in strips}
    means_p = {str(s["id"]): np.array([np.nan if v is None else v
                                       for v in (s.get("pc_mean_m") or [None] * 3)])
               for s in strips}
    pc_block = pc[used].mean(axis=0) if used.any() else None
    fig5 = strip_series_svg(ang, strip, used, outl, order, means_a, block, ("ex", "ey", "ez"),
                            "deg", "Fig. 5: per-image misalignment angles")
    fig6 = strip_series_svg(pc, strip, used, outl, order, means_p, pc_block,
                            ("dE", "dN", "dU"), "m", "Fig. 6: projection-centre residuals "
                            "PC_nav - PC_AT")
    track = _track_figure(calib, images, strip, used, outl, order, pc)
    return (f'<figure id="fig5">{fig5}<figcaption>Fig. 5 (as in the paper): ex, ey, ez of each '
            "image from <code>(R_b^m)^T R_c^m M^T</code>, by strip (colours); black segments: "
            "strip means; dashed: block estimate; red crosses: outliers; grey rings: not used."
            "</figcaption></figure>"
            f'<figure id="fig6">{fig6}<figcaption>Fig. 6 (as in the paper): dE, dN, dU of '
            "PC_nav - PC_AT in local ENU at each image; black segments: strip means (s_x, s_y, "
            "s_z); dashed: mean of the used images; red: outliers.</figcaption></figure>"
            + track)


def _track_figure(calib: dict, images: list, strip: np.ndarray, used: np.ndarray,
                  outl: np.ndarray, order: list[str], pc: np.ndarray) -> str:
    """Fig. 6 along and across each strip's flight direction, coloured by direction, and
    the per-strip table of the mean along-track and across-track residuals."""
    strips = calib.get("strips") or []
    course = np.array([np.nan if s.get("track_deg") is None else s["track_deg"]
                       for s in strips], float)
    if not np.isfinite(course).any():
        return ("<p id='no-track'>Residuals along and across the track: not drawn, the "
                "calibration file gives no strip's direction of flight "
                "(<code>strips[].track_deg</code>).</p>")
    index = {str(s["id"]): i for i, s in enumerate(strips)}
    si = np.array([index.get(str(x), -1) for x in strip], np.intp)
    track = along_track_components(pc, si, np.radians(course))
    octant = direction_octant(course)
    hexes = [DIRECTION_HEX[k] if k >= 0 else NO_DIRECTION_HEX for k in octant]
    colours = {str(s["id"]): h for s, h in zip(strips, hexes)}
    legend = [(DIRECTION_HEX[k] if k >= 0 else NO_DIRECTION_HEX, text)
              for k, text in direction_legend(octant)]
    good = used & ~outl & np.all(np.isfinite(track), axis=1)
    cnt = np.bincount(si[good], minlength=len(strips)).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.stack([np.bincount(si[good], track[good, k], len(strips)) for k in range(3)],
                        axis=1) / cnt[:, None]
    means = {str(s["id"]): mean[i] for i, s in enumerate(strips)}
    svg = strip_series_svg(track, strip, used, outl, order, means, None,
                           ("along", "across", "dU"), "m",
                           "Fig. 6b: residuals along and across the flight direction",
                           strip_colours=colours, legend=legend)
    speed = np.array([np.nan if s.get("speed_m_s") is None else s["speed_m_s"]
                      for s in strips], float)
    with np.errstate(invalid="ignore", divide="ignore"):
        dt_ms = np.where(speed > 0, -mean[:, 0] / speed * 1e3, np.nan)

    def cell(v: float, digits: int, sign: bool = True) -> str:
        return _n(float(v) if np.isfinite(v) else None, digits, sign)

    rows = [[escape(str(s["id"])), DIRECTIONS[k] if k >= 0 else "&ndash;", cell(c, 1, False),
             cell(v, 2, False), str(int(n)), cell(m[0], 3), cell(m[1], 3), cell(t, 1)]
            for s, k, c, v, n, m, t in zip(strips, octant, course, speed, cnt, mean, dt_ms)]
    table = _table(["strip", "flown", "course deg", "speed m/s", "images", "along-track m",
                    "across-track m", "-along / speed ms"], rows, "track-table", 2)
    return (f'<figure id="fig6t">{svg}<figcaption>Fig. 6b: the residuals PC_nav - PC_AT '
            "rotated into each strip's direction of flight (along: positive forward; across: "
            "positive to the right; dU unchanged), strips coloured by their direction; black "
            "segments: strip means of the used images. A time delay dt moves every strip of one "
            "speed by the same -speed &times; dt along the track (positive dt: the exposure "
            "happened dt after the logged time; in dE, dN opposite strips shift opposite "
            "ways); a constant GNSS shift alternates in sign along the track between "
            "opposite strips.</figcaption></figure>"
            "<h3>Mean residuals along and across the track, per strip</h3>" + table
            + "<p class='small'>-along / speed: the time delay dt that would explain the "
              "strip's along-track mean alone (positive: the exposure after the logged time); "
              "the same in every strip points to a timing error, opposite signs in opposite "
              "directions to a GNSS shift or a lever arm.</p>")


def _check(checks: list[GeorefCheck]) -> str:
    if not checks:
        return "<p>Not computed (no project data given).</p>"
    rows = []
    for c in checks:
        deg = np.degrees(c.rms_axes_rad)
        angle = np.degrees([c.rms_angle_rad, c.max_angle_rad])
        rows.append(["with the calibration's shifts" if c.shifts_applied else "without shifts",
                     str(c.n)] + [_n(v) for v in deg] + [_n(v * GON_PER_DEG) for v in deg]
                    + [_n(v, 4) for v in c.rms_xyz_m] + [_n(v, 4, True) for v in c.mean_xyz_m]
                    + [_n(v) for v in angle])
    return (_table(["georef", "images", "RMS about x deg", "RMS about y deg", "RMS about z deg",
                    "RMS about x gon", "RMS about y gon", "RMS about z gon", "RMS X m",
                    "RMS Y m", "RMS Z m", "mean X m", "mean Y m", "mean Z m",
                    "RMS angle deg", "max angle deg"], rows, "check-table")
            + f"<p class='small'>Direct georeferencing of the calibration images themselves "
              f"with this calibration, minus their AT exterior orientation, in the AT frame "
              f"({escape(checks[0].frame)}): the figure the OEEPE test compared systems by. "
              "Angles from the composed rotation R<sub>AT</sub><sup>T</sup> "
              "R<sub>georef</sub> of each image (never Euler angle differences, which "
              "blow up near &phi; = &plusmn;90&deg;): its rotation angle, and its small "
              "rotations about the AT camera's x, y, z axes.</p>")


def _rig_sections(calib: dict) -> list[str]:
    from .report_rig import rig_sections

    return rig_sections(calib)


def report_html(calibration: dict, project=None, checks: list[GeorefCheck] | None = None,
                warnings: list[str] | None = None, now: str | None = None) -> str:
    """The report as one HTML string (see the module docstring for the sections)."""
    c = calibration
    now = now or _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    title = f"Calibration report: {c.get('project', '')}"
    proj = [["project", escape(str(c.get("project", "")))],
            ["calibration computed", escape(str(c.get("created", "")))],
            ["report written", escape(now)]]
    if project is not None and project.path is not None:
        proj.insert(1, ["project file", escape(str(project.path))])
    warn = _warnings(c, warnings)
    soft = (f"<p>Report: {escape(SOFTWARE)}, {escape(now)}. Calibration: "
            f"{escape(str(c.get('software', '')))}, {escape(str(c.get('created', '')))}, "
            f"format version {escape(str(c.get('dgcalib_calibration')))}.</p>")
    parts = [
        _section("project", "Project", _table(["", ""], proj, "project-table", 99)),
        _section("inputs", "Inputs and counts", _inputs(c, project)),
        _section("frames", "Frames and conventions", _frames(c)),
        _section("boresight", "Boresight misalignment", _boresight(c)),
        *_rig_sections(c),  # a rig: one per head, the rig table (io/report_rig.py)
        _section("strips", "Boresight and projection centres per strip", _strips(c)),
        _section("system", "System calibration", _system(c)),
        _section("outliers", "Outliers", _outliers(c)),
        _section("figures", "Figures", _figures(c)),
        _section("georef-check", "Direct georeferencing check", _check(list(checks or []))),
        _section("warnings", "Warnings", warn),
        _section("software", "Software", soft),
    ]
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"<h1>{escape(title)}</h1>\n" + "\n".join(parts) + "\n</body>\n</html>\n")


def write_report(path: str | os.PathLike, calibration: dict, project=None,
                 checks: list[GeorefCheck] | None = None,
                 warnings: list[str] | None = None) -> None:
    """Write :func:`report_html` atomically."""
    atomic_write_text(path, report_html(calibration, project, checks, warnings))
