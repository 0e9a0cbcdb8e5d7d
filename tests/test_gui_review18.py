"""Issue 18 review in a real window: small bugs found there, each pinned by a test.

One window for the file (module fixture), offscreen.
"""

from __future__ import annotations

import pytest
from PySide6.QtWidgets import QApplication

from dgcalib_gui.gui.main_window import MainWindow


@pytest.fixture(scope="module")
def window(qapp):
    w = MainWindow(remember_layout=False)
    w.show()
    QApplication.processEvents()
    yield w
    w.setWindowModified(False)
    w.close()
    w.deleteLater()
    QApplication.processEvents()


def test_window_fits_a_laptop_screen_with_a_usable_tree(window):
    """The Cameras tab's heading and Fig. 6's options row made the window at least
    1534 px wide: on a 1600 px screen the project tree got 70 px ("Pr...")."""
    assert window.minimumSizeHint().width() <= 1100
    assert window.results_dock.minimumSizeHint().width() <= 450
    assert window.centralWidget().minimumSizeHint().width() <= 600
    window.resize(1400, 900)
    window._default_docks()
    QApplication.processEvents()
    assert window.width() == 1400
    assert window.tree_dock.width() >= 250
