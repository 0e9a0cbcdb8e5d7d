"""Context menus of the plots' points, the project tree and the strip table.

Each menu is built by a function (:func:`image_menu`, :func:`strip_menu`,
:func:`block_menu`, :func:`tree_menu`, :func:`strip_table_menu`) that returns
the ``QMenu`` without showing it, so tests trigger its actions; the window pops
it up (:func:`install_context_menus`). Every action that edits the project is
one undoable command (:mod:`.undo`); the actions have object names
(``image_exclude``, ``strip_only``, ...) besides their texts.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import QModelIndex, QPoint, Qt
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QApplication, QMenu, QWidget

from . import plot_select

if TYPE_CHECKING:
    from .main_window import MainWindow


def _add(menu: QMenu, name: str, text: str, slot, enabled: bool = True,
         tip: str = "") -> QAction:
    action = menu.addAction(text)
    action.setObjectName(name)
    action.setEnabled(enabled)
    if tip:
        action.setToolTip(tip)
        action.setStatusTip(tip)
    action.triggered.connect(lambda _=False: slot())
    return action


def _menu(parent: QWidget | None) -> QMenu:
    menu = QMenu(parent)
    menu.setToolTipsVisible(True)
    menu.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
    return menu


def find_action(menu: QMenu, name: str) -> QAction:
    """The action of ``menu`` with object name (or text) ``name``."""
    for action in menu.actions():
        if name in (action.objectName(), action.text()):
            return action
    raise KeyError(name)


# ---- images --------------------------------------------------------------------------
def show_in_tree(window: MainWindow, i: int) -> None:
    """Select image ``i`` in the tree and bring the tree forward."""
    window.select_image(i)
    window.tree_dock.show()
    window.tree_dock.raise_()
    window.tree.setFocus()


def image_menu(window: MainWindow, i: int, parent: QWidget | None = None,
               tree_entry: bool = True) -> QMenu:
    """Exclude image, Force in, Reset to rule, Show in tree, Copy id (image ``i``)."""
    model, undo = window.tree_model, window.undo
    iid = str(model.image_id[i])
    override = window.project.image_override(iid) if window.project is not None else None
    menu = _menu(parent)
    menu.addSection(f"Image {iid}")
    _add(menu, "image_exclude", "Exclude image", lambda: undo.set_images([i], "exclude"),
         override != "exclude", "Leave the image out of every estimate (images.exclude)")
    _add(menu, "image_force_in", "Force in", lambda: undo.set_images([i], "include"),
         override != "include",
         "Keep the image in its strip's estimate even when the rule rejects it "
         "(images.include)")
    _add(menu, "image_reset", "Reset to rule", lambda: undo.set_images([i], "reset"),
         override is not None, "No override: the outlier rule decides")
    menu.addSeparator()
    if tree_entry:
        _add(menu, "image_show_in_tree", "Show in tree", lambda: show_in_tree(window, i))
    _add(menu, "image_copy_id", "Copy id", lambda: QApplication.clipboard().setText(iid),
         tip=f"Copy {iid} to the clipboard")
    return menu


# ---- strips and blocks ---------------------------------------------------------------
def _strips_of_group(window: MainWindow, s: int) -> np.ndarray:
    """The strips of strip ``s``'s block group (every strip without groups)."""
    model = window.tree_model
    if model.n_groups:
        return model.block_strips[int(model.block_of_strip[s])]
    return np.arange(len(model.strip_ids))


def strip_outliers(window: MainWindow, s: int) -> np.ndarray:
    """The images of strip ``s`` the rule rejects and no override keeps in or out."""
    model, project = window.tree_model, window.project
    if model.result is None or project is None:
        return np.zeros(0, np.intp)
    members = model.members[s]
    flagged = members[model.result.outlier[members]]
    images = project.images
    overridden = {str(v) for v in images["exclude"]} | {str(v) for v in images["include"]}
    return np.array([i for i in flagged if str(model.image_id[i]) not in overridden],
                    dtype=np.intp)


def _toggle_expanded(window: MainWindow, index: QModelIndex) -> None:
    window.tree.setExpanded(index, not window.tree.isExpanded(index))


