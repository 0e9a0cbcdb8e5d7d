"""The plots' arrays, built in the worker thread: the GUI thread only hands them over.

:func:`build_plot_data` turns a task's result into ready arrays for the three
plots and their variants (angles against flight order or against time with the
drift lines; projection-centre residuals before or after the system model, in
ENU or along / across each strip's direction of flight from
:func:`~dgcalib_gui.core.along_track.along_track_of`, coloured by strip or by
direction of flight).
It is numpy only (no Qt), so it runs at the end of the task and the main
window's work on a new result is a few ``setData`` calls. Switching a strip
on or off only changes the styles (:func:`point_styles`), not these arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..core.along_track import along_track_of
from ..io.svg_plots import direction_legend, direction_octant
from .plot_stats import StripBoxes, finish_series

N_COLORS = 14  # len(colors._PALETTE); checked in colors.n_colors()
#: Fig. 6's panels in the strips' own directions (residuals rotated by each strip's course).
TRACK_NAMES = ("along-track", "across-track", "dU")


@dataclass
class SeriesData:
    """One :class:`~dgcalib_gui.gui.plots.StripSeriesPlot` content, display units.

    Attributes
    ----------
    x : (N,) ndarray
        x of every image (rank in flight order, or hours since the first image).
    values : (N, 3) ndarray
    points, outlier, excluded : (P,), (O,), (E,) ndarray of int
        Images drawn as strip points (``used_in_strip`` and not flagged), red crosses
        (outliers not forced in), grey circles (excluded); ``forced`` below.
    strip_lo, strip_hi : (S,) ndarray
        Extent of each strip along x (for its mean and sigma segments).
    strip_mean, strip_sigma : (S, 3) ndarray
    block : (3,) ndarray or None
        The estimate for all blocks (a horizontal line).
    lines : list of (L, 4) ndarray, one per panel
        Extra segments ``x0, y0, x1, y1`` (the drift line per block).
    x_label : str
    """

    x: np.ndarray
    values: np.ndarray
    points: np.ndarray
    outlier: np.ndarray
    excluded: np.ndarray
    strip_lo: np.ndarray
    strip_hi: np.ndarray
    strip_mean: np.ndarray
    strip_sigma: np.ndarray
    block: np.ndarray | None
    lines: list[np.ndarray]
    x_label: str
    #: (S,) palette index of each strip (None: the strip's own colour, ``i % N_COLORS``).
    strip_colour: np.ndarray | None = None
    #: Legend entries ``(palette index, text)`` for ``strip_colour`` (the flight directions).
    legend: list[tuple[int, str]] = field(default_factory=list)
    #: Panel names when not the plot's own (:data:`TRACK_NAMES`).
    names: tuple[str, ...] | None = None
    #: (F,) outliers forced into their strip's estimate (``images.include``): own markers.
    forced: np.ndarray = field(default_factory=lambda: np.zeros(0, np.intp))
    #: (3, 2) default y range of each panel (:func:`.plot_stats.default_range`); None: auto.
    y_range: np.ndarray | None = None
    #: Per-strip box plots (:mod:`.plot_stats`): set above ``DISTRIBUTION_MIN_IMAGES``.
    boxes: StripBoxes | None = None


@dataclass
class PlanData:
    """The plan view: positions, flight lines (drawing order with breaks) and arrows."""

    x: np.ndarray            # (N,)
    y: np.ndarray            # (N,)
    line_order: np.ndarray   # (L,) image indices by strip in flight order, -1 between strips
    arrow_xy: np.ndarray     # (A, 2)
    arrow_angle_deg: np.ndarray
    arrow_strip: np.ndarray  # (A,) strip index
    outlier: np.ndarray      # indices
    excluded: np.ndarray
    forced: np.ndarray = field(default_factory=lambda: np.zeros(0, np.intp))


@dataclass
class PlotData:
    strip_index: np.ndarray  # (N,) -1 for none
    n_strips: int
    angles: SeriesData | None
    angles_time: SeriesData | None
    residuals: SeriesData | None
    residuals_after: SeriesData | None
    plan: PlanData
    #: Fig. 6 coloured by flight direction, in ENU and along / across track (before and
    #: after the system model); None without a result.
    residuals_by_direction: SeriesData | None = None
    residuals_after_by_direction: SeriesData | None = None
    residuals_track: SeriesData | None = None
    residuals_track_after: SeriesData | None = None
    #: (S,) direction of flight of each strip (``StripResult.track_rad``), degrees
    #: clockwise from north (NaN: unknown).
    strip_course_deg: np.ndarray | None = None


def time_order(time_s: np.ndarray) -> np.ndarray:
    """Indices in flight order (time, then file order; images without time last)."""
    t = np.where(np.isfinite(time_s), time_s, np.inf)
    return np.lexsort((np.arange(t.size), t))


def point_styles(strip_index: np.ndarray, strip_enabled: np.ndarray,
                 strip_colour: np.ndarray | None = None) -> np.ndarray:
    """Style of each image's point: ``colour`` when its strip is off, ``N_COLORS + colour`` on.

    ``colour`` is the strip's palette index: ``strip_colour[strip]`` when given
    (the flight direction), else the strip index modulo ``N_COLORS``. (Faded
    styles are the lower ones so enabled strips are drawn on top.)
    """
    strip_enabled = np.asarray(strip_enabled, dtype=bool)
    s = np.where(strip_index >= 0, strip_index, 0)
    on = (strip_index >= 0) & (strip_enabled[s] if strip_enabled.size else False)
    colour = s if strip_colour is None or not len(strip_colour) else strip_colour[s]
    return (colour % N_COLORS) + N_COLORS * on


def strip_styles(n_strips: int, strip_enabled: np.ndarray,
                 strip_colour: np.ndarray | None = None) -> np.ndarray:
    """Style of each strip's mean and sigma segments: its colour, -1 (hidden) when off."""
    colour = np.arange(n_strips) if strip_colour is None else np.asarray(strip_colour)
    return np.where(np.asarray(strip_enabled, bool), colour[:n_strips] % N_COLORS, -1)


