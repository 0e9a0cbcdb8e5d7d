"""The plain-text summary of a calibration (what ``dgcalib calibrate`` prints)."""

from __future__ import annotations

import math

import numpy as np

from ..core.calibration import CalibrationResult
from ..core.strips import compass, flight_direction_deg
from .summary_rig import rig_lines


def _f(x: float, width: int = 10, digits: int = 6) -> str:
    return f"{x:{width}.{digits}f}" if math.isfinite(x) else f"{'-':>{width}}"


#: The strip table's "on" column for each :attr:`StripResult.state`.
STATE_TEXT = {"on": "y", "disabled": "n", "gross": "gross", "forced": "forced"}


def _direction(st) -> str:
    """The ``dir`` column: the compass name of the strip's direction of flight (its
    track; the heading when the track is not known)."""
    return compass(flight_direction_deg(getattr(st, "track_rad", float("nan")),
                                        st.heading_deg))


def strip_state(st) -> str:
    """``y``, ``n`` (disabled), ``gross`` (far off the others: left out) or ``forced``."""
    return STATE_TEXT[st.state]


def summary_lines(result: CalibrationResult, unmatched: tuple[list, list] = ([], [])) -> list[str]:
    """Block estimate, one row per strip, counts: a short table in degrees and metres.

    The strip table's ``dir`` column is the direction of flight (the strip's track,
    the heading when the track is not known: a drone flying west with its nose east
    is ``W``). Its ``on`` column says ``gross`` for a strip left out as far off
    the others (``forced`` when ``strips.include`` keeps it in); the diagnostics
    follow as ``warning: ...`` lines (each is in ``result.warnings``), and a note
    under the table names the gross strips.
    """
    b = np.degrees(result.block_angles_rad)
    s = np.degrees(result.block_sigma_rad)
    w = max([8] + [len(st.id) + 1 for st in result.strips])  # the strip id column
    lines = [
        f"boresight ({result.method}, frame {result.frame}), degrees:",
        f"  {'':8}{'ex':>10} {'ey':>10} {'ez':>10}",
        f"  {'block':8}{_f(b[0])} {_f(b[1])} {_f(b[2])}   ({result.block_n_used} images)",
        f"  {'sigma':8}{_f(s[0])} {_f(s[1])} {_f(s[2])}",
        "",
        f"  {'strip':{w}}{'on':>6} {'dir':>4} {'n':>5} {'used':>5} {'ex':>10} {'ey':>10} "
        f"{'ez':>10} {'sx_m':>7} {'sy_m':>7} {'sz_m':>7}",
    ]
    for st in result.strips:
        a = np.degrees(st.angles_rad)
        pc = st.pc_mean_m
        lines.append(
            f"  {st.id:{w}}{strip_state(st):>6} {_direction(st):>4} "
            f"{st.n_images:5d} {st.n_used:5d} {_f(a[0])} {_f(a[1])} {_f(a[2])} "
            f"{_f(pc[0], 7, 3)} {_f(pc[1], 7, 3)} {_f(pc[2], 7, 3)}"
        )
    gross = [st for st in result.strips if getattr(st, "gross", False) and st.enabled]
    if gross:
        lines += ["", "  gross: " + "; ".join(
            f"strip {st.id} {st.off_deg:.1f} deg off the others, "
            + ("forced in (strips.include)" if st.forced else "left out of the block estimate")
            for st in gross[:10]) + ("; ..." if len(gross) > 10 else "")]
    if len(result.blocks) > 1:
        wb = max([12] + [len(b.id) + 1 for b in result.blocks])
        lines += ["", f"  {'block':{wb}}{'n':>5} {'used':>5} {'ex':>10} {'ey':>10} {'ez':>10}"
                      f" {'sigma (ex, ey, ez)':>26}"]
        for b in result.blocks:
            a, sg = np.degrees(b.angles_rad), np.degrees(b.sigma_rad)
            lines.append(f"  {b.id:{wb}}{b.n_images:5d} {b.n_used:5d} {_f(a[0])} {_f(a[1])} "
                         f"{_f(a[2])}  {_f(sg[0], 8)} {_f(sg[1], 8)} {_f(sg[2], 8)}")
    lines += rig_lines(result)  # a rig's heads and rig table (io/summary_rig.py)
    if result.system is not None:
        lines += [""] + system_lines(result.system)
    n = result.image_id.shape[0]
    lines += [
        "",
        f"images: {n} matched, {int(result.used.sum())} used, {result.n_outliers} outliers "
        f"(k = {result.k:g}), {int(result.excluded.sum())} excluded; unmatched: "
        f"{len(unmatched[0])} AT only, {len(unmatched[1])} navigation only",
    ]
    lines += outlier_lines(result)
    lines += [f"warning: {w}" for w in result.warnings]
    return lines


#: The values of the outlier rule, their units and the factor from radians / metres.
_RULE_VALUES = (("ex", "deg", 180.0 / math.pi), ("ey", "deg", 180.0 / math.pi),
                ("ez", "deg", 180.0 / math.pi), ("dE", "m", 1.0), ("dN", "m", 1.0),
                ("dU", "m", 1.0))