def strip_menu(window: MainWindow, s: int, parent: QWidget | None = None,
               tree_entry: bool = False) -> QMenu:
    """Enable/Disable strip, Only this strip, Exclude outliers of this strip, Expand."""
    model, undo = window.tree_model, window.undo
    sid = model.strip_ids[s]
    on = model.strip_enabled(s)
    group = _strips_of_group(window, s)
    menu = _menu(parent)
    menu.addSection(f"Strip {sid}")
    _add(menu, "strip_toggle", f"{'Disable' if on else 'Enable'} strip",
         lambda: model.set_strip_enabled(s, not on),
         tip="In or out of the block estimate (strips.disabled)")
    only = {int(t): int(t) == s for t in group}
    _add(menu, "strip_only", "Only this strip" + (" of its block" if model.n_groups else ""),
         lambda: undo.set_strips(only, f"Only strip {sid}"),
         any(model.strip_enabled(t) != v for t, v in only.items()),
         "Disable every other strip" + (" of its block" if model.n_groups else ""))
    outliers = strip_outliers(window, s)
    _add(menu, "strip_exclude_outliers", f"Exclude outliers of this strip ({outliers.size})",
         lambda: undo.set_images(outliers, "exclude",
                                 f"Exclude {_count(outliers.size, 'outlier')} of strip {sid}"),
         outliers.size > 0,
         "Exclude the images the rule rejects (not those forced in): they stay out "
         "whatever the rule says later")
    menu.addSeparator()
    index = model.strip_index_of(s)
    _add(menu, "strip_expand", "Collapse" if window.tree.isExpanded(index) else "Expand",
         lambda: _toggle_expanded(window, index), model.members[s].size > 0)
    if tree_entry:
        _add(menu, "strip_show_in_tree", "Show in tree", lambda: _show_strip(window, s))
    return menu


def _show_strip(window: MainWindow, s: int) -> None:
    from PySide6.QtCore import QItemSelectionModel

    index = window.tree_model.strip_index_of(s)
    window.tree.expand(index.parent())
    window.tree.selectionModel().setCurrentIndex(
        index, QItemSelectionModel.SelectionFlag.ClearAndSelect
        | QItemSelectionModel.SelectionFlag.Rows)
    window.tree.scrollTo(index)
    window.tree_dock.show()
    window.tree_dock.raise_()


def block_menu(window: MainWindow, b: int, parent: QWidget | None = None) -> QMenu:
    """Enable/Disable block, Only this block, Expand (a block row of the tree)."""
    model, undo = window.tree_model, window.undo
    bid = model.block_ids[b]
    strips = model.block_strips[b]
    on = any(model.strip_enabled(int(s)) for s in strips)
    menu = _menu(parent)
    menu.addSection(f"Block {bid}")
    _add(menu, "block_toggle", f"{'Disable' if on else 'Enable'} block",
         lambda: model.set_block_enabled(b, not on))
    mine = {int(s) for s in strips}
    only = {s: s in mine for s in range(len(model.strip_ids))}
    _add(menu, "block_only", "Only this block",
         lambda: undo.set_strips(only, f"Only block {bid}"),
         any(model.strip_enabled(t) != v for t, v in only.items()),
         "Enable its strips, disable those of the other blocks")
    menu.addSeparator()
    index = model.index(b, 0)
    _add(menu, "block_expand", "Collapse" if window.tree.isExpanded(index) else "Expand",
         lambda: _toggle_expanded(window, index))
    return menu


# ---- the tree, the strip table ---------------------------------------------------------
def tree_menu(window: MainWindow, index: QModelIndex) -> QMenu | None:
    """The menu of a tree row (image, strip or block); None off the rows."""
    model = window.tree_model
    if not index.isValid() or window.project is None:
        return None
    index = index.siblingAtColumn(0)
    i = model.image_of(index)
    if i is not None:
        return image_menu(window, i, window.tree, tree_entry=False)
    s = model.strip_of(index)
    if s is not None:
        return strip_menu(window, s, window.tree)
    return block_menu(window, index.row(), window.tree)


def _count(n: int, noun: str) -> str:
    """``"1 outlier"``, ``"3 outliers"``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def strip_table_menu(window: MainWindow, index: QModelIndex) -> QMenu | None:
    """The menu of a row of the results' strip table (the strip's menu, Show in tree, Copy)."""
    table = window.results.table
    if not index.isValid() or window.project is None:
        return None
    sid = window.results.strip_model.strips[index.row()].id
    if sid not in window.tree_model.strip_ids:
        return None
    menu = strip_menu(window, window.tree_model.strip_ids.index(sid), table, tree_entry=True)
    menu.addSeparator()
    _add(menu, "table_copy", "Copy", table.copy_selection,
         tip="The selected cells as tab-separated text (Ctrl+C)")
    return menu


def _popup(menu: QMenu | None, widget: QWidget, pos: QPoint) -> None:
    if menu is not None:
        menu.popup(widget.viewport().mapToGlobal(pos))


def install_context_menus(window: MainWindow) -> None:
    """Context menus on the tree, the strip table and the plots' points; box selection."""
    tree, table = window.tree, window.results.table
    for view, build in ((tree, tree_menu), (table, strip_table_menu)):
        view.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        view.customContextMenuRequested.connect(
            lambda pos, v=view, f=build: _popup(f(window, v.indexAt(pos)), v, pos))
    for plot in window.plots.values():
        plot_select.PlotEditing(window, plot, image_menu)
