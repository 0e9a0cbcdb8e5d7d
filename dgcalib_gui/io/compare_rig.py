"""``dgcalib compare`` of two rig calibrations: each head's boresight and rig rotation.

For every camera id both files list in ``cameras[]`` (docs/camera-rigs.md), in A's
order:

- ``camera X ex`` (``ey``, ``ez``): its boresight ``B - A`` with ``sigma =
  sqrt(sA^2 + sB^2)``, tested as the project's boresight (:mod:`.compare`);
- ``camera X rig a`` (``b``, ``c``): the change of its deviation from the nominal
  relative rotation to the reference head, **composed** (``D_A^T D_B``,
  :func:`dgcalib_gui.core.rig_check.relative_change`, never differenced), with the
  first-order sigma of both files, significant when ``|d| > z sigma``. Only when both
  files give the rig table with the same reference head (else a note).

A camera in one file only is named in a note; a one-camera file compared with a rig
compares the top-level boresight only (the reference head's), and says so.
"""

from __future__ import annotations

import math

import numpy as np

from .compare import Comparison, Difference, _row


def _angles(values) -> np.ndarray:
    return np.radians(np.array([np.nan if v is None else float(v) for v in values]))


def rig_rows(out: Comparison, a: dict, b: dict, z: float) -> None:
    """Add each head's rows and notes to ``out`` (nothing when neither is a rig)."""
    ca, cb = a.get("cameras"), b.get("cameras")
    if not ca and not cb:
        return
    if not ca or not cb:
        rig, name = ("A", "B") if ca else ("B", "A")
        out.notes.append(f"cameras: only {rig} is a rig; the boresight rows compare {name}'s "
                         f"camera with {rig}'s reference camera "
                         f"{(a if ca else b).get('rig', {}).get('reference', '?')}")
        return
    by_b = {c["id"]: c for c in cb}
    common = [c for c in ca if c["id"] in by_b]
    only = [f"{c['id']} (A)" for c in ca if c["id"] not in by_b] + \
        [f"{c['id']} (B)" for c in cb if c["id"] not in {x["id"] for x in ca}]
    if only:
        out.notes.append("cameras in one file only, not compared: " + ", ".join(only))
    moved = set()  # cameras whose nominal mounting differs between the files
    for cam_a in common:
        cam_b = by_b[cam_a["id"]]
        xa, xb = cam_a["boresight"], cam_b["boresight"]
        sa = xa.get("sigma_deg") or [None] * 3
        sb = xb.get("sigma_deg") or [None] * 3
        for j, n in enumerate(("ex", "ey", "ez")):
            out.rows.append(_row(f"camera {cam_a['id']} {n}", "deg", xa.get(f"{n}_deg"), sa[j],
                                 xb.get(f"{n}_deg"), sb[j], z))
        if not np.allclose(np.array(cam_a["mounting"], float), np.array(cam_b["mounting"],
                                                                          float), atol=1e-9):
            moved.add(cam_a["id"])
            out.notes.append(f"camera {cam_a['id']}: the two files give different nominal "
                             "mountings; its boresight rows compare angles about different "
                             "axes")
    _relative_rows(out, a, b, [c["id"] for c in common], z, moved)


def _relative_rows(out: Comparison, a: dict, b: dict, ids: list[str], z: float,
                   moved: set[str] = frozenset()) -> None:
    from ..core.rig_check import relative_change

    ra, rb = a.get("rig"), b.get("rig")
    if ra is None or rb is None:
        out.notes.append("rig check: not in " + " and ".join(
            n for n, r in (("A", ra), ("B", rb)) if r is None) + "; relative rotations not "
            "compared")
        return
    if ra["reference"] != rb["reference"]:
        out.notes.append(f"rig check: A's reference camera is {ra['reference']}, B's "
                         f"{rb['reference']}; relative rotations not compared (give both "
                         "projects the same reference_camera)")
        return
    rel_a = {h["camera"]: h for h in ra["relative"]}
    rel_b = {h["camera"]: h for h in rb["relative"]}
    for cid in ids:
        if cid == ra["reference"] or cid not in rel_a or cid not in rel_b:
            continue
        ha, hb = rel_a[cid], rel_b[cid]
        aa, sa = _angles(ha["angles_deg"]), _angles(ha["sigma_deg"])
        ab, sb = _angles(hb["angles_deg"]), _angles(hb["sigma_deg"])
        diff, sigma, significant = relative_change(aa, sa, ab, sb, z)
        for j, n in enumerate("abc"):
            out.rows.append(_relative(f"camera {cid} rig {n}", ha, hb, j, diff[j], sigma[j],
                                      significant[j]))
        if moved & {cid, ra["reference"]}:
            # the rows compare deviations from two different nominals: name what the
            # calibrated relative rotation itself did
            turn = np.array(ha["rotation"], float).T @ np.array(hb["rotation"], float)
            skew = turn - turn.T  # atan2 of both parts: exact for small angles too
            sin2 = np.linalg.norm([skew[2, 1], skew[0, 2], skew[1, 0]])
            angle = np.degrees(np.arctan2(sin2, np.trace(turn) - 1))
            out.notes.append(f"camera {cid}: its rig rows include the change of the nominal "
                             "mounting (its own or the reference's); its calibrated relative "
                             "rotation R_rel = (R_c_ref^b)^T R_c^b changed by "
                             f"{angle:.6f} deg")


def _relative(name: str, ha: dict, hb: dict, j: int, diff: float, sigma: float,
              significant: bool | None) -> Difference:
    def num(x: float) -> float | None:
        return float(np.degrees(x)) if math.isfinite(x) else None

    d, s = num(diff), num(sigma)
    note = "" if significant is not None else ("missing" if d is None else "no sigma")
    return Difference(name, "deg", ha["angles_deg"][j], ha["sigma_deg"][j],
                      hb["angles_deg"][j], hb["sigma_deg"][j], d,
                      s if significant is not None else None, significant, note)
