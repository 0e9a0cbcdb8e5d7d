"""The project tree of a camera rig: Block > Camera > Strip > images (issue 19).

:class:`CameraTreeMixin` adds a camera level to
:class:`~.project_tree.ProjectTreeModel` when the project lists two or more
``cameras``; with fewer every method is the base's (today's tree exactly).

- A **camera** row switches its head on or off
  (:meth:`~dgcalib_gui.io.project.Project.set_camera_enabled`:
  ``cameras[i].enabled``, the core's ``disabled_cameras``): the head's own
  estimate is still computed and shown, but its images leave everything shared
  (the GNSS shifts and lever arms of the system estimate, the flight's strip
  counts). The same head under several blocks is one switch (one installation).
- A **strip** row under a camera is the FLIGHT's strip: the heads expose
  together, so a strip is one piece of flight for all of them (its GNSS shift is
  shared); unchecking it switches it off for every head (``strips.disabled``), and
  every camera's row of that strip follows. Dropping one head's images of a strip
  is done image by image (``images.exclude``) or by switching the head off. The
  tooltip says so. Its numbers are the head's own (``CameraResult.strips``).
- **Images** are the head's images of the strip, fetched lazily in batches as
  today (:data:`~.project_tree.FETCH_BATCH`), one index array for all pairs of
  camera and strip (no Python object per image).

Internal ids (``G`` block groups (0 or >= 2), ``C`` cameras, ``S`` strips,
``NB = max(G, 1)``): 0 a top row (a block, or a camera without groups); ``1 + b``
a camera row under block ``b``; ``1 + G + n`` a strip row under camera node ``n =
b * C + c``; ``1 + G + NB * C + c * S + s`` an image row of camera ``c`` in strip
``s``.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QModelIndex, Qt

from ..io.project_rig import camera_ids
from .colors import strip_icon
from .project_tree import (
    _FLAGS,
    _FLAGS_CHECK,
    _FLAGS_LEAF,
    _FLAGS_LEAF_CHECK,
    COLUMNS,
    FETCH_BATCH,
    RESULT_FIRST_COLUMN,
    ProjectTreeModel,
    _fmt,
    _Members,
    angle_lines,
)

Role = Qt.ItemDataRole
_TOP = 0
_RIGHT = int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
_LAST = len(COLUMNS) - 1
_ROOT = QModelIndex()

#: The strip row's tooltip line under a camera (what its checkbox means).
STRIP_UNDER_CAMERA = ("the flight's strip, shared by every camera: unchecking it switches it "
                      "off for all heads (strips.disabled); to leave out only this head's "
                      "images of it, uncheck them one by one or switch the camera off")
#: The camera row's tooltip line (what its checkbox means).
CAMERA_SWITCH = ("unchecked: this head is switched off (cameras[].enabled false): its own "
                 "boresight is still estimated and shown, but its images are left out of "
                 "the shared system estimate (GNSS shifts, lever arms) and the strip counts")


def rig_camera_ids(project) -> list[str]:
    """The camera ids of a project with a camera level (two or more cameras), else []."""
    if project is None:
        return []
    ids = camera_ids(project.data)
    return ids if len(ids) >= 2 else []


class CameraTreeMixin:
    """The camera level over :class:`~.project_tree.ProjectTreeModel` (see the module)."""

    def _init_cameras(self) -> None:
        self.camera_ids: list[str] = []
        self.camera_index = np.zeros(0, np.intp)
        self.pair_members = _Members(np.zeros(0, np.intp), np.zeros(0, np.intp))
        self.pair_row = np.zeros(0, np.intp)
        self._pair_fetched: list[int] = []
        self._camera_of_image: np.ndarray | None = None
        self.node_counts = np.zeros(0, np.intp)  # images under each camera node

    @property
    def n_cameras(self) -> int:
        """Cameras shown as a level (0: no camera level, today's tree)."""
        return len(self.camera_ids)

    # ---- filling ------------------------------------------------------------
    def set_layout(self, project, image_id, time_s, heading_rad, strip_ids, strip_index,
                   block=None, camera=None) -> None:
        """As the base's; ``camera`` (N,) each image's camera id (a rig's camera level)."""
        self._camera_of_image = None if camera is None else np.asarray(camera).astype(str)
        super().set_layout(project, image_id, time_s, heading_rad, strip_ids, strip_index,
                           block)

    def _group(self, block) -> None:
        super()._group(block)  # inside the base's model reset
        ids = rig_camera_ids(self.project)
        cam = self._camera_of_image
        if not ids or cam is None or cam.shape != self.image_id.shape:
            self._init_cameras()
            return
        self.camera_ids = ids
        self.camera_index = np.full(cam.size, -1, np.intp)
        for k, cid in enumerate(ids):  # a few heads: a whole-array comparison each
            self.camera_index[cam == cid] = k
        n_s = len(self.strip_ids)
        ok = (self.strip_index >= 0) & (self.camera_index >= 0)
        pair = np.where(ok, self.camera_index * n_s + self.strip_index, -1)
        order = self.members.order  # by strip, then flight order: stable by pair keeps it
        order = order[pair[order] >= 0]
        order = order[np.argsort(pair[order], kind="stable")]
        counts = np.bincount(pair[order], minlength=len(ids) * n_s)[:len(ids) * n_s]
        self.pair_members = _Members(order, counts)
        self.pair_row = np.full(self.image_id.size, -1, np.intp)
        self.pair_row[order] = np.arange(order.size) - np.repeat(
            self.pair_members.starts[:-1], counts)
        self._pair_fetched = [0] * (len(ids) * n_s)
        per_pair = counts.reshape(len(ids), n_s)
        if self.n_groups:
            self.node_counts = np.array([per_pair[c, strips].sum() for strips in self.block_strips
                                         for c in range(len(ids))], np.intp)
        else:
            self.node_counts = per_pair.sum(axis=1)

    def clear(self) -> None:
        self._camera_of_image = None
        super().clear()

    def set_result(self, result) -> None:
        if not self.n_cameras or result.camera is None:
            return super().set_result(result)
        same = ([s.id for s in result.strips] == self.strip_ids
                and result.image_id.shape == self.image_id.shape
                and np.array_equal(result.strip_index, self.strip_index)
                and np.array_equal(result.camera, self._camera_of_image))
        if not same:
            self.set_layout(self.project, result.image_id, result.time_s,
                            np.zeros(result.image_id.size), [s.id for s in result.strips],
                            result.strip_index, result.block, result.camera)
            self.heading_deg = np.array([s.heading_deg for s in result.strips])
        self.result = result
        self.refresh(RESULT_FIRST_COLUMN)

    # ---- positions ------------------------------------------------------------
    @property
    def _nb(self) -> int:
        return max(self.n_groups, 1)

    def _strips_of_node(self, node: int) -> np.ndarray | range:
        if self.n_groups:
            return self.block_strips[node // self.n_cameras]
        return range(len(self.strip_ids))

    def _node(self, b: int, c: int) -> int:
        return b * self.n_cameras + c

    def _kind(self, index: QModelIndex):
        if not self.n_cameras:
            return super()._kind(index)
        iid, g, c = index.internalId(), self.n_groups, self.n_cameras
        if iid == _TOP:
            return ("block", index.row()) if g else ("camera", index.row())
        if iid <= g:
            return "camera", (iid - 1) * c + index.row()
        n_nodes = self._nb * c
        if iid <= g + n_nodes:
            return "strip", int(self._strips_of_node(iid - 1 - g)[index.row()])
        return "image", int(self.pair_members[iid - 1 - g - n_nodes][index.row()])

    def _node_of_strip_row(self, index: QModelIndex) -> int:
        return index.internalId() - 1 - self.n_groups

    def camera_node_index(self, node: int, column: int = 0) -> QModelIndex:
        """The index of camera node ``node`` (``b * C + c``)."""
        b, c = divmod(node, self.n_cameras)
        if self.n_groups:
            return self.createIndex(c, column, 1 + b)
        return self.createIndex(c, column, _TOP)

    def pair_index(self, c: int, s: int, column: int = 0) -> QModelIndex:
        """The strip row of strip ``s`` under camera ``c`` (of the strip's block)."""
        b = int(self.block_of_strip[s]) if self.n_groups else 0
        return self.createIndex(int(self.strip_row[s]), column,
                                1 + self.n_groups + self._node(b, c))

    # ---- structure ------------------------------------------------------------
    def index(self, row: int, column: int, parent: QModelIndex = _ROOT) -> QModelIndex:
        if not self.n_cameras:
            return super().index(row, column, parent)
        if row < 0 or not 0 <= column < len(COLUMNS) or row >= self.rowCount(parent):
            return QModelIndex()
        if not parent.isValid():
            return self.createIndex(row, column, _TOP)
        kind, n = self._kind(parent)
        g, n_nodes = self.n_groups, self._nb * self.n_cameras
        if kind == "block":
            return self.createIndex(row, column, 1 + n)
        if kind == "camera":
            return self.createIndex(row, column, 1 + g + n)
        if kind == "strip":
            node = self._node_of_strip_row(parent)
            c = node % self.n_cameras
            return self.createIndex(row, column, 1 + g + n_nodes + c * len(self.strip_ids) + n)
        return QModelIndex()

    def parent(self, index: QModelIndex | None = None):  # noqa: D401 (Qt override)
        if index is None or not self.n_cameras:
            return super().parent(index)
        if not index.isValid() or index.internalId() == _TOP:
            return QModelIndex()
        iid, g = index.internalId(), self.n_groups
        n_nodes = self._nb * self.n_cameras
        if iid <= g:
            return self.createIndex(iid - 1, 0, _TOP)
        if iid <= g + n_nodes:
            return self.camera_node_index(iid - 1 - g)
        c, s = divmod(iid - 1 - g - n_nodes, len(self.strip_ids))
        return self.pair_index(c, s)

    def rowCount(self, parent: QModelIndex = _ROOT) -> int:  # noqa: N802
        if not self.n_cameras:
            return super().rowCount(parent)
        if not parent.isValid():
            return self.n_groups or self.n_cameras
        if parent.column() != 0:
            return 0
        kind, n = self._kind(parent)
        if kind == "block":
            return self.n_cameras
        if kind == "camera":
            return len(self._strips_of_node(n))
        if kind == "strip":
            return self._pair_fetched[self._pair_of_row(parent)]
        return 0

    def _pair_of_row(self, strip_row: QModelIndex) -> int:
        c = self._node_of_strip_row(strip_row) % self.n_cameras
        return c * len(self.strip_ids) + self._kind(strip_row)[1]

    def hasChildren(self, parent: QModelIndex = _ROOT) -> bool:  # noqa: N802
        if not self.camera_ids:  # (not the property: the layout asks for every row)
            return super().hasChildren(parent)
        if not parent.isValid():
            return self.rowCount() > 0
        if parent.column() != 0:
            return False
        kind, n = self._kind(parent)
        if kind == "block":
            return True
        if kind == "camera":
            return len(self._strips_of_node(n)) > 0
        if kind == "strip":
            return self.pair_members[self._pair_of_row(parent)].size > 0
        return False

    def canFetchMore(self, parent: QModelIndex) -> bool:  # noqa: N802
        if not self.n_cameras:
            return super().canFetchMore(parent)
        if not parent.isValid() or parent.column() != 0 or self._kind(parent)[0] != "strip":
            return False
        p = self._pair_of_row(parent)
        return self._pair_fetched[p] < self.pair_members[p].size

    def fetchMore(self, parent: QModelIndex) -> None:  # noqa: N802
        if not self.n_cameras:
            return super().fetchMore(parent)
        if self.canFetchMore(parent):
            p = self._pair_of_row(parent)
            self._fetch_pair(p, self._pair_fetched[p] + FETCH_BATCH)

    def _fetch_pair(self, p: int, upto: int) -> None:
        n0 = self._pair_fetched[p]
        n1 = min(self.pair_members[p].size, upto)
        if n1 > n0:
            c, s = divmod(p, len(self.strip_ids))
            self.beginInsertRows(self.pair_index(c, s), n0, n1 - 1)
            self._pair_fetched[p] = n1
            self.endInsertRows()

    def refresh(self, first_column: int = 0) -> None:
        if not self.n_cameras:
            return super().refresh(first_column)

        def changed(parent: QModelIndex, first: int = first_column) -> None:
            n = self.rowCount(parent)
            if n:
                self.dataChanged.emit(self.index(0, first, parent),
                                      self.index(n - 1, _LAST, parent))
        changed(_ROOT)
        for b in range(self.n_groups):
            changed(self.index(b, 0))
        for node in range(self._nb * self.n_cameras):
            changed(self.camera_node_index(node))
        n_s = len(self.strip_ids)
        for p, n in enumerate(self._pair_fetched):
            if n:  # image rows: from column 0 (the outlier icon)
                changed(self.pair_index(p // n_s, p % n_s), 0)

    # ---- images <-> indexes -----------------------------------------------------
    def strip_of(self, index: QModelIndex) -> int | None:
        if not self.n_cameras:
            return super().strip_of(index)
        if not index.isValid():
            return None
        kind, n = self._kind(index)
        if kind == "strip":
            return n
        return int(self.strip_index[n]) if kind == "image" else None

    def camera_of(self, index: QModelIndex) -> int | None:
        """The camera (index into :attr:`camera_ids`) of a camera, strip or image row."""
        if not self.n_cameras or not index.isValid():
            return None
        kind, n = self._kind(index)
        if kind == "camera":
            return n % self.n_cameras
        if kind == "strip":
            return self._node_of_strip_row(index) % self.n_cameras
        return int(self.camera_index[n]) if kind == "image" else None

    def index_of_image(self, i: int, column: int = 0) -> QModelIndex:
        if not self.n_cameras:
            return super().index_of_image(i, column)
        if not 0 <= i < self.strip_index.size or self.strip_index[i] < 0 \
                or self.camera_index[i] < 0:
            return QModelIndex()
        s, c, r = int(self.strip_index[i]), int(self.camera_index[i]), int(self.pair_row[i])
        self._fetch_pair(c * len(self.strip_ids) + s, r + 1)
        return self.index(r, column, self.pair_index(c, s))

    # ---- switches ---------------------------------------------------------------
    def camera_enabled(self, c: int) -> bool:
        cams = self.project.data.get("cameras") if self.project is not None else None
        for cam in cams or []:
            if isinstance(cam, dict) and cam.get("id") == self.camera_ids[c]:
                return cam.get("enabled", True) is not False
        return True

    def set_camera_enabled(self, c: int, enabled: bool) -> bool:
        """Switch camera ``c`` on or off (``edited("camera", id)``); True when it changed."""
        if self.project is None or not self.project.set_camera_enabled(self.camera_ids[c],
                                                                       enabled):
            return False
        self.refresh()
        self.edited.emit("camera", self.camera_ids[c])
        return True

    def set_strip_enabled(self, s: int, enabled: bool) -> bool:
        if not self.n_cameras:
            return super().set_strip_enabled(s, enabled)
        if self.project is None or not self.project.set_strip_enabled(self.strip_ids[s], enabled):
            return False
        self.refresh()  # the strip's row under every camera, and the block rows
        self.edited.emit("strip", self.strip_ids[s])
        return True

    def set_block_enabled(self, b: int, enabled: bool) -> bool:
        if not self.n_cameras:
            return super().set_block_enabled(b, enabled)
        if self.project is None:
            return False
        changed = False
        for s in self.block_strips[b]:
            changed |= self.project.set_strip_enabled(self.strip_ids[int(s)], enabled)
        if changed:
            self.refresh()
            self.edited.emit("block", self.block_ids[b])
        return changed

    # ---- data -----------------------------------------------------------------------
    def flags(self, index: QModelIndex):
        if not self.camera_ids or not index.isValid():
            return super().flags(index)
        check = index.column() == 0 and self.project is not None
        if index.internalId() <= self.n_groups + self._nb * self.n_cameras:  # not an image
            return _FLAGS_CHECK if check else _FLAGS
        return _FLAGS_LEAF_CHECK if check else _FLAGS_LEAF

    def _set_checked(self, kind: str, n: int, checked: bool) -> bool:
        if kind == "camera":  # (the base's setData, with the camera rows)
            return self.set_camera_enabled(n % self.n_cameras, checked)
        return super()._set_checked(kind, n, checked)

    def camera_result(self, c: int):
        """The result's :class:`~dgcalib_gui.core.rig.CameraResult` of camera ``c``, or None."""
        if self.result is None or not self.result.cameras:
            return None
        cid = self.camera_ids[c]
        return next((r for r in self.result.cameras if r.id == cid), None)

    def _cell(self, index: QModelIndex, role: int):
        if not self.n_cameras:
            return super()._cell(index, role)
        kind, n = self._kind(index)
        if kind == "camera":
            return self._camera_data(n, index.column(), role)
        if kind == "strip":
            c = self._node_of_strip_row(index) % self.n_cameras
            return self._camera_strip_data(c, n, index.column(), role)
        if kind == "image" and role == Role.ToolTipRole:
            return (f"camera {self.camera_ids[int(self.camera_index[n])]}: "
                    + self._image_tooltip(n))
        return super()._cell(index, role)

    def _camera_data(self, node: int, col: int, role: int):
        b, c = divmod(node, self.n_cameras)
        res = self.camera_result(c)
        if role == Role.DisplayRole:
            if col == 0:
                return f"Camera {self.camera_ids[c]}"
            if col == 1:
                n = int(self.node_counts[node])
                if res is None:
                    return str(n)
                if self.n_groups:  # the head's estimate in this block
                    blk = next((x for x in res.blocks if x.id == self.block_ids[b]), None)
                    return f"{blk.n_used}/{n}" if blk is not None else str(n)
                return f"{res.n_used}/{n}"
            if col >= 3 and res is not None:
                angles = res.angles_rad
                if self.n_groups:
                    blk = next((x for x in res.blocks if x.id == self.block_ids[b]), None)
                    angles = blk.angles_rad if blk is not None else np.full(3, np.nan)
                return _fmt(math.degrees(angles[col - 3]))
            return None
        if role == Role.CheckStateRole and col == 0 and self.project is not None:
            return Qt.CheckState.Checked if self.camera_enabled(c) else Qt.CheckState.Unchecked
        if role == Role.TextAlignmentRole and col >= 1:
            return _RIGHT
        if role == Role.ToolTipRole:
            return self._camera_tooltip(c)
        return None

    def _camera_tooltip(self, c: int) -> str:
        res = self.camera_result(c)
        n = int(np.count_nonzero(self.camera_index == c))
        lines = [f"Camera {self.camera_ids[c]}: {n} images"]
        if not self.camera_enabled(c):
            lines.append("switched off: not in the shared system estimate")
        if res is not None:
            lines.append(f"{res.n_used} used, {res.n_outliers} outliers")
            lines += angle_lines(res)
            lines += list(res.notes)
        lines.append(CAMERA_SWITCH)
        return "\n".join(lines)

    def _camera_strip_data(self, c: int, s: int, col: int, role: int):
        res = self.camera_result(c)
        st = res.strips[s] if res is not None and s < len(res.strips) else None
        if role == Role.DisplayRole:
            if col == 0:
                return f"Strip {self.strip_label(s)}"
            if col == 1:
                n = int(self.pair_members.counts[c * len(self.strip_ids) + s])
                if not self.strip_enabled(s):
                    return f"{n} off"  # (as the strip's row without a camera level)
                return f"{st.n_used}/{n}" if st is not None else str(n)
            if col >= 3:
                return _fmt(math.degrees(st.angles_rad[col - 3])) if st is not None else None
            return self._strip_data(s, col, role)
        if role == Role.DecorationRole and col == 0:
            return strip_icon(s)
        if role == Role.ToolTipRole:
            lines = [f"Strip {self.strip_ids[s]}, camera {self.camera_ids[c]}: "
                     f"{int(self.pair_members.counts[c * len(self.strip_ids) + s])} images"]
            if not self.strip_enabled(s):
                lines.append("disabled: not in the estimates")
            if st is not None:
                lines.append(f"{st.n_used} used by this head")
                lines += angle_lines(st)
            lines.append(STRIP_UNDER_CAMERA)
            return "\n".join(lines)
        return self._strip_data(s, col, role)


class CameraTreeModel(CameraTreeMixin, ProjectTreeModel):
    """The project tree with a camera level for a rig (today's tree otherwise)."""

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self._init_cameras()
