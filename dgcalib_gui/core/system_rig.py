"""The lever arms of a rig in the system estimate (:func:`.system.estimate_system`).

One antenna, several heads: each head ``c`` has its own lever-arm error ``dl_c``
(body frame), whose columns are ``R_b^l`` on that head's images only, next to
the GNSS shifts that all heads share. Within a strip (constant attitude) the sum
of the heads' columns is the shift's, so a shift per strip leaves the heads'
*differences* determinable but not their common part; the vertical one is never
separable from a height shift. The estimate then drops that component for the
reference head (fixed at its given value) and the other heads are determined
relative to it: :func:`_rig_lever_parameters` says so in a note.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

LEVER_NAMES = ("dl_x", "dl_y", "dl_z")

#: The reference head's component is dropped instead of the worst one when its
#: correlation figure (variance inflation, or share of the null space) is at least
#: this fraction of the worst's.
PREFER_REFERENCE = 0.5


def _rig_lever_columns(R_b_enu: np.ndarray, camera: np.ndarray, camera_ids: list[str],
                       names: list[str], cols: list[np.ndarray]) -> set[str]:
    """Append the per-head lever-arm columns (``dl_x:<id>`` ...) of the used images
    (``R_b_enu`` and ``camera`` already of those); returns the heads without an image
    (no columns: not determinable)."""
    missing = set()
    for c, cid in enumerate(camera_ids):
        mine = camera == c
        if not mine.any():
            missing.add(cid)
            continue
        for j in range(3):
            names.append(f"{LEVER_NAMES[j]}:{cid}")
            cols.append(R_b_enu[:, :, j] * mine[:, None])
    return missing


def _prefer_reference(names: list[str], keep: list[int], score: np.ndarray, worst: int,
                      camera_ids: list[str], reference: int) -> int:
    """The position in ``keep`` to drop: the reference head's component of the worst
    lever-arm component when its ``score`` is within :data:`PREFER_REFERENCE` of it."""
    name = names[keep[worst]]
    if not name.startswith("dl_") or ":" not in name:
        return worst
    ref_name = f"{name.split(':', 1)[0]}:{camera_ids[reference]}"
    for k, j in enumerate(keep):
        if names[j] == ref_name and score[k] >= PREFER_REFERENCE * score[worst]:
            return k
    return worst


def _rig_lever_parameters(names: list[str], param: Callable, camera_ids: list[str],
                          no_image: set[str], dropped: dict[int, str],
                          notes: list[str]) -> list[list]:
    """Each head's three ``Parameter`` (``param(j)`` of the estimate's column ``j``), and
    the note for components determined only relative to a dropped head's."""
    from .system import Parameter

    out = []
    for cid in camera_ids:
        if cid in no_image:
            out.append([Parameter(None, None, False, f"no image of camera {cid} is used")
                        for _ in range(3)])
            continue
        out.append([param(names.index(f"{LEVER_NAMES[j]}:{cid}")) for j in range(3)])
    for j, comp in enumerate(LEVER_NAMES):
        off = [cid for cid, ps in zip(camera_ids, out) if cid not in no_image
               and not ps[j].determinable]
        on = [cid for cid, ps in zip(camera_ids, out) if ps[j].determinable]
        if off and on:
            notes.append(f"{comp} of camera(s) {', '.join(off)} not determinable (fixed at the "
                         f"given lever arm); the {comp} of camera(s) {', '.join(on)} are "
                         f"estimated relative to it: they are right if the given "
                         f"{comp} of {', '.join(off)} is")
    return out
