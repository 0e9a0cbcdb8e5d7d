"""The project tree (like QGIS's layers panel): strips, and their images on demand.

:class:`ProjectTreeModel` is a thin adapter over numpy arrays: no Python object
per image. Strips are the top-level rows; an image row is created only when
the view asks for it (``canFetchMore`` / ``fetchMore`` in batches), so a
100,000-image project opens at once. A project of several blocks has one more
level: blocks on top, their strips under them (shown without the block
prefix of their ids, ``"1:5000/3"`` is "Strip 3" under "Block 1:5000").

Internal ids: 0 for a top-level row (a block, or a strip when there are no
block groups), ``1 + b`` for a strip row under block ``b``, and
``1 + G + s`` for an image row of strip ``s`` (``G`` block groups, 0 or >= 2).

The check-state role writes straight onto the
:class:`~dgcalib_gui.io.project.Project` (napari style) and the model announces
the edit with :attr:`ProjectTreeModel.edited`.
"""

from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QAbstractItemModel, QModelIndex, QObject, Qt, Signal

from ..core.calibration import CalibrationResult
from ..core.strips import compass, flight_direction_deg, mean_heading_deg
from ..io.project import Project
from .colors import excluded_icon, forced_icon, outlier_icon, strip_icon

COLUMNS = ("Strip / image", "Images", "Dir", "ex [°]", "ey [°]", "ez [°]")
FETCH_BATCH = 1000
#: An image's status (the "Images" column) in full, for its tooltip.
STATUS_TIPS = {
    "used": "used in its strip's estimate",
    "included": "used: forced in (images.include)",
    "outlier": "outlier: flagged by the rule, not used",
    "forced in": "outlier, forced in (images.include): used",
    "excluded": "excluded (images.exclude): not used",
    "strip off": "its strip is off (strips.disabled): not in the block estimate",
}
_ROOT = QModelIndex()
_TOP = 0  # internalId of a strip row; an image row of strip s has s + 1

Role = Qt.ItemDataRole
# the flags and alignment as constants: a Qt flag ``|`` costs microseconds in Python,
# and the view asks for them on every row when it lays out (1000 strips: 2000 calls)
_NO_FLAGS = Qt.ItemFlag.NoItemFlags
_FLAGS = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
_FLAGS_CHECK = _FLAGS | Qt.ItemFlag.ItemIsUserCheckable
_FLAGS_LEAF = _FLAGS | Qt.ItemFlag.ItemNeverHasChildren
_FLAGS_LEAF_CHECK = _FLAGS_CHECK | Qt.ItemFlag.ItemNeverHasChildren
_RIGHT = int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
_N_COLUMNS = len(COLUMNS)
#: A result changes no column 0 of a block, camera or strip row (the name, the check
#: box, the colour): its ``dataChanged`` starts at column 1. (From column 0, a tree view
#: asks ``hasChildren`` and ``flags`` of every row again: 1000 strips, 8 ms.)
RESULT_FIRST_COLUMN = 1
#: The roles the tree's rows answer; any other is None at once. (A view asks about
#: seven roles of every cell it paints: 40 rows of 6 columns, some 1700 calls.)
PAINT_ROLES = tuple(int(r.value) for r in (
    Role.DisplayRole, Role.CheckStateRole, Role.DecorationRole, Role.TextAlignmentRole))
DATA_ROLES = frozenset((*PAINT_ROLES, int(Role.ToolTipRole.value)))


def _is_checked(value) -> bool:
    return int(getattr(value, "value", value)) == Qt.CheckState.Checked.value


def _fmt(x: float, digits: int = 6) -> str:
    return f"{x:.{digits}f}" if math.isfinite(x) else "–"


def angle_lines(estimate) -> list[str]:
    """``ex = ... ± ...°`` lines (a tooltip's) of an estimate with ``angles_rad`` and
    ``sigma_rad``."""
    a, sg = np.degrees(estimate.angles_rad), np.degrees(estimate.sigma_rad)
    return [f"{name} = {_fmt(a[k])} ± {_fmt(sg[k])}°"
            for k, name in enumerate(("ex", "ey", "ez"))]