#: Palette index (gui/colors.py) of each eight-point direction of flight (N, NE, ..., NW),
#: the colours of io/svg_plots.DIRECTION_HEX: opposite directions contrast.
DIRECTION_COLOUR = np.array([2, 4, 0, 6, 3, 5, 1, 7])
#: Palette index of a strip whose direction is unknown (grey).
NO_DIRECTION_COLOUR = 8


def direction_colours(course_deg: np.ndarray) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """Palette index of each strip by its eight-point direction of flight, and the legend.

    ``course_deg`` (S,): course over ground, degrees clockwise from north (NaN:
    unknown, grey). The legend lists the directions present with their strip
    counts, in compass order.
    """
    octant = direction_octant(course_deg)
    colour = np.where(octant >= 0, DIRECTION_COLOUR[np.maximum(octant, 0)],
                      NO_DIRECTION_COLOUR)
    legend = [(int(DIRECTION_COLOUR[k]) if k >= 0 else NO_DIRECTION_COLOUR, text)
              for k, text in direction_legend(octant)]
    return colour, legend


def _extents(x: np.ndarray, strip_index: np.ndarray, n_strips: int):
    lo = np.full(n_strips, np.inf)
    hi = np.full(n_strips, -np.inf)
    m = (strip_index >= 0) & np.isfinite(x)
    if m.any():
        np.minimum.at(lo, strip_index[m], x[m])
        np.maximum.at(hi, strip_index[m], x[m])
    return lo, hi


