"""The plain-text summary of a rig's heads and rig check (``dgcalib calibrate``).

For a rig the summary's top rows are the reference head's (the top-level result);
these lines name every head: its boresight, sigma, images and lever-arm correction,
then the rig table (each head's deviation from its nominal rotation relative to the
reference head, :mod:`dgcalib_gui.core.rig_check`).
"""

from __future__ import annotations

import math

import numpy as np


def _f(x: float, width: int = 10, digits: int = 6) -> str:
    return f"{x:{width}.{digits}f}" if math.isfinite(float(x)) else f"{'-':>{width}}"


def _lever(cam) -> str:
    params = cam.lever_arm
    if not params:
        return ""
    parts = []
    for name, p in zip(("dx", "dy", "dz"), params):
        ok = p.determinable and p.value is not None and math.isfinite(p.value)
        parts.append(f"{name} {p.value:+.3f}" if ok else f"{name} -")
    return "  lever arm " + ", ".join(parts) + " m"


def rig_lines(result) -> list[str]:
    """The heads and the rig table (none for one camera)."""
    cameras = getattr(result, "cameras", None)
    if not cameras:
        return []
    rig = getattr(result, "rig", None)
    ref = rig.reference if rig is not None else cameras[0].id
    w = max([8] + [len(c.id) + 1 for c in cameras])
    lines = ["", f"cameras ({len(cameras)}; the boresight and strip angles above are camera "
             f"{ref}'s, the reference; their image counts and the shifts are of all heads), "
             "degrees:",
             f"  {'camera':{w}}{'on':>3} {'n':>5} {'used':>5} {'ex':>10} {'ey':>10} {'ez':>10}"
             f"  {'sigma ex, ey, ez':>26}"]
    for c in cameras:
        a, s = np.degrees(c.angles_rad), np.degrees(c.sigma_rad)
        lines.append(f"  {c.id:{w}}{'y' if c.enabled else 'n':>3} {c.n_images:5d} "
                     f"{c.n_used:5d} {_f(a[0])} {_f(a[1])} {_f(a[2])}  {_f(s[0], 8)} "
                     f"{_f(s[1], 8)} {_f(s[2], 8)}{_lever(c)}")
        # (a head's notes, "camera X: too few images ...", are in the warnings below)
    if rig is not None:
        lines += ["", f"rig check: each head relative to camera {rig.reference} (deviation "
                  "from the nominal relative rotation, body axes), degrees:",
                  f"  {'camera':{w}}{'a':>10} {'b':>10} {'c':>10}  {'sigma a, b, c':>26}"]
        for h in rig.heads:
            if h.camera == rig.reference:
                continue
            a, s = np.degrees(h.angles_rad), np.degrees(h.sigma_rad)
            lines.append(f"  {h.camera:{w}}{_f(a[0])} {_f(a[1])} {_f(a[2])}  {_f(s[0], 8)} "
                         f"{_f(s[1], 8)} {_f(s[2], 8)}")
        lines += [f"  note: {n}" for n in rig.notes]
    return lines
