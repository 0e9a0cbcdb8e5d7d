"""The plots of a camera rig: one head's points against its own estimates, or all by head.

numpy only (no Qt). :func:`camera_series` turns a
:class:`~.plot_data.SeriesData` of all images (built in the worker) into what
the window shows with the camera selector:

- **one head** ``c``: only its images (the others' values NaN, so that the
  picking ignores them), x its rank in flight order among its own images (or
  the time), the strip means and sigmas ITS per-strip estimates
  (``CameraResult.strips``: the boresight per strip for the angles, the mean
  residual for the ENU residuals; for the other residual views the mean of its
  drawn points), its boresight as the block line and its drift lines;
- **all heads** (``camera=None``): in the strip-coloured views each image is
  coloured by its head, with a legend entry per head, and each head's strip
  means drawn in its colour: the points are grouped by *(head, strip)*, a
  "virtual strip" ``c * S + s`` (the plots take any strip index; the styles of
  a group are its head's colour, faded when its head or its strip is off). The
  direction-coloured views stay as they are (the flight's strips).

A head switched off (``CameraResult.enabled`` false) has no image ``used`` nor
``used_in_strip`` in the result: its points are the images of its own estimate
(in a strip, not excluded, not outliers) drawn faded.
"""

from __future__ import annotations

from dataclasses import fields, replace
from types import SimpleNamespace

import numpy as np

from .plot_data import SeriesData, _drift_lines, _extents, _grouped_mean_std, time_order

#: Palette index of each head (gui/colors.py): no red (outliers) and no grey (excluded).
CAMERA_COLOUR = np.array([0, 1, 2, 3, 11, 6, 10, 13, 9, 4, 7, 12])

#: What a series shows, for its strip estimates: ``angles`` (the boresight per strip),
#: ``residuals`` (the ENU residual means per strip), ``other`` (means of the drawn
#: points), ``direction`` (coloured by flight direction: left as is for all heads).
KINDS = ("angles", "residuals", "other", "direction")


def is_rig(result) -> bool:
    """A result with two or more heads (the camera selector, the Cameras tab)."""
    return result is not None and len(getattr(result, "cameras", None) or []) >= 2


def camera_colour(c: int) -> int:
    return int(CAMERA_COLOUR[c % CAMERA_COLOUR.size])


def drawn_points(result) -> np.ndarray:
    """(N,) bool: images drawn as strip points (as :func:`.plot_data.build_plot_data`),
    and a switched-off head's images of its own estimate."""
    off = np.array([not c.enabled for c in result.cameras], bool)
    head_off = off[result.camera_index]
    own = (result.strip_index >= 0) & ~result.excluded
    return (result.used_in_strip | (head_off & own)) & ~result.outlier