def _grouped_mean_std(values: np.ndarray, group: np.ndarray, n: int):
    """Per-group mean and sample std of (M, 3) values (NaN rows left out)."""
    ok = np.all(np.isfinite(values), axis=1) & (group >= 0)
    g, v = group[ok], values[ok]
    cnt = np.bincount(g, minlength=n).astype(float)
    s1 = np.stack([np.bincount(g, v[:, k], minlength=n) for k in range(3)], axis=1)
    s2 = np.stack([np.bincount(g, v[:, k] ** 2, minlength=n) for k in range(3)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s1 / cnt[:, None]
        var = (s2 - cnt[:, None] * mean**2) / (cnt[:, None] - 1)
    return mean, np.sqrt(np.maximum(var, 0.0))


def _drift_lines(result, t_h: np.ndarray, ang_deg: np.ndarray) -> list[np.ndarray]:
    """Per panel, one segment per block: the fitted linear trend over the block's time span."""
    lines = [np.zeros((0, 4)) for _ in range(3)]
    system = result.system
    if system is None or not system.boresight_drift:
        return lines
    ids = [b.id for b in result.blocks] or ["1"]
    block_of = (np.zeros(t_h.size, np.intp) if result.block is None
                else np.searchsorted(np.array(sorted(ids)), result.block.astype(str)))
    order = {bid: i for i, bid in enumerate(sorted(ids))}
    for d in system.boresight_drift:
        if d.block not in order:
            continue
        b = [blk for blk in result.blocks if blk.id == d.block]
        centre = (np.degrees(b[0].angles_rad) if b else np.degrees(result.block_angles_rad))
        m = result.used & (block_of == order[d.block]) & np.isfinite(t_h)
        if m.sum() < 2:
            continue
        t = t_h[m]
        tm = t.mean()
        for k in range(3):
            y = (ang_deg[m, k] - centre[k] + 180.0) % 360.0 - 180.0 + centre[k]
            ym = y.mean()
            slope = float(d.value_deg_per_h[k])
            t0, t1 = float(t.min()), float(t.max())
            seg = [t0, ym + slope * (t0 - tm), t1, ym + slope * (t1 - tm)]
            lines[k] = np.vstack([lines[k], seg])
    return lines


def _series(x, values, strip_index, n_strips, points, outlier, excluded, mean, sigma,
            block, lines, x_label) -> SeriesData:
    lo, hi = _extents(x, strip_index, n_strips)
    return SeriesData(x, values, np.flatnonzero(points), np.flatnonzero(outlier),
                      np.flatnonzero(excluded), lo, hi, mean, sigma, block,
                      lines or [np.zeros((0, 4))] * 3, x_label)


def _plan(obs, order: np.ndarray, strip_index: np.ndarray, outlier, excluded) -> PlanData:
    x, y = obs.at_xyz_m[:, 0], obs.at_xyz_m[:, 1]
    o = order[strip_index[order] >= 0]
    o = o[np.argsort(strip_index[o], kind="stable")]  # by strip, in flight order within one
    s_o = strip_index[o]
    if o.size:
        cut = np.flatnonzero(s_o[1:] != s_o[:-1]) + 1
        line = np.insert(o, cut, -1)
        last = np.r_[cut - 1, o.size - 1]
        first = np.r_[0, cut]
    else:
        line, last, first = o, np.zeros(0, int), np.zeros(0, int)
    ok = last > first
    end, prev = o[last[ok]], o[last[ok] - 1]
    angle = np.degrees(np.arctan2(y[end] - y[prev], x[end] - x[prev]))
    return PlanData(x, y, line, np.column_stack([x[end], y[end]]), angle, s_o[last[ok]],
                    np.flatnonzero(outlier), np.flatnonzero(excluded))


def _track_series(values: np.ndarray, rank, si, n_strips, points, outlier, excluded, colour,
                  legend) -> SeriesData:
    """Fig. 6 along / across track: ``values`` (N, 3) from ``along_track_of``, the strip
    means and sigmas of the drawn images, coloured by direction (``colour``, ``legend``)."""
    ok = np.all(np.isfinite(values), axis=1)
    mean, std = _grouped_mean_std(np.where((points & ok)[:, None], values, np.nan), si,
                                  max(n_strips, 1))
    series = _series(rank, values, si, n_strips, points & ok, outlier & ok, excluded & ok,
                     mean[:n_strips], std[:n_strips], None, None, "image (in flight order)")
    return replace(series, strip_colour=colour, legend=legend, names=TRACK_NAMES)


def build_plot_data(out) -> PlotData:
    """The arrays of every plot for a :class:`~dgcalib_gui.gui.worker.RunOutput`."""
    obs = out.data.obs
    order = time_order(obs.time_s)
    rank = np.empty(order.size)
    rank[order] = np.arange(order.size)
    result = out.result
    n_strips = len(out.strip_ids)
    if result is None:  # loaded, not calibrated: only the plan view
        none = np.zeros(order.size, bool)
        si = np.asarray(out.strip_index, np.intp)
        return PlotData(si, n_strips, None, None, None, None, _plan(obs, order, si, none, none))
    si = np.asarray(result.strip_index, np.intp)
    excluded = result.excluded
    forced = result.outlier & result.included & ~excluded  # own markers, not crosses
    outlier = result.outlier & ~excluded & ~forced
    points = result.used_in_strip & ~result.outlier
    strip_deg = np.degrees(np.array([s.angles_rad for s in result.strips]).reshape(-1, 3))
    sigma_deg = np.degrees(np.array([s.sigma_rad for s in result.strips]).reshape(-1, 3))
    ang = np.degrees(result.angles_rad)
    block = np.degrees(result.block_angles_rad)
    angles = _series(rank, ang, si, n_strips, points, outlier, excluded, strip_deg, sigma_deg,
                     block, None, "image (in flight order)")
    t = obs.time_s
    finite = np.isfinite(t)
    t_h = (t - (t[finite].min() if finite.any() else 0.0)) / 3600.0
    angles_time = _series(t_h, ang, si, n_strips, points, outlier, excluded, strip_deg,
                          sigma_deg, block, _drift_lines(result, t_h, ang),
                          "time since the first image [h]")
    pc_mean = np.array([s.pc_mean_m for s in result.strips]).reshape(-1, 3)
    pc_std = np.array([s.pc_std_m for s in result.strips]).reshape(-1, 3)
    residuals = _series(rank, result.pc_residual_m, si, n_strips, points, outlier, excluded,
                        pc_mean, pc_std, None, None, "image (in flight order)")
    after = None
    if result.system is not None:
        v = result.system.residual_after_m
        ok = np.all(np.isfinite(v), axis=1)
        mean, std = _grouped_mean_std(np.where(points[:, None], v, np.nan), si,
                                      max(n_strips, 1))
        after = _series(rank, v, si, n_strips, points & ok, outlier & ok, excluded & ok,
                        mean[:n_strips], std[:n_strips], None, None,
                        "image (in flight order)")
    course = np.degrees(np.array([s.track_rad for s in result.strips], float))
    colour, legend = direction_colours(course)
    track = _track_series(along_track_of(result), rank, si, n_strips, points, outlier,
                          excluded, colour, legend)
    track_after = None if after is None else _track_series(
        along_track_of(result, after_system=True), rank, si, n_strips, points, outlier,
        excluded, colour, legend)
    data = PlotData(si, n_strips, angles, angles_time, residuals, after,
                    replace(_plan(obs, order, si, outlier, excluded),
                            forced=np.flatnonzero(forced)),
                    replace(residuals, strip_colour=colour, legend=legend),
                    None if after is None else replace(after, strip_colour=colour,
                                                       legend=legend),
                    track, track_after, course)
    cache: dict = {}  # forced-in markers, default ranges and strip boxes (plot_stats.py)
    for name in ("angles", "angles_time", "residuals", "residuals_after",
                 "residuals_by_direction", "residuals_after_by_direction", "residuals_track",
                 "residuals_track_after"):
        series = getattr(data, name)
        if series is not None:
            setattr(data, name, finish_series(series, si, result.used, result.used_in_strip,
                                              forced, cache))
    return data
