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

#: A component of the reference head's lever arm is dropped instead of the worst
#: parameter when its correlation figure (variance inflation, or share of the null
#: space) is at least this fraction of the worst's (and over the limit itself): the
#: shifts (or the time delay) are then determined relative to the given lever arm of
#: the reference, the other heads' lever arms relative to it as well.
PREFER_REFERENCE = 0.1


class RigColumns:
    """The per-head lever-arm columns of the used images, block-sparse.

    Image ``i`` of head ``h`` has ``R_b^l`` (``R[i]``, ``(3, 3)``) in the three columns
    ``3 k_h .. 3 k_h + 2`` (``k_h`` the head's place among the heads with images) and
    zeros elsewhere; the normal equations are summed head by head on the compact
    ``(n, 3, 3)`` arrays (the dense ``(n, 3, 3 H)`` design is five times larger for a
    five-head rig, and most of it zero).
    """

    def __init__(self, R: np.ndarray, slot: np.ndarray, n_heads: int) -> None:
        self.R, self.slot, self.n_heads = R, slot, n_heads
        self.rows = [np.flatnonzero(slot == k) for k in range(n_heads)]

    @classmethod
    def build(cls, R_b_enu: np.ndarray, camera: np.ndarray, camera_ids: list[str],
              names: list[str]) -> tuple[set[str], RigColumns]:
        """From the used images' ``R_b_enu`` and head index; appends ``dl_x:<id>`` ... to
        ``names``; returns the heads without an image (no columns) and the columns."""
        counts = np.bincount(camera, minlength=len(camera_ids))
        heads = [c for c in range(len(camera_ids)) if counts[c]]
        missing = {camera_ids[c] for c in range(len(camera_ids)) if not counts[c]}
        for c in heads:
            names += [f"{LEVER_NAMES[j]}:{camera_ids[c]}" for j in range(3)]
        place = np.full(len(camera_ids), -1, np.intp)
        place[heads] = np.arange(len(heads))
        return missing, cls(R_b_enu, place[camera], len(heads))

    def dense(self) -> np.ndarray:
        """The ``(n, 3, 3 H)`` design (for a system with other global parameters)."""
        G = np.zeros((self.R.shape[0], 3, 3 * self.n_heads))
        for k, rows in enumerate(self.rows):
            G[rows, :, 3 * k:3 * k + 3] = self.R[rows]
        return G

    def normal(self, W: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``G^T W G`` (block diagonal) and ``G^T W r``."""
        p = 3 * self.n_heads
        N, b = np.zeros((p, p)), np.zeros(p)
        for k, rows in enumerate(self.rows):
            a = self.R[rows] * W[rows][:, :, None]
            sl = slice(3 * k, 3 * k + 3)
            N[sl, sl] = np.einsum("nkp,nkq->pq", a, self.R[rows])
            b[sl] = np.einsum("nkp,nk->p", a, r[rows])
        return N, b

    def coupling(self, W: np.ndarray, group: np.ndarray, n_groups: int,
                 tau: np.ndarray | None, q: int) -> np.ndarray:
        """``X^T W G`` per shift group, ``(n_groups, q, p)`` (``tau``: the drift's
        times, None without drifts)."""
        out = np.zeros((n_groups, q, 3 * self.n_heads))
        for h, rows in enumerate(self.rows):
            a = self.R[rows] * W[rows][:, :, None]
            g = group[rows]
            for k in range(3):
                for j in range(3):
                    out[:, k, 3 * h + j] = np.bincount(g, a[:, k, j], n_groups)
                    if tau is not None:
                        out[:, 3 + k, 3 * h + j] = np.bincount(g, a[:, k, j] * tau[rows],
                                                               n_groups)
        return out

    def fit(self, x: np.ndarray) -> np.ndarray:
        """``G x`` per image, ``(n, 3)``."""
        per_head = x[:3 * self.n_heads].reshape(self.n_heads, 3)
        return np.einsum("nkj,nj->nk", self.R, per_head[self.slot])


def _prefer_reference(names: list[str], keep: list[int], score: np.ndarray, worst: int,
                      camera_ids: list[str], reference: int, floor: float = 0.0) -> int:
    """The position in ``keep`` to drop: the reference head's lever-arm component with
    the largest ``score`` when that is at least :data:`PREFER_REFERENCE` times the
    worst's and over ``floor`` (the determinability limit); else ``worst``."""
    suffix = f":{camera_ids[reference]}"
    limit = max(floor, PREFER_REFERENCE * float(score[worst]))
    cands = [k for k, j in enumerate(keep) if names[j].startswith("dl_")
             and names[j].endswith(suffix) and score[k] > limit]
    return max(cands, key=lambda k: score[k]) if cands else worst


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
