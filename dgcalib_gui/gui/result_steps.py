"""How the main window shows a new output: in steps, each an event-loop turn of its
own (:mod:`.turns`), none of which meets a paint.

The steps: the tree's new rows (when the data was read anew), the tree's numbers and
the log, the results panel, each plot, then ``resultApplied``. A step holds the paint
of the widgets it changes until a later turn; a newer output drops the steps still
pending. (:class:`ResultSteps` is mixed into :class:`~.main_window.MainWindow`.)
"""

from __future__ import annotations

import numpy as np

from . import feedback
from . import use_calibration as use_mod
from .counts import image_counts
from .worker import RunOutput


class ResultSteps:
    """The main window's steps of showing an output (``self`` is the window)."""

    def _on_result(self, out: RunOutput) -> None:
        """Show a new output in steps, each its own event-loop turn (none blocks for long).

        The steps: tree and log, results panel, then each plot; ``resultApplied``
        after the last. A newer output drops the steps still pending.
        """
        self.output = out
        self._last_elapsed_s = out.elapsed_s
        steps = [self._apply_tree_and_log]
        if out.loaded:  # new rows (the view lays them out in the next turn), then numbers
            steps = [self._apply_tree_layout, self._apply_tree_and_log]
        if out.result is not None:
            steps.append(self._apply_results_panel)
        steps += [lambda: self._apply_plots("angles"), lambda: self._apply_plots("residuals"),
                  lambda: self._apply_plots("plan"), self._apply_done]
        self.turns.show(out, steps)  # (after the chores of set_project, :mod:`.turns`)

    def _apply_tree_layout(self) -> None:
        """Newly read data: the tree's rows and the reading's log."""
        out = self.output
        obs = out.data.obs
        self.turns.hold(self.log)
        self.turns.hold_over(self.tree)  # one paint, after the layout and with the numbers
        for line in out.data.report.lines():
            self.log.log(line)
        for w in out.data.report.warnings:
            self.log.log(w, "warning")
        self.tree_model.set_layout(self.project, obs.image_id, obs.time_s,
                                   obs.nav_rph_rad[:, 2], out.strip_ids, out.strip_index,
                                   obs.block, camera=obs.camera)
        self.plan_view.set_axis_names(*self._axis_names())
        if self.tree_model.n_groups:
            self.tree.expandToDepth(0)  # the blocks open, their strips closed

    def _apply_tree_and_log(self) -> None:
        out = self.output
        self.turns.hold(self.tree, self.log)  # their paint in the next turn
        for w in out.warnings:
            self.log.log(w, "warning")
        result = out.result
        if result is not None:
            self.tree_model.set_result(result)
        self.tree.fit_columns()
        self.tree.prefetch_visible()  # the model's share of the coming paint, in this turn

    def _apply_results_panel(self) -> None:
        out = self.output
        result = out.result
        self.turns.hold(self.results, self.log)
        unmatched = (out.data.report.at_only, out.data.report.navigation_only)
        self.results.set_result(result, unmatched)
        self.cameras.set_result(result)
        self.residual_after_box.setEnabled(result.system is not None)
        b = np.degrees(result.block_angles_rad)
        self.log.log(f"calibrated in {out.elapsed_s:.2f} s: ex {b[0]:.6f}°, ey {b[1]:.6f}°, "
                     f"ez {b[2]:.6f}° ({result.block_n_used} images, "
                     f"{image_counts(result).outliers} outliers)")  # of strips on
        for w in result.warnings:
            self.log.log(w, "warning")

    def _apply_plots(self, which: str) -> None:
        if self.output.plots is not None:
            self.cameras.show_output(
                self.angle_plot, self.residual_plot, self.plan_view, self.output.plots,
                self.strip_enabled(), self.angle_time_box.isChecked(),
                self.residual_after_box.isChecked(), only=which,
                residual_view=self.residual_view.currentData())

    def _apply_done(self) -> None:
        if self._selected is not None:
            for plot in self.plots.values():
                plot.select_image(self._selected)
        feedback.show_run_warnings(self, self.output)
        use_mod.reapply_compare(self)  # a comparison kept over a reload
        self.resultApplied.emit(self.output)
