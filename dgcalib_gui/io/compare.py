"""Compare two calibration files: what changed, and is it more than the noise?

For each quantity found in both files (the boresight angles of the project and
of blocks with the same id, the lever arm ``l_cam - l_gnss - dl`` where ``dl`` was
estimated, the camera constant correction ``dc``, the time delay ``dt`` of
``system.time_delay_s`` in ms, per block when both give blocks; the event delay
``time_offset_s + dt`` when the two were estimated with different recorded
``navigation.time_offset_s``), the difference ``d = B - A``,
its combined standard deviation ``sigma = sqrt(sigma_A^2 + sigma_B^2)`` (the two
calibrations are independent flights), and the test: **significant when
``|d| > z sigma``**, with ``z`` the two-sided normal critical value at level
``alpha`` (default ``alpha = 1 %``, ``z = 2.576``) or, when ``k`` is given,
``z = k`` (e.g. the 3-sigma rule). A quantity without a sigma on either side is
listed with its difference and "not tested"; a quantity one file does not give
(a boresight-only certificate has no lever arm) is listed as missing.

Both contents are checked first (:func:`.calibration_schema.validate_calibration`),
``k`` must be a positive finite number and ``alpha`` lie in (0, 1) (``ValueError``
naming the CLI option).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..core.stats import two_sided_critical
from .calibration_schema import validate_calibration

ALPHA = 0.01


@dataclass
class Difference:
    """One compared quantity (angles in degrees, lengths in metres, dc in mm)."""

    name: str
    unit: str
    a: float | None
    sigma_a: float | None
    b: float | None
    sigma_b: float | None
    diff: float | None
    sigma: float | None
    significant: bool | None   # None: not tested
    note: str = ""

    @property
    def ratio(self) -> float | None:
        """``|d| / sigma``."""
        if self.diff is None or not self.sigma:
            return None
        return abs(self.diff) / self.sigma


@dataclass
class Comparison:
    a_name: str
    b_name: str
    z: float
    test: str
    rows: list[Difference] = field(default_factory=list)
    #: what the differences look like (the meridian convergence, ...), one line each
    notes: list[str] = field(default_factory=list)

    @property
    def significant(self) -> list[Difference]:
        return [r for r in self.rows if r.significant]

    def lines(self) -> list[str]:
        """A table for the terminal."""
        def f(v, d=6, sign=True):
            return (f"{v:+.{d}f}" if sign else f"{v:.{d}f}") if v is not None else "-"

        out = [f"A: {self.a_name}", f"B: {self.b_name}", f"test: {self.test}",
               f"  {'quantity':22}{'A':>12} {'sA':>10} {'B':>12} {'sB':>10} {'B-A':>12} "
               f"{'sigma':>10} {'|d|/s':>7}  result"]
        for r in self.rows:
            d = 6 if r.unit == "deg" else 4
            res = ("SIGNIFICANT" if r.significant else "ok") if r.significant is not None \
                else "not tested" + (f" ({r.note})" if r.note else "")
            ratio = f"{r.ratio:7.2f}" if r.ratio is not None else f"{'-':>7}"
            out.append(f"  {r.name + ' [' + r.unit + ']':22}{f(r.a, d):>12} "
                       f"{f(r.sigma_a, d, False):>10} {f(r.b, d):>12} {f(r.sigma_b, d, False):>10} "
                       f"{f(r.diff, d):>12} {f(r.sigma, d, False):>10} {ratio}  {res}")
        n = len(self.significant)
        out.append(f"{n} significant difference(s)" + (": " + ", ".join(
            r.name for r in self.significant) if n else ""))
        out += [f"note: {n}" for n in self.notes]
        return out


def _ok(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def _row(name: str, unit: str, a, sa, b, sb, z: float, note: str = "") -> Difference:
    if not (_ok(a) and _ok(b)):
        return Difference(name, unit, a, sa, b, sb, None, None, None, note or "missing")
    d = float(b) - float(a)
    if not (_ok(sa) and _ok(sb)) or (sa == 0 and sb == 0):
        return Difference(name, unit, a, sa, b, sb, d, None, None, note or "no sigma")
    s = math.hypot(sa, sb)
    return Difference(name, unit, a, sa, b, sb, d, s, abs(d) > z * s)


def _lever(calib: dict):
    """Effective lever arm ``l_cam - l_gnss - dl`` and sigma per component (sigma None:
    given, not estimated; value None: the file gives no lever arms)."""
    lever = calib.get("lever_arm") or {}
    l_cam = lever.get("camera_m")
    l_gnss = lever.get("gnss_antenna_m")
    if l_cam is None or l_gnss is None:
        return [None, None, None], [None, None, None]
    value = [float(c) - float(g) for c, g in zip(l_cam, l_gnss)]
    sigma: list = [None, None, None]
    corr = (calib.get("system") or {}).get("lever_arm_correction_m")
    if corr:
        for j in range(3):
            if corr["determinable"][j] and corr["value"][j] is not None:
                value[j] -= corr["value"][j]
                sigma[j] = corr["sigma"][j]
    return value, sigma


def compare(a: dict, b: dict, alpha: float = ALPHA, k: float | None = None) -> Comparison:
    """Differences ``B - A`` of two calibration files' contents, tested.

    Parameters
    ----------
    a, b : dict
        Calibration files as read by ``read_calibration`` (A the older one).
    alpha : float
        Two-sided level of each test (normal distribution), default 1 %.
    k : float, optional
        Use ``|d| > k sigma`` instead of ``alpha``.
    """
    validate_calibration(a, "A")
    validate_calibration(b, "B")
    if k is not None:
        kf = float(k) if isinstance(k, (int, float)) and not isinstance(k, bool) else math.nan
        if not (math.isfinite(kf) and kf > 0):
            raise ValueError(f"--k: expected a positive finite number of sigmas, got {k!r}")
        z, test = kf, f"|B - A| > {kf:g} sigma (sigma = sqrt(sA^2 + sB^2))"
    else:
        if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not (
                0.0 < alpha < 1.0):
            raise ValueError(f"--alpha: expected a level between 0 and 1 (exclusive), got "
                             f"{alpha!r}")
        z = two_sided_critical(alpha)
        test = (f"|B - A| > {z:.3f} sigma: two-sided, alpha = {100 * alpha:g} % per quantity "
                "(normal; sigma = sqrt(sA^2 + sB^2))")
    out = Comparison(str(a.get("project", "A")), str(b.get("project", "B")), z, test)
    ba, bb = a.get("boresight") or {}, b.get("boresight") or {}
    sa, sb = ba.get("sigma_deg") or [None] * 3, bb.get("sigma_deg") or [None] * 3
    for j, n in enumerate(("ex", "ey", "ez")):
        out.rows.append(_row(f"boresight {n}", "deg", ba.get(f"{n}_deg"), sa[j],
                             bb.get(f"{n}_deg"), sb[j], z))
    blocks_a = {x["id"]: x for x in a.get("blocks") or []}
    blocks_b = {x["id"]: x for x in b.get("blocks") or []}
    if len(blocks_a) > 1 or len(blocks_b) > 1:
        for bid in [i for i in blocks_a if i in blocks_b]:
            xa, xb = blocks_a[bid], blocks_b[bid]
            for j, n in enumerate(("ex", "ey", "ez")):
                out.rows.append(_row(f"block {bid} {n}", "deg", xa.get(f"{n}_deg"),
                                     (xa.get("sigma_deg") or [None] * 3)[j], xb.get(f"{n}_deg"),
                                     (xb.get("sigma_deg") or [None] * 3)[j], z))
    note = convergence_note(a, b, out.rows[:3], z)
    if note:
        out.notes.append(note)
    la, sla = _lever(a)
    lb, slb = _lever(b)
    missing = [name for name, v in (("A", la[0]), ("B", lb[0])) if v is None]
    for j, n in enumerate("xyz"):
        given = [name for name, v in (("A", sla[j]), ("B", slb[j])) if v is None]
        note = ("no lever arms in " + " and ".join(missing) if missing else
                "" if not given else "lever arm given, not estimated, in "
                + ("both files" if len(given) == 2 else given[0]))
        out.rows.append(_row(f"lever arm {n}", "m", la[j], sla[j], lb[j], slb[j], z, note))
    dca = ((a.get("system") or {}).get("dc_mm") or {})
    dcb = ((b.get("system") or {}).get("dc_mm") or {})
    if dca or dcb:
        why = []
        for name, dc in (("A", dca), ("B", dcb)):
            if not dc:
                why.append(f"not estimated in {name}")
            elif not dc.get("determinable") or dc.get("value") is None:
                why.append(f"not determinable in {name}")
        out.rows.append(_row("dc", "mm", dca.get("value"), dca.get("sigma"), dcb.get("value"),
                             dcb.get("sigma"), z, "; ".join(why)))
    _time_delay_rows(out, a, b, z)
    from .compare_rig import rig_rows  # each head of a rig (io/compare_rig.py)

    rig_rows(out, a, b, z)
    return out


def _delays(calib: dict) -> dict[str | None, tuple] | None:
    """``{block: (dt_s, sigma_s, why_not, offset_s)}`` of a file's ``system.time_delay_s``
    (block None: the one ``dt`` of the project); None when the file has none.
    ``offset_s``: the ``navigation.time_offset_s`` it was estimated with (None: not
    recorded, or the blocks' differ for the one ``dt``)."""
    td = (calib.get("system") or {}).get("time_delay_s")
    if td is None:
        return None
    offsets = {str(o["block"]): o.get("time_offset_s") for o in td.get("time_offsets") or []}

    def entry(d: dict, block: str | None):
        ok = d.get("determinable") and d.get("value") is not None
        if block is not None:
            off = offsets.get(block)
        else:
            values = set(offsets.values())
            off = next(iter(values)) if len(values) == 1 else None
        return (d.get("value") if ok else None, d.get("sigma") if ok else None,
                "" if ok else (d.get("reason") or "not determinable"), off)

    if td.get("blocks"):
        return {str(x["block"]): entry(x, str(x["block"])) for x in td["blocks"]}
    return {None: entry(td, None)}


def _time_delay_rows(out: Comparison, a: dict, b: dict, z: float) -> None:
    """The ``dt`` row(s) (ms): one per block both give (a project's one ``dt`` is
    compared with each block of the other); the total ``time_offset_s + dt`` when the
    two were estimated with different recorded offsets (the same event delay then)."""
    da, db = _delays(a), _delays(b)
    if da is None and db is None:
        return
    if da is None or db is None:
        have, name, d = ("A", "B", da) if db is None else ("B", "A", db)
        vals = [v[0] for v in d.values() if v[0] is not None]
        what = ", ".join(f"{v * 1000:+.3f} ms" for v in vals) or "not determinable"
        out.notes.append(f"time delay dt: only {have} estimates it ({what}); {name} was "
                         "calibrated without system.time_delay, so along-track timing "
                         "errors are in its boresight and shifts: not compared")
        return
    if None in da and None in db:
        pairs = [(None, da[None], db[None])]
    elif None in da or None in db:
        one, blocks = (da[None], db) if None in da else (db[None], da)
        pairs = [(k, *((one, v) if None in da else (v, one))) for k, v in blocks.items()]
        out.notes.append("time delay dt: " + ("A" if None in da else "B") + " has one dt "
                         "for the project, compared with each block's of the other")
    else:
        pairs = [(k, da[k], db[k]) for k in da if k in db]
        only = sorted(set(da) ^ set(db))
        if only:
            out.notes.append("time delay dt of block(s) in one file only, not compared: "
                             + ", ".join(only))
    for block, ea, eb in pairs:
        (va, sa, why_a, oa), (vb, sb, why_b, ob) = ea, eb
        label = "dt" if block is None else f"block {block} dt"
        why = "; ".join(f"not determinable in {n} ({w})" for n, w in (("A", why_a),
                                                                       ("B", why_b)) if w)
        if oa is not None and ob is not None and oa != ob:
            out.notes.append(
                f"time delay {label}: estimated with navigation.time_offset_s {oa:g} s (A) "
                f"and {ob:g} s (B): compared as time_offset_s + dt (the event delay)")
            label += " + offset"
            va = None if va is None else va + oa
            vb = None if vb is None else vb + ob
        elif not why and (oa is None or ob is None):
            unknown = " and ".join(n for n, o in (("A", oa), ("B", ob)) if o is None)
            out.notes.append(f"time delay {label}: {unknown} does not record the "
                             "navigation.time_offset_s dt was estimated with (not in the "
                             "file, or one dt over blocks of different offsets); compared "
                             "as if the offsets were equal")

        def ms(v):
            return None if v is None else float(v) * 1000.0
        out.rows.append(_row(label, "ms", ms(va), ms(sa), ms(vb), ms(sb), z, why))


def _convergence_at(a: dict, b: dict) -> float | None:
    """The meridian convergence (deg) of one file's grid at the other's tangent-plane
    origin, when one is a grid calibration and the other a tangent-plane one."""
    for grid, ltp in ((a, b), (b, a)):
        origin = ltp.get("ltp_origin")
        if grid.get("frame") == "grid" and ltp.get("frame") == "ltp" and origin:
            try:
                import numpy as np

                from ..core.frames import GridFrame

                gamma = GridFrame(str(grid.get("crs"))).convergence(
                    np.radians(origin[0]), np.radians(origin[1]))
            except (ValueError, TypeError, IndexError):
                return None
            return math.degrees(float(gamma))
    return None


def convergence_note(a: dict, b: dict, rows: list[Difference], z: float) -> str | None:
    """Name a boresight difference that is the meridian convergence.

    An AT in topocentric axes read as grid (or the reverse) turns every camera
    about the vertical by the convergence ``gamma``; in the body frame that is a
    rotation of ``|gamma|`` about the body's vertical, spread over ex, ey, ez by the
    camera's tilt (0.75 deg ex and 0.43 deg ez at -60 deg gimbal pitch for 0.86
    deg). The difference is named when its size is ``|gamma|`` within ``z`` sigma
    and within 10 %; ``gamma`` is the grid's at the tangent plane's origin, so one
    calibration must be in each frame.
    """
    gamma = _convergence_at(a, b)
    diffs = [r.diff for r in rows]
    if gamma is None or abs(gamma) < 0.05 or any(d is None for d in diffs):
        return None
    size = math.sqrt(sum(d * d for d in diffs))
    if size == 0:
        return None
    sigmas = [r.sigma if r.sigma is not None else 0.0 for r in rows]
    sigma = math.sqrt(sum((d / size * s) ** 2 for d, s in zip(diffs, sigmas)))
    off = abs(size - abs(gamma))
    if off <= 0.1 * abs(gamma) and off <= max(z * sigma, 0.01 * abs(gamma)):
        return (f"the boresight differs by the meridian convergence ({gamma:.3f} deg): "
                f"one of the AT files is in topocentric axes, not grid (difference "
                f"{size:.3f} deg as a rotation; check how each AT file was converted: "
                "docs/drone-projects.md)")
    return None