class _Members:
    """The images of each strip, in flight order: ``members[s]`` is a view of one array.

    (``np.split`` into one array per strip took 5 ms for 1000 strips.)
    """

    def __init__(self, order: np.ndarray, counts: np.ndarray) -> None:
        self.order = order
        self.counts = counts
        self.starts = np.r_[0, np.cumsum(counts)]

    def __len__(self) -> int:
        return self.counts.size

    def __getitem__(self, s: int) -> np.ndarray:
        return self.order[self.starts[s]:self.starts[s + 1]]

    def __iter__(self):
        return (self[s] for s in range(len(self)))


class ProjectTreeModel(QAbstractItemModel):
    """Strips with checkboxes; images (lazily) with their include/exclude checkbox.

    Signals
    -------
    edited(kind, id)
        ``kind`` is ``"strip"`` or ``"image"``; the project was changed.
    """

    edited = Signal(str, str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.project: Project | None = None
        self.result: CalibrationResult | None = None
        self.image_id = np.zeros(0, dtype=str)
        self.time_s = np.zeros(0)
        self.strip_ids: list[str] = []
        self.strip_index = np.zeros(0, np.intp)
        self.members = _Members(np.zeros(0, np.intp), np.zeros(0, np.intp))
        self.row_in_strip = np.zeros(0, np.intp)
        self.heading_deg = np.zeros(0)
        self._fetched: list[int] = []
        self.block_ids: list[str] = []         # of the groups (empty: no block level)
        self.block_strips: list[np.ndarray] = []
        self.block_of_strip = np.zeros(0, np.intp)
        self.strip_row = np.zeros(0, np.intp)  # row of a strip under its parent
        # the values shown, by (internalId, row, column, role): a paint after a new
        # result asks each visible cell for 4 roles (the view's prefetch_visible asks
        # them first, in the step that shows the result); a signalled change forgets all
        self._cells: dict[tuple[int, int, int, int], object] = {}
        for signal in (self.dataChanged, self.modelReset, self.layoutChanged,
                       self.rowsInserted, self.rowsRemoved):
            signal.connect(self._forget_cells)

    # ---- filling ------------------------------------------------------------
    def set_layout(self, project: Project | None, image_id: np.ndarray, time_s: np.ndarray,
                   heading_rad: np.ndarray, strip_ids: list[str],
                   strip_index: np.ndarray, block: np.ndarray | None = None) -> None:
        """Replace the whole tree (a project was opened or its strips changed).

        ``block`` (N,) the block id of each image: with two or more blocks the
        strips are grouped under their block.
        """
        self.beginResetModel()
        self.project = project
        self.result = None
        self.image_id = np.asarray(image_id).astype(str)
        self.time_s = np.asarray(time_s, dtype=float)
        self.strip_ids = list(strip_ids)
        self.strip_index = np.asarray(strip_index, dtype=np.intp)
        n_strips = len(self.strip_ids)
        t = np.where(np.isfinite(self.time_s), self.time_s, np.arange(self.time_s.size))
        order = np.lexsort((np.arange(t.size), t, self.strip_index))
        order = order[self.strip_index[order] >= 0]
        counts = np.bincount(self.strip_index[order], minlength=n_strips)[:n_strips]
        self.members = _Members(order, counts)
        self.row_in_strip = np.full(self.image_id.size, -1, np.intp)
        self.row_in_strip[order] = np.arange(order.size) - np.repeat(self.members.starts[:-1],
                                                                     counts)
        ok = self.strip_index >= 0
        self.heading_deg = (mean_heading_deg(np.asarray(heading_rad)[ok], self.strip_index[ok],
                                             max(n_strips, 1)) if n_strips else np.zeros(0))
        self._fetched = [0] * n_strips
        self._group(block)
        self.endResetModel()

    def _group(self, block: np.ndarray | None) -> None:
        n_strips = len(self.strip_ids)
        self.block_ids, self.block_strips = [], []
        self.block_of_strip = np.zeros(n_strips, np.intp)
        self.strip_row = np.arange(n_strips)
        if block is None or n_strips == 0:
            return
        block = np.asarray(block).astype(str)
        m = self.members  # the block of each strip's first image ("" for an empty strip)
        first = [""] * n_strips
        if m.order.size:
            first_image = m.order[np.minimum(m.starts[:-1], m.order.size - 1)]
            first = np.where(m.counts > 0, block[first_image], "").tolist()
        ids = list(dict.fromkeys(b for b in first if b))
        if len(ids) < 2:
            return
        position = {b: k for k, b in enumerate(ids)}
        self.block_ids = ids
        self.block_of_strip = np.array([position.get(b, 0) for b in first], np.intp)
        self.block_strips = [np.flatnonzero(self.block_of_strip == k) for k in range(len(ids))]
        for strips_of_block in self.block_strips:
            self.strip_row[strips_of_block] = np.arange(strips_of_block.size)

    @property
    def n_groups(self) -> int:
        return len(self.block_ids)

    def _kind(self, index: QModelIndex) -> tuple[str, int]:
        """``("block", b)``, ``("strip", s)`` or ``("image", i)`` of a valid index."""
        iid, g = index.internalId(), self.n_groups
        if iid == _TOP:
            return ("block", index.row()) if g else ("strip", index.row())
        if iid <= g:
            return "strip", int(self.block_strips[iid - 1][index.row()])
        return "image", int(self.members[iid - 1 - g][index.row()])

    def strip_index_of(self, s: int, column: int = 0) -> QModelIndex:
        """The index of strip ``s`` (under its block when there are groups)."""
        if self.n_groups:
            return self.index(int(self.strip_row[s]), column,
                              self.index(int(self.block_of_strip[s]), 0))
        return self.index(s, column)

    def set_result(self, result: CalibrationResult) -> None:
        """New numbers for the same images: update in place (reset if the strips differ)."""
        same = ([s.id for s in result.strips] == self.strip_ids
                and result.image_id.shape == self.image_id.shape
                and np.array_equal(result.strip_index, self.strip_index))
        if not same:
            self.set_layout(self.project, result.image_id, result.time_s,
                            np.zeros(result.image_id.size), [s.id for s in result.strips],
                            result.strip_index, result.block)
            self.heading_deg = np.array([s.heading_deg for s in result.strips])
        self.result = result
        self.refresh(RESULT_FIRST_COLUMN)

    def refresh(self, first_column: int = 0) -> None:
        """Tell the views that every shown value may have changed.

        ``first_column`` (:data:`RESULT_FIRST_COLUMN` after a new result): the first
        column that changed in the block, camera and strip rows; an image row always
        from column 0 (its outlier icon).
        """
        last = len(COLUMNS) - 1
        top = self.rowCount()
        if top:
            self.dataChanged.emit(self.index(0, first_column), self.index(top - 1, last))
        for b in range(self.n_groups):
            parent = self.index(b, 0)
            n = self.rowCount(parent)
            if n:
                self.dataChanged.emit(self.index(0, first_column, parent),
                                      self.index(n - 1, last, parent))
        for s, n in enumerate(self._fetched):
            if n:
                parent = self.strip_index_of(s)
                self.dataChanged.emit(self.index(0, 0, parent), self.index(n - 1, last, parent))

    def clear(self) -> None:
        self.set_layout(None, np.zeros(0, str), np.zeros(0), np.zeros(0), [],
                        np.zeros(0, np.intp))

    # ---- structure ----------------------------------------------------------
    def index(self, row: int, column: int, parent: QModelIndex = _ROOT) -> QModelIndex:
        if row < 0 or not 0 <= column < _N_COLUMNS:
            return QModelIndex()
        if not parent.isValid():  # the view asks this for every top row when it lays out
            if row >= (self.n_groups or len(self.strip_ids)):
                return QModelIndex()
            return self.createIndex(row, column, _TOP)
        if row >= self.rowCount(parent):
            return QModelIndex()
        kind, n = self._kind(parent)
        if kind == "block":
            return self.createIndex(row, column, 1 + n)
        if kind == "strip":
            return self.createIndex(row, column, 1 + self.n_groups + n)
        return QModelIndex()

    def parent(self, index: QModelIndex | None = None):  # noqa: D401 (Qt override)
        if index is None:
            return QObject.parent(self)
        if not index.isValid() or index.internalId() == _TOP:
            return QModelIndex()
        iid, g = index.internalId(), self.n_groups
        if iid <= g:
            return self.createIndex(iid - 1, 0, _TOP)
        s = iid - 1 - g
        if g:
            return self.createIndex(int(self.strip_row[s]), 0, 1 + int(self.block_of_strip[s]))
        return self.createIndex(s, 0, _TOP)

    def rowCount(self, parent: QModelIndex = _ROOT) -> int:
        if not parent.isValid():
            return self.n_groups or len(self.strip_ids)
        if parent.column() != 0:
            return 0
        kind, n = self._kind(parent)
        if kind == "block":
            return int(self.block_strips[n].size)
        if kind == "strip":
            return self._fetched[n]
        return 0

    def columnCount(self, parent: QModelIndex = _ROOT) -> int:
        return len(COLUMNS)

    def hasChildren(self, parent: QModelIndex = _ROOT) -> bool:
        if not parent.isValid():
            return bool(self.strip_ids)
        if parent.column() != 0:
            return False
        if parent.internalId() == _TOP and not self.block_ids:  # a strip at the top: the
            return bool(self.members.counts[parent.row()])      # tree's layout asks each
        kind, n = self._kind(parent)
        if kind == "block":
            return self.block_strips[n].size > 0
        if kind == "strip":
            return self.members[n].size > 0
        return False

    def canFetchMore(self, parent: QModelIndex) -> bool:
        if not parent.isValid() or parent.column() != 0:
            return False
        kind, s = self._kind(parent)
        return kind == "strip" and self._fetched[s] < self.members[s].size

    def fetchMore(self, parent: QModelIndex) -> None:
        if self.canFetchMore(parent):
            s = self._kind(parent)[1]
            self._fetch(s, self._fetched[s] + FETCH_BATCH)

    def _fetch(self, s: int, upto: int) -> None:
        n0 = self._fetched[s]
        n1 = min(self.members[s].size, upto)
        if n1 > n0:
            self.beginInsertRows(self.strip_index_of(s), n0, n1 - 1)
            self._fetched[s] = n1
            self.endInsertRows()

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = Role.DisplayRole):
        if orientation == Qt.Orientation.Horizontal and role == Role.DisplayRole:
            return COLUMNS[section]
        return None

    # ---- mapping images <-> indexes -----------------------------------------
    def image_of(self, index: QModelIndex) -> int | None:
        """Image number (row of the observations) of an index, None for a strip."""
        if not index.isValid():
            return None
        kind, n = self._kind(index)
        return n if kind == "image" else None

    def strip_of(self, index: QModelIndex) -> int | None:
        if not index.isValid():
            return None
        kind, n = self._kind(index)
        if kind == "block":
            return None
        return n if kind == "strip" else index.internalId() - 1 - self.n_groups

    def index_of_image(self, i: int, column: int = 0) -> QModelIndex:
        """The index of image ``i``, fetching its strip's rows as far as needed."""
        if not 0 <= i < self.strip_index.size or self.strip_index[i] < 0:
            return QModelIndex()
        s, r = int(self.strip_index[i]), int(self.row_in_strip[i])
        self._fetch(s, r + 1)
        return self.index(r, column, self.strip_index_of(s))

    # ---- image state ----------------------------------------------------------
    def is_outlier(self, i: int) -> bool:
        return self.result is not None and bool(self.result.outlier[i])

    def image_checked(self, i: int) -> bool:
        """In its strip's estimate: not excluded, and not an outlier unless forced in."""
        override = self.project.image_override(self.image_id[i]) if self.project else None
        if override == "exclude":
            return False
        return override == "include" or not self.is_outlier(i)

    def strip_enabled(self, s: int) -> bool:
        if self.project is None:
            return True
        return self.strip_ids[s] not in {str(x) for x in self.project.strips["disabled"]}

    def set_image_checked(self, i: int, checked: bool) -> bool:
        """Write the include/exclude override for image ``i``; True when it changed."""
        if self.project is None:
            return False
        if checked:
            override = "include" if self.is_outlier(i) else None
        else:
            override = "exclude"
        changed = self.project.set_image_override(self.image_id[i], override)
        if changed:
            index = self.index_of_image(i)
            self.dataChanged.emit(index, index.siblingAtColumn(len(COLUMNS) - 1))
            self.edited.emit("image", self.image_id[i])
        return changed

    def toggle_image(self, i: int) -> bool:
        return self.set_image_checked(i, not self.image_checked(i))

    def set_strip_enabled(self, s: int, enabled: bool) -> bool:
        if self.project is None or not self.project.set_strip_enabled(self.strip_ids[s], enabled):
            return False
        index = self.strip_index_of(s)
        self.dataChanged.emit(index, index.siblingAtColumn(len(COLUMNS) - 1))
        if self.n_groups:
            block = self.index(int(self.block_of_strip[s]), 0)
            self.dataChanged.emit(block, block)
        self.edited.emit("strip", self.strip_ids[s])
        return True

    def set_block_enabled(self, b: int, enabled: bool) -> bool:
        """Switch every strip of block group ``b`` on or off (one ``edited`` signal)."""
        if self.project is None:
            return False
        changed = False
        for s in self.block_strips[b]:
            changed |= self.project.set_strip_enabled(self.strip_ids[int(s)], enabled)
        if changed:
            last = len(COLUMNS) - 1
            block = self.index(b, 0)
            self.dataChanged.emit(block, block.siblingAtColumn(last))
            n = self.block_strips[b].size
            self.dataChanged.emit(self.index(0, 0, block), self.index(n - 1, last, block))
            self.edited.emit("block", self.block_ids[b])
        return changed

    def _block_check(self, b: int) -> Qt.CheckState:
        on = [self.strip_enabled(int(s)) for s in self.block_strips[b]]
        if all(on):
            return Qt.CheckState.Checked
        return Qt.CheckState.Unchecked if not any(on) else Qt.CheckState.PartiallyChecked

    # ---- data ---------------------------------------------------------------
    def flags(self, index: QModelIndex) -> Qt.ItemFlag:
        if not index.isValid():
            return _NO_FLAGS
        check = index.column() == 0 and self.project is not None
        if index.internalId() <= self.n_groups:  # a block or a strip
            return _FLAGS_CHECK if check else _FLAGS
        return _FLAGS_LEAF_CHECK if check else _FLAGS_LEAF

    def setData(self, index: QModelIndex, value, role: int = Role.EditRole) -> bool:
        if not index.isValid() or role != Role.CheckStateRole or index.column() != 0:
            return False
        kind, n = self._kind(index)
        return self._set_checked(kind, n, _is_checked(value))

    def _set_checked(self, kind: str, n: int, checked: bool) -> bool:
        """A checkbox of row kind ``kind`` (:meth:`_kind`) number ``n`` set to ``checked``."""
        if kind == "block":
            return self.set_block_enabled(n, checked)
        if kind == "strip":
            return self.set_strip_enabled(n, checked)
        return self.set_image_checked(n, checked)

    def data(self, index: QModelIndex, role: int = Role.DisplayRole):
        """A cell's value, kept until the model signals a change (tooltips: asked anew)."""
        if role not in DATA_ROLES or not index.isValid():
            return None
        if role == Role.ToolTipRole:
            return self._cell(index, role)
        key = (index.internalId(), index.row(), index.column(), role)
        cells = self._cells
        if key in cells:
            return cells[key]
        value = cells[key] = self._cell(index, role)
        return value

    def _forget_cells(self, *args) -> None:
        self._cells.clear()

    def _cell(self, index: QModelIndex, role: int):
        """The value of a valid ``index`` for one of :data:`DATA_ROLES`."""
        kind, n = self._kind(index)
        if kind == "block":
            return self._block_data(n, index.column(), role)
        if kind == "strip":
            return self._strip_data(n, index.column(), role)
        return self._image_data(n, index.column(), role)

    def _block_result(self, b: int):
        if self.result is None:
            return None
        return next((r for r in self.result.blocks if r.id == self.block_ids[b]), None)

    def _block_data(self, b: int, col: int, role: int):
        res = self._block_result(b)
        if role == Role.DisplayRole:
            if col == 0:
                return f"Block {self.block_ids[b]}"
            if col == 1:
                n = int(sum(self.members[int(s)].size for s in self.block_strips[b]))
                return f"{res.n_used}/{n}" if res is not None else str(n)
            if col >= 3 and res is not None:
                return _fmt(math.degrees(res.angles_rad[col - 3]))
            return None
        if role == Role.CheckStateRole and col == 0 and self.project is not None:
            return self._block_check(b)
        if role == Role.TextAlignmentRole and col >= 1:
            return _RIGHT
        if role == Role.ToolTipRole:
            lines = [f"Block {self.block_ids[b]}: {self.block_strips[b].size} strips"]
            if res is not None:
                lines += angle_lines(res)
                if res.mean_height_above_ground_m is not None:
                    lines.append(f"mean height above ground {res.mean_height_above_ground_m:.0f} m")
            return "\n".join(lines)
        return None

    def strip_label(self, s: int) -> str:
        """The strip's id as shown: without its block prefix under a block row."""
        sid = self.strip_ids[s]
        if self.n_groups:
            prefix = self.block_ids[int(self.block_of_strip[s])] + "/"
            if sid.startswith(prefix):
                return sid[len(prefix):]
        return sid

    def _strip_data(self, s: int, col: int, role: int):
        res = self.result.strips[s] if self.result is not None else None
        if role == Role.DisplayRole:
            if col == 0:
                return f"Strip {self.strip_label(s)}"
            if col == 1:
                n = self.members[s].size
                if not self.strip_enabled(s):
                    return f"{n} off"  # none of them in the block estimate
                return f"{res.n_used}/{n}" if res is not None else str(n)
            if col == 2:
                return compass(self._direction_deg(s)) if self.heading_deg.size else ""
            if col >= 3 and res is not None:
                return _fmt(math.degrees(res.angles_rad[col - 3]))
            return None
        if role == Role.CheckStateRole and col == 0 and self.project is not None:
            return Qt.CheckState.Checked if self.strip_enabled(s) else Qt.CheckState.Unchecked
        if role == Role.DecorationRole and col == 0:
            return strip_icon(s)
        if role == Role.TextAlignmentRole and col >= 1:
            return _RIGHT
        if role == Role.ToolTipRole:
            return self._strip_tooltip(s)
        return None

    def _direction_deg(self, s: int) -> float:
        """The strip's direction of flight: its track once calibrated, else its heading
        (a drone flying its lines at one heading: the track)."""
        h = float(self.heading_deg[s])
        if self.result is not None and s < len(self.result.strips):
            return flight_direction_deg(self.result.strips[s].track_rad, h)
        return h

    def _strip_tooltip(self, s: int) -> str:
        n = self.members[s].size
        lines = [f"Strip {self.strip_ids[s]}: {n} images"]
        if self.heading_deg.size:
            h = float(self.heading_deg[s])
            d = self._direction_deg(s)
            lines[0] += f", heading {h:.1f}°, flown {compass(d)}"
        if not self.strip_enabled(s):
            lines.append("disabled: not in the block estimate")
        if self.result is not None:
            st = self.result.strips[s]
            lines.append(f"{st.n_used} used in its own estimate" + (
                "" if self.strip_enabled(s) else ", none in the block estimate"))
            lines += angle_lines(st)
            pc = st.pc_mean_m
            lines.append(f"sx, sy, sz = {_fmt(pc[0], 3)}, {_fmt(pc[1], 3)}, {_fmt(pc[2], 3)} m")
        return "\n".join(lines)

    def _image_status(self, i: int) -> str:
        """A word that fits the column (:data:`STATUS_TIPS` says it in full)."""
        override = self.project.image_override(self.image_id[i]) if self.project else None
        if override == "exclude":
            return "excluded"
        s = int(self.strip_index[i])
        if s >= 0 and not self.strip_enabled(s):
            return "strip off"
        if self.is_outlier(i):
            return "forced in" if override == "include" else "outlier"
        return "included" if override == "include" else "used"

    def _image_data(self, i: int, col: int, role: int):
        if role == Role.DisplayRole:
            if col == 0:
                return str(self.image_id[i])
            if col == 1:
                return self._image_status(i)
            if col >= 3 and self.result is not None:
                return _fmt(math.degrees(self.result.angles_rad[i, col - 3]))
            return None
        if role == Role.CheckStateRole and col == 0 and self.project is not None:
            return Qt.CheckState.Checked if self.image_checked(i) else Qt.CheckState.Unchecked
        if role == Role.DecorationRole and col == 0:
            override = self.project.image_override(self.image_id[i]) if self.project else None
            if override == "exclude":
                return excluded_icon()
            if self.is_outlier(i):
                return forced_icon() if override == "include" else outlier_icon()
            return None
        if role == Role.TextAlignmentRole and col >= 3:
            return _RIGHT
        if role == Role.ToolTipRole:
            return self._image_tooltip(i)
        return None

    def _image_tooltip(self, i: int) -> str:
        s = int(self.strip_index[i])
        lines = [f"Image {self.image_id[i]} (strip {self.strip_ids[s]})"]
        if math.isfinite(self.time_s[i]):
            lines.append(f"time {self.time_s[i]:.3f} s")
        lines.append(STATUS_TIPS[self._image_status(i)])
        if self.result is not None:
            a = np.degrees(self.result.angles_rad[i])
            d = self.result.pc_residual_m[i]
            lines.append(f"ex, ey, ez = {_fmt(a[0])}, {_fmt(a[1])}, {_fmt(a[2])}°")
            lines.append(f"dE, dN, dU = {_fmt(d[0], 3)}, {_fmt(d[1], 3)}, {_fmt(d[2], 3)} m")
        return "\n".join(lines)
