"""The system calibration as rich text for the results panel (lever arm, dc, time delay,
shifts, drift).

Every parameter the flight cannot separate is shown as "not determinable:
<reason>" (the engine's reason), never as a number.
"""

from __future__ import annotations

import html
import math

import numpy as np

from ..core.calibration import CalibrationResult
from ..core.system import ALPHA, Parameter

MAX_SHIFT_ROWS = 40
_NOT = "#B35900"
_LEVER = ("dl x (forward)", "dl y (right)", "dl z (down)")


def _num(v: float | None, digits: int, signed: bool = True) -> str:
    if v is None or not math.isfinite(v):
        return "–"
    return f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}"


def _param_cells(p, digits: int) -> str:
    if not p.determinable or p.value is None:
        return (f"<td colspan='2' style='color:{_NOT}'>not determinable: "
                f"{html.escape(p.reason or 'not separable')}</td>")
    return (f"<td align='right'>{_num(p.value, digits)}</td>"
            f"<td>± {_num(p.sigma, digits, False)}</td>")


#: The sign convention of dt, everywhere it is shown (the System tab's tooltip and note).
TIME_DELAY_CONVENTION = ("positive: the exposure happened dt after the logged time; add dt to "
                         "navigation.time_offset_s to remove it")
#: The anchor of the dt row: the results panel shows its tooltip on hover.
TIME_DELAY_ANCHOR = "dgcalib:time-delay"


def tooltip_for(url: str) -> str:
    """The tooltip of an anchor of :func:`system_html` (empty for any other)."""
    return f"time delay dt, {TIME_DELAY_CONVENTION}" if url == TIME_DELAY_ANCHOR else ""


def _delay_params(system) -> list[tuple[str, Parameter]]:
    """``(label, Parameter in seconds)`` of each estimated time delay (one, or per block)."""
    td = system.time_delay
    if td is None:
        return []
    return [("dt (time delay)" if d.block is None else f"dt, block {d.block}",
             Parameter(d.value_s, d.sigma_s, d.determinable, d.reason))
            for d in td.delays]


def _delay_rows(system) -> list[str]:
    """The dt row(s) in ms: value ± sigma, or not determinable: reason; the attitude effect."""
    rows = []
    for label, p in _delay_params(system):
        name = (f"<a href='{TIME_DELAY_ANCHOR}' style='color:inherit; text-decoration:none'>"
                f"{html.escape(label)}</a>")
        if not p.determinable or p.value is None:
            cells = _param_cells(p, 2)
        else:
            sigma = None if p.sigma is None else p.sigma * 1e3
            cells = (f"<td align='right'>{_num(p.value * 1e3, 2)}</td>"
                     f"<td>± {_num(sigma, 2, False)}</td>")
        rows.append(f"<tr><td>{name}</td>{cells}<td>ms</td></tr>")
    return rows


def _attitude_effect(system) -> str:
    """The change in the boresight from taking the attitude at t + dt (empty: not done)."""
    change = system.time_delay.boresight_change_rad
    if change is None:
        return ""
    c = np.degrees(np.asarray(change, float))
    return ("<p>Attitude at t + dt: the boresight changes by "
            + ", ".join(f"{n} {_num(float(v), 6)}°" for n, v in zip(("ex", "ey", "ez"), c))
            + f" (largest {float(np.max(np.abs(c))):.6f}°)</p>")


def _delay_note(system) -> str:
    """How dt was estimated: the convention, the velocities, what was left out."""
    td = system.time_delay
    parts = [f"dt {TIME_DELAY_CONVENTION}"]
    if td.velocity_source:
        parts.append(f"velocities from the {td.velocity_source}")
    if td.n_one_sided:
        parts.append(f"{td.n_one_sided} one-sided (a gap over strips.max_gap_s)")
    if td.n_left_out:
        parts.append(f"{td.n_left_out} images without a velocity left out")
    if not td.attitude_reinterpolated:
        parts.append("the navigation attitude was not taken again at t + dt")
    return "<p style='color:#555'>" + html.escape("; ".join(parts)) + ".</p>"


def _drift_table(drifts) -> str:
    """Per block, a row per angle: value, ± sigma and unit in cells of their own, none
    wrapped (a drift read as "+0.0051 ± -0.0051 ± 0.0035" when the cells wrapped)."""
    rows = []
    for d in drifts:
        rows.append(f"<tr><td colspan='5' style='white-space:nowrap'>block "
                    f"{html.escape(str(d.block))}, over {d.duration_h:.2f} h</td></tr>")
        for name, v, s, sig in zip(("ex", "ey", "ez"), d.value_deg_per_h,
                                   d.sigma_deg_per_h, d.significant):
            b0, b1 = ("<b>", "</b>") if sig else ("", "")
            rows.append(f"<tr><td>&nbsp;&nbsp;{name}</td>"
                        f"<td align='right' style='white-space:nowrap'>{b0}"
                        f"{_num(float(v), 4)}{b1}</td>"
                        f"<td style='white-space:nowrap'>± {_num(float(s), 4, False)}</td>"
                        f"<td style='white-space:nowrap'>°/h</td><td>{'*' if sig else ''}</td>"
                        "</tr>")
    return "<table cellspacing='0' cellpadding='2'>" + "".join(rows) + "</table>"


