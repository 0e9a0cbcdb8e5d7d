"""From a task's output to the three plots: which variant, which strips are on."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox

from .plot_data import PlotData, time_order  # noqa: F401 (time_order re-exported)
from .plots import PlanView, StripSeriesPlot

#: The components Fig. 6 can show (the window's selector): its text and tooltip.
RESIDUAL_VIEWS = {
    "enu": ("dE, dN, dU (local ENU), strip colours",
            "The residuals PC_nav - PC_AT in local east, north, up at each image"),
    "enu-direction": ("dE, dN, dU, coloured by flight direction",
                      "As dE, dN, dU; strips coloured by their direction of flight: a timing "
                      "error shifts opposite strips in opposite directions"),
    "track": ("along-track, across-track, dU, coloured by flight direction",
              "The residuals rotated into each strip's direction of flight (along: positive "
              "forward; across: positive to the right). A time delay dt gives every strip "
              "of one speed the same along-track offset, -speed x dt (positive dt: the "
              "exposure happened dt after the logged time); a constant GNSS shift alternates "
              "in sign between opposite strips"),
}


def residual_view_combo() -> QComboBox:
    """The selector of Fig. 6's components (item data: the keys of :data:`RESIDUAL_VIEWS`)."""
    box = QComboBox()
    # Elide the long texts rather than make the window at least ~1500 px wide (the plot
    # tabs' minimum width squeezed the side docks).
    box.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
    box.setMinimumContentsLength(30)
    for key, (text, tip) in RESIDUAL_VIEWS.items():
        box.addItem(text, key)
        box.setItemData(box.count() - 1, tip, Qt.ItemDataRole.ToolTipRole)
    box.setToolTip("Components of Fig. 6. " + RESIDUAL_VIEWS["track"][1])
    return box


def residual_series(data: PlotData, view: str = "enu", after: bool = False):
    """The Fig. 6 arrays for a view of :data:`RESIDUAL_VIEWS` (before or after the model)."""
    if view not in RESIDUAL_VIEWS:
        raise ValueError(f"residual view {view!r} is not one of {', '.join(RESIDUAL_VIEWS)}")
    pick = {"enu": (data.residuals, data.residuals_after),
            "enu-direction": (data.residuals_by_direction, data.residuals_after_by_direction),
            "track": (data.residuals_track, data.residuals_track_after)}[view]
    before, later = pick
    if before is None:  # no variant built (no result): the plain residuals
        before, later = data.residuals, data.residuals_after
    return later if after and later is not None else before


def show_output(angle_plot: StripSeriesPlot, residual_plot: StripSeriesPlot,
                plan_view: PlanView, data: PlotData, strip_enabled: Sequence[bool],
                angles_against_time: bool = False, residuals_after: bool = False,
                only: str | None = None, residual_view: str = "enu") -> None:
    """Draw the ready arrays ``data`` (updating the plots' items in place).

    Strip points are the images in their strip's estimate that the rule did
    not flag; flagged images are red crosses, excluded ones grey circles. The
    x axis of Fig. 5 and Fig. 6 is the image's rank in flight order, or for
    the angles (``angles_against_time``) the time with each block's drift
    line; the residuals can be those after the system model
    (``residuals_after``, when it was estimated), in ENU or along / across
    each strip's direction of flight (``residual_view``, a key of
    :data:`RESIDUAL_VIEWS`). ``only``: ``"angles"``,
    ``"residuals"`` or ``"plan"`` draws that plot alone (the window draws a new
    result one plot per event-loop turn).
    """
    enabled = np.asarray(strip_enabled, dtype=bool)
    si = data.strip_index
    if only in (None, "plan"):
        plan_view.set_plan(data.plan, si, enabled)
    if only in (None, "angles"):
        if data.angles is None:
            angle_plot.clear_data()
        else:
            angle_plot.set_series(data.angles_time if angles_against_time else data.angles,
                                  si, enabled)
    if only in (None, "residuals"):
        if data.residuals is None:
            residual_plot.clear_data()
        else:
            residual_plot.set_series(residual_series(data, residual_view, residuals_after),
                                     si, enabled)


def restyle(plots, strip_enabled: Sequence[bool]) -> None:
    """A strip was switched on or off: every plot restyles, nothing is recomputed."""
    enabled = np.asarray(strip_enabled, dtype=bool)
    for plot in plots:
        plot.set_strip_enabled(enabled)
