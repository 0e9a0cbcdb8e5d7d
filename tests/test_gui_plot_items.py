"""The plot items' paint-time work: thinning points to one per (style, cell)."""

from __future__ import annotations

import numpy as np
import pytest

from dgcalib_gui.gui.plot_items import thin_to_cells


def _reference(ix, iy, st):
    key = (st.astype(np.int64) << 42) + ((iy - iy.min()) << 21) + (ix - ix.min())
    return np.unique(key, return_index=True)[1]


@pytest.mark.parametrize("n, w, h, n_styles", [(100_000, 300, 100, 14), (100_000, 300, 100, 28),
                                               (1_000, 600, 200, 28), (20_000, 600, 200, 28),
                                               (50, 5, 5, 3), (5_000, 1, 1, 2), (1, 1, 1, 1)])
def test_thin_to_cells_is_the_first_point_of_each_style_and_cell(n, w, h, n_styles):
    rng = np.random.default_rng(n + w)
    ix = rng.integers(-w // 2, w - w // 2, n)
    iy = rng.integers(0, h, n)
    st = rng.integers(0, n_styles, n)
    st[st == n_styles // 2] = 0  # a style left out
    got = thin_to_cells(ix, iy, st, n_styles)
    assert np.array_equal(got, _reference(ix, iy, st))


def test_thin_to_cells_empty():
    empty = np.zeros(0, np.int64)
    assert thin_to_cells(empty, empty, empty.astype(np.intp), 4).size == 0