def not_determinable_texts(result: CalibrationResult) -> list[str]:
    """The "not determinable: <reason>" lines of a result's system calibration."""
    system = result.system
    if system is None:
        return []
    params = list(zip(_LEVER, system.lever_arm))
    if system.dc_mm is not None:
        params.append(("dc", system.dc_mm))
    params += _delay_params(system)
    return [f"{name}: not determinable: {p.reason}" for name, p in params if not p.determinable]


def system_html(result: CalibrationResult) -> str:
    """The system tab: what was estimated, with sigmas, and what could not be."""
    system = result.system
    if system is None:
        return "<p>No system calibration in this result (no image used, or none asked for).</p>"
    out = [f"<p><b>Shift model</b> {html.escape(system.shift_model)}, "
           f"σ0 = {system.sigma0:.3f}, {system.n_images} images</p>"]
    rows = []
    for name, p in zip(_LEVER, system.lever_arm):
        rows.append(f"<tr><td>{name}</td>{_param_cells(p, 4)}<td>m</td></tr>")
    if system.dc_mm is not None:
        rows.append(f"<tr><td>dc (camera constant)</td>{_param_cells(system.dc_mm, 4)}"
                    "<td>mm</td></tr>")
    delay = _delay_rows(system)
    if rows or delay:
        title = ("Lever arm correction and camera constant" if rows else "") + \
            (", time delay" if rows and delay else "Time delay" if delay else "")
        out.append(f"<p><b>{title}</b></p>"
                   "<table cellspacing='0' cellpadding='2'>" + "".join(rows + delay)
                   + "</table>")
        if delay:
            out.append(_attitude_effect(system) + _delay_note(system))
    if not rows:
        out.append("<p>Lever arm and dc: not estimated (system.lever_arm, system.dc).</p>")
    if system.shifts:
        drift = system.shifts[0].drift_m_per_h is not None
        head = "<tr><th align='left'>shift</th><th>E [m]</th><th>N [m]</th><th>U [m]</th>" \
               "<th>σ E, N, U [m]</th>" + ("<th>drift E, N, U [m/h]</th>" if drift else "") + \
               "</tr>"
        body = []
        for sh in system.shifts[:MAX_SHIFT_ROWS]:
            v, sg = sh.value_m, sh.sigma_m
            cells = "".join(f"<td align='right'>{_num(float(x), 3)}</td>" for x in v)
            sig = ", ".join(_num(float(x), 3, False) for x in sg)
            row = f"<tr><td>{html.escape(sh.id)}</td>{cells}<td align='right'>{sig}</td>"
            if drift:
                d = sh.drift_m_per_h
                row += "<td align='right'>" + ", ".join(_num(float(x), 3) for x in d) + "</td>"
            body.append(row + "</tr>")
        more = len(system.shifts) - MAX_SHIFT_ROWS
        out.append(f"<p><b>GNSS shifts</b> ({len(system.shifts)})</p>"
                   "<table cellspacing='0' cellpadding='2'>" + head + "".join(body) + "</table>"
                   + (f"<p>… {more} more in the calibration file</p>" if more > 0 else ""))
    if system.boresight_drift:
        out.append(f"<p><b>Boresight drift</b> (* significant at {100 * ALPHA:g} %)</p>"
                   + _drift_table(system.boresight_drift))
    sc = system.strip_consistency
    if sc is not None:
        if sc.dof > 0:
            verdict = ("strips agree" if sc.p_value >= ALPHA else
                       f"<span style='color:{_NOT}'>strips disagree at {100 * ALPHA:g} %</span>")
            text = (f"χ² = {sc.chi2:.1f} on {sc.dof} dof, p = {sc.p_value:.3g}: {verdict}; "
                    f"worst strips: {html.escape(', '.join(sc.worst_strips)) or '–'}")
            if sc.deviating_strips:
                text += ("; <b>deviating</b>: "
                         + html.escape(", ".join(sc.deviating_strips)))
        else:
            text = "not tested (fewer than two strips with a sigma)"
        out.append(f"<p><b>Strip consistency</b>: {text}</p>")
    for note in system.notes:
        out.append(f"<p style='color:#555'>note: {html.escape(note)}</p>")
    return "".join(out)