def outlier_lines(result: CalibrationResult, most: int = 10) -> list[str]:
    """The flagged images, worst first: each one's worst value, off its strip's median.

    ``normalised`` is the rule's standardised residual (value minus the median of the
    other images of its strip, over the block's robust scale), so the offset printed
    is ``normalised * scale`` in degrees or metres.
    """
    flagged = np.flatnonzero(result.outlier)
    if not flagged.size:
        return []
    z = np.abs(np.nan_to_num(result.normalised[flagged], nan=0.0))
    worst_value = np.argmax(z, axis=1)
    order = np.argsort(-z[np.arange(flagged.size), worst_value], kind="stable")[:most]
    shown = "" if flagged.size <= most else f", the worst {most}"
    out = [f"outliers ({flagged.size}{shown}; each image's worst value, off its strip's "
           f"median; threshold {result.outlier_threshold:.2f} sigma):"]
    for j in order:
        i, v = int(flagged[j]), int(worst_value[j])
        name, unit, factor = _RULE_VALUES[v]
        zi = float(result.normalised[i, v])
        offset = zi * float(result.outlier_scale[v]) * factor
        state = "forced in" if result.included[i] else "left out"
        out.append(f"  {result.image_id[i]} (strip {result.strip[i]}): {name} "
                   f"{offset:+.4f} {unit} ({abs(zi):.1f} sigma), {state}")
    return out


def _num(x, fmt: str, width: int = 0) -> str:
    """``x`` formatted, or ``-`` (right-aligned in ``width``) when unknown: never ``nan``."""
    if x is None or not math.isfinite(float(x)):
        return f"{'-':>{width}}" if width else "-"
    return format(float(x), fmt)


def _param(name: str, p, unit: str, digits: int = 4) -> str:
    if not p.determinable or p.value is None or not math.isfinite(p.value):
        return f"  {name:14} not determinable: {p.reason}"
    return f"  {name:14} {p.value:+.{digits}f} {unit} +- {_num(p.sigma, f'.{digits}f')}"


def _delay(name: str, d) -> str:
    if not d.determinable or d.value_s is None or not math.isfinite(d.value_s):
        return f"  {name:14} not determinable: {d.reason}"
    sigma_ms = None if d.sigma_s is None else d.sigma_s * 1000.0
    return (f"  {name:14} {d.value_s * 1000:+.2f} ms +- {_num(sigma_ms, '.2f')}"
            " (exposure after the logged time when positive)")


def time_delay_lines(td) -> list[str]:
    """The time delay ``dt`` rows (none when ``system.time_delay`` is off).

    A positive ``dt``: the exposure happened ``dt`` after the logged time; adding it
    to ``navigation.time_offset_s`` removes it.
    """
    if td is None:
        return []
    if td.mode == "one":
        out = [_delay("time delay dt", td.delays[0])]
    else:
        out = [_delay(f"dt block {d.block}", d) for d in td.delays]
    how = f"velocities from the {td.velocity_source}" if td.velocity_source else ""
    if td.attitude_reinterpolated and td.boresight_change_rad is not None:
        c = np.degrees(td.boresight_change_rad)
        how += ("; attitude taken again at t + dt and estimated once more: boresight change "
                f"ex {c[0]:+.6f}, ey {c[1]:+.6f}, ez {c[2]:+.6f} deg")
    if how:
        out.append(f"  {'':14} ({how.lstrip('; ')})")
    return out


def system_lines(system) -> list[str]:
    """The system calibration: lever arm, dc, shifts, drift, strip consistency.

    Unknown values (a sigma from too few images) are printed as ``-``.
    """
    weights = getattr(system, "weighting", "robust component scale")
    out = [f"system calibration (shift model {system.shift_model}, sigma0 "
           f"{_num(system.sigma0, '.3f')}"
           + ("" if weights == "robust component scale" else f", weights: {weights}") + "):"]
    for name, p in zip(("lever arm dx", "lever arm dy", "lever arm dz"), system.lever_arm):
        out.append(_param(name, p, "m", 4))
    if system.dc_mm is not None:
        out.append(_param("dc", system.dc_mm, "mm", 4))
    out += time_delay_lines(system.time_delay)
    if system.shifts:
        drift = system.shifts[0].drift_m_per_h is not None
        ws = max([14] + [len(sh.id) + 1 for sh in system.shifts[:50]])
        out.append(f"  {'shift':{ws}}{'E_m':>8} {'N_m':>8} {'U_m':>8}  {'sigma E, N, U':>24}"
                   + ("   drift E, N, U (m/h)" if drift else ""))
        for sh in system.shifts[:50]:
            v, sg = sh.value_m, sh.sigma_m
            row = (f"  {sh.id:{ws}}" + " ".join(_num(x, "+8.3f", 8) for x in v) + "  "
                   + " ".join(_num(x, "8.3f", 8) for x in sg))
            if drift:
                row += "   " + " ".join(_num(x, "+7.3f", 7) for x in sh.drift_m_per_h)
            out.append(row)
        if len(system.shifts) > 50:
            out.append(f"  ... {len(system.shifts) - 50} more in the calibration file")
    for d in system.boresight_drift:
        flags = ", ".join(n for n, f in zip(("ex", "ey", "ez"), d.significant) if f) or "none"
        out.append(f"  boresight drift, block {d.block} ({_num(d.duration_h, '.2f')} h): "
                   + ", ".join(f"{n} {_num(v, '+.4f')} +- {_num(s, '.4f')}"
                               for n, v, s in zip(("ex", "ey", "ez"), d.value_deg_per_h,
                                                  d.sigma_deg_per_h))
                   + f" deg/h; significant at 1%: {flags}")
    sc = system.strip_consistency
    if sc is not None and sc.dof > 0:
        out.append(f"  strip consistency: chi2 {_num(sc.chi2, '.1f')} on {sc.dof} dof, p = "
                   f"{_num(sc.p_value, '.3g')}; worst strips: {', '.join(sc.worst_strips)}"
                   + (f"; deviating: {', '.join(sc.deviating_strips)}"
                      if sc.deviating_strips else ""))
    out += [f"  note: {n}" for n in system.notes]
    return out