def _strip_estimates(result, c: int, kind: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(S, 3) means and sigmas of head ``c``'s strips in display units, or None."""
    n_s = len(result.strips)
    strips = result.cameras[c].strips
    if kind not in ("angles", "residuals") or len(strips) != n_s:
        return None if kind not in ("angles", "residuals") else (np.full((n_s, 3), np.nan),) * 2
    if kind == "angles":
        mean = np.degrees(np.array([s.angles_rad for s in strips], float).reshape(-1, 3))
        sigma = np.degrees(np.array([s.sigma_rad for s in strips], float).reshape(-1, 3))
    else:
        mean = np.array([s.pc_mean_m for s in strips], float).reshape(-1, 3)
        sigma = np.array([s.pc_std_m for s in strips], float).reshape(-1, 3)
    return mean, sigma


def _later_fields(series: SeriesData, mask: np.ndarray) -> dict:
    """Fields a later :class:`SeriesData` may have (issue 18's forced-in markers, default
    ranges, per-strip box plots, all of every head): cut to ``mask`` or dropped."""
    names = {f.name for f in fields(series)}
    out: dict = {}
    if "forced" in names and series.forced is not None:
        out["forced"] = series.forced[mask[series.forced]]
    for name in ("boxes", "y_range"):  # per strip of all heads: not this view's
        if name in names:
            out[name] = None
    return out


def _head_rank(x_label: str, x: np.ndarray, time_s: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """x of a head's images: its rank in flight order among them (or the time); NaN else."""
    out = np.full(x.shape, np.nan)
    if x_label.startswith("image"):
        out[rows[time_order(time_s[rows])]] = np.arange(rows.size)
    else:
        out[rows] = x[rows]
    return out


def camera_series(series: SeriesData, result, camera: int | None, kind: str,
                  strip_enabled: np.ndarray, camera_enabled: np.ndarray
                  ) -> tuple[SeriesData, np.ndarray, np.ndarray]:
    """``(series, strip_index, strip_enabled)`` for ``StripSeriesPlot.set_series``.

    Parameters
    ----------
    series : SeriesData
        The series of all images (:mod:`.plot_data`).
    result : CalibrationResult
        A rig's (``cameras``, ``camera_index``).
    camera : int or None
        The head shown (index into ``result.cameras``), None for all.
    kind : str
        One of :data:`KINDS`.
    strip_enabled : (S,) bool
        The strips on in the project.
    camera_enabled : (C,) bool
        The heads on in the project (a head switched off is drawn faded).
    """
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r} is not one of {', '.join(KINDS)}")
    si = np.asarray(result.strip_index, np.intp)
    strip_enabled = np.asarray(strip_enabled, bool)
    camera_enabled = np.asarray(camera_enabled, bool)
    n_s = len(result.strips)
    cam = np.asarray(result.camera_index, np.intp)
    finite = np.all(np.isfinite(series.values), axis=1)
    drawn = drawn_points(result) & finite
    if camera is None:
        if kind == "direction":
            return series, si, strip_enabled
        return _all_heads(series, result, kind, si, cam, drawn, strip_enabled, camera_enabled)
    mask = cam == camera
    rows = np.flatnonzero(mask)
    x = _head_rank(series.x_label, series.x, result.time_s, rows)
    values = np.where(mask[:, None], series.values, np.nan)
    points = drawn & mask
    lo, hi = _extents(x, si, n_s)
    est = _strip_estimates(result, camera, kind)
    if est is None:
        mean, sigma = _grouped_mean_std(np.where(points[:, None], values, np.nan), si,
                                        max(n_s, 1))
        mean, sigma = mean[:n_s], sigma[:n_s]
    else:
        mean, sigma = est
    head = result.cameras[camera]
    block = np.degrees(head.angles_rad) if kind == "angles" else None
    lines = [np.zeros((0, 4))] * 3
    if kind == "angles" and not series.x_label.startswith("image"):
        used = result.used if head.enabled else points
        view = SimpleNamespace(system=SimpleNamespace(boresight_drift=head.boresight_drift),
                               blocks=head.blocks, block=result.block, used=used & mask,
                               block_angles_rad=head.angles_rad)
        lines = _drift_lines(view, x, values)
    out = replace(series, x=x, values=values, points=np.flatnonzero(points),
                  outlier=series.outlier[mask[series.outlier]],
                  excluded=series.excluded[mask[series.excluded]], strip_lo=lo, strip_hi=hi,
                  strip_mean=mean, strip_sigma=sigma, block=block, lines=lines,
                  **_later_fields(series, mask))
    return out, si, strip_enabled & bool(camera_enabled[camera])


def _all_heads(series: SeriesData, result, kind: str, si, cam, drawn, strip_enabled,
               camera_enabled):
    """Every head in its colour: the points grouped by (head, strip)."""
    n_s, n_c = len(result.strips), len(result.cameras)
    group = np.where(si >= 0, cam * n_s + si, -1)
    n_g = n_c * n_s
    lo, hi = _extents(series.x, group, n_g)
    means, sigmas = [], []
    for c in range(n_c):
        est = _strip_estimates(result, c, kind)
        if est is None:
            pts = drawn & (cam == c)
            m, sg = _grouped_mean_std(np.where(pts[:, None], series.values, np.nan), si,
                                      max(n_s, 1))
            est = (m[:n_s], sg[:n_s])
        means.append(est[0])
        sigmas.append(est[1])
    colour = np.repeat([camera_colour(c) for c in range(n_c)], n_s)
    legend = [(camera_colour(c), f"camera {h.id}" + ("" if camera_enabled[c] else " (off)"))
              for c, h in enumerate(result.cameras)]
    enabled = all_heads_enabled(strip_enabled, camera_enabled)
    out = replace(series, points=np.flatnonzero(drawn), strip_lo=lo, strip_hi=hi,
                  strip_mean=np.concatenate(means).reshape(-1, 3),
                  strip_sigma=np.concatenate(sigmas).reshape(-1, 3), block=None,
                  lines=[np.zeros((0, 4))] * 3, strip_colour=colour, legend=legend,
                  **_later_fields(series, np.ones(si.size, bool)))
    return out, group, enabled


def all_heads_enabled(strip_enabled: np.ndarray, camera_enabled: np.ndarray) -> np.ndarray:
    """The (C * S,) enabled flags of the (head, strip) groups of the all-heads view."""
    return (np.asarray(camera_enabled, bool)[:, None]
            & np.asarray(strip_enabled, bool)[None, :]).reshape(-1)
