"""Per-strip distributions and robust default ranges of the strip plots (numpy, no Qt).

Above :data:`DISTRIBUTION_MIN_IMAGES` images a strip plot (Fig. 5, Fig. 6)
draws each strip as a box plot instead of one point per image: at 100,000
images the points are a solid band in which nothing can be read. The box of a
strip spans its images along x; vertically it is Tukey's box plot of the
images in the strip's own estimate (``used_in_strip``: the rule's outliers
left out unless forced in):

- the box from the first to the third quartile (``q1``, ``q3``), a line at
  the median, numpy's default ("linear") quantiles;
- whiskers to the most extreme values within :data:`WHISKER_IQR` times the
  inter-quartile range of the box;
- the values beyond the whiskers (*fliers*) drawn as points.

The default y range of each panel is robust: the
:data:`RANGE_QUANTILES` quantiles of the images in the block estimate
(``used``), widened by :data:`RANGE_PAD` of their span on each side (and to
the block value). A gross outlier outside it is drawn as an arrow at the edge
of the panel instead of squashing the axis; the view's auto-range button
shows everything.

Everything runs in the worker thread (:func:`~.plot_data.build_plot_data`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

#: A strip plot of more images than this draws box plots per strip, not points.
DISTRIBUTION_MIN_IMAGES = 5000
#: Whiskers reach the farthest value within this many inter-quartile ranges of the box.
WHISKER_IQR = 1.5
#: The default y range: these quantiles of the images in the block estimate ...
RANGE_QUANTILES = (0.005, 0.995)
#: ... widened by this fraction of their span on each side.
RANGE_PAD = 0.15


@dataclass
class StripBoxes:
    """Box-plot statistics of each strip, per component (display units).

    Attributes
    ----------
    n : (S, 3) ndarray of int
        Values in each strip's box (finite values of its images in the strip estimate).
    q1, median, q3, whisker_lo, whisker_hi : (S, 3) ndarray
        NaN for a strip without values.
    fliers : list of (F_k,) ndarray of int, one per component
        Images beyond their strip's whiskers (drawn as points).
    """

    n: np.ndarray
    q1: np.ndarray
    median: np.ndarray
    q3: np.ndarray
    whisker_lo: np.ndarray
    whisker_hi: np.ndarray
    fliers: list[np.ndarray]


def _sorted_quantile(v: np.ndarray, start: np.ndarray, cnt: np.ndarray, q: float) -> np.ndarray:
    """Quantile ``q`` of each group of ``v`` (sorted within groups starting at ``start``),
    numpy's linear method; NaN for an empty group."""
    h = q * np.maximum(cnt - 1, 0)
    f = np.floor(h).astype(np.intp)
    last = np.maximum(v.size - 1, 0)
    i0 = np.minimum(start + f, last)
    i1 = np.minimum(start + np.minimum(f + 1, np.maximum(cnt - 1, 0)), last)
    if v.size == 0:
        return np.full(cnt.size, np.nan)
    a, b = v[i0], v[i1]
    out = a + (h - f) * (b - a)
    return np.where(cnt > 0, out, np.nan)


def strip_boxes(values: np.ndarray, strip_index: np.ndarray, member: np.ndarray,
                n_strips: int) -> StripBoxes:
    """Box-plot statistics of the ``member`` images of each strip, for each column of
    ``values`` (N, 3); one sort per column (whole arrays, no loop over strips)."""
    shape = (n_strips, values.shape[1])
    out = {name: np.full(shape, np.nan) for name in ("q1", "median", "q3", "lo", "hi")}
    n = np.zeros(shape, np.intp)
    fliers = []
    for k in range(values.shape[1]):
        v = values[:, k]
        idx = np.flatnonzero(member & (strip_index >= 0) & np.isfinite(v))
        s, val = strip_index[idx], v[idx]
        o = np.lexsort((val, s))
        idx, s, val = idx[o], s[o], val[o]
        cnt = np.bincount(s, minlength=n_strips)[:n_strips]
        start = np.r_[0, np.cumsum(cnt)[:-1]].astype(np.intp)
        q1 = _sorted_quantile(val, start, cnt, 0.25)
        med = _sorted_quantile(val, start, cnt, 0.5)
        q3 = _sorted_quantile(val, start, cnt, 0.75)
        iqr = q3 - q1
        fence_lo, fence_hi = q1 - WHISKER_IQR * iqr, q3 + WHISKER_IQR * iqr
        below = val < fence_lo[s] if val.size else np.zeros(0, bool)
        above = val > fence_hi[s] if val.size else np.zeros(0, bool)
        n_below = np.bincount(s, below, minlength=n_strips)[:n_strips].astype(np.intp)
        n_inside = np.bincount(s, ~above, minlength=n_strips)[:n_strips].astype(np.intp)
        has = cnt > 0
        last = max(val.size - 1, 0)
        lo = np.where(has, val[np.minimum(start + n_below, last)] if val.size else np.nan, np.nan)
        hi = np.where(has, val[np.clip(start + n_inside - 1, 0, last)] if val.size else np.nan,
                      np.nan)
        for name, a in (("q1", q1), ("median", med), ("q3", q3), ("lo", lo), ("hi", hi)):
            out[name][:, k] = a
        n[:, k] = cnt
        fliers.append(idx[below | above])
    return StripBoxes(n, out["q1"], out["median"], out["q3"], out["lo"], out["hi"], fliers)


def default_range(values: np.ndarray, basis: np.ndarray,
                  block: np.ndarray | None = None) -> np.ndarray | None:
    """(3, 2) default y range of each panel: :data:`RANGE_QUANTILES` of the ``basis``
    images' values widened by :data:`RANGE_PAD` (and to include ``block``); rows of
    NaN for a component without values; None without any value."""
    out = np.full((values.shape[1], 2), np.nan)
    for k in range(values.shape[1]):
        v = values[basis, k]
        v = v[np.isfinite(v)]
        if v.size == 0:
            v = values[:, k][np.isfinite(values[:, k])]
        if v.size == 0:
            continue
        lo, hi = np.quantile(v, RANGE_QUANTILES)
        if block is not None and np.isfinite(block[k]):
            lo, hi = min(lo, block[k]), max(hi, block[k])
        span = hi - lo
        pad = RANGE_PAD * span if span > 0 else max(1e-9, 1e-3 * abs(hi))
        out[k] = (lo - pad, hi + pad)
    return None if np.isnan(out).all() else out


def finish_series(series, strip_index: np.ndarray, used: np.ndarray, member: np.ndarray,
                  forced: np.ndarray, cache: dict):
    """``series`` with its forced-in outliers, default y range and (above
    :data:`DISTRIBUTION_MIN_IMAGES` images) its strip boxes.

    ``used``: the images in the block estimate (the range's basis); ``member``:
    the images in their strip's estimate (the boxes); ``forced`` (N,) bool the
    outliers forced in. ``cache`` holds the statistics of values already done
    (Fig. 5 against flight order and against time share theirs).
    """
    key = id(series.values)
    if key not in cache:
        v = series.values
        ok = np.all(np.isfinite(v), axis=1)
        drawn = series.points.size + series.outlier.size + series.excluded.size
        boxes = None
        if drawn > DISTRIBUTION_MIN_IMAGES:
            boxes = strip_boxes(v, strip_index, member & ok, series.strip_mean.shape[0])
        # (the values kept in the entry: their id is not reused while it lives)
        cache[key] = (default_range(v, used & ok, series.block), boxes, ok, v)
    y_range, boxes, ok, _ = cache[key]
    return replace(series, forced=np.flatnonzero(forced & ok), y_range=y_range, boxes=boxes)
