"""Export: the engine's calibration JSON, the text summary and the plots."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..core.calibration import CalibrationResult, CalibrationSettings
from ..errors import InputError
from ..io import atomic
from ..io.atomic import atomic_write_text
from ..io.calibration_file import calibration_to_dict, write_calibration
from ..io.summary import summary_lines
from . import feedback

if TYPE_CHECKING:
    from .main_window import MainWindow

PLOT_FORMATS = ("png", "svg")


def _base(path: Path) -> Path:
    """``x.calibration.json`` -> ``x``, ``x.json`` -> ``x``."""
    name = path.name
    for suffix in (".calibration.json", ".json"):
        if name.lower().endswith(suffix):
            return path.with_name(name[: -len(suffix)])
    return path.with_suffix("")


def plot_outputs(base: str | Path, names, fmt: str = "png") -> list[Path]:
    """The files :func:`export_plots` writes: ``BASE_NAME.FMT`` per plot name."""
    fmt = fmt.lower().lstrip(".")
    if fmt not in PLOT_FORMATS:
        raise ValueError(f"plot format {fmt!r}: use one of {', '.join(PLOT_FORMATS)}")
    base = Path(base)
    return [base.with_name(f"{base.name}_{name}.{fmt}") for name in names]


def export_plots(base: str | Path, plots: dict, fmt: str = "png") -> list[Path]:
    """Write each plot as ``BASE_NAME.FMT``; ``plots`` maps a name to a widget with ``export``."""
    written = []
    for out, widget in zip(plot_outputs(base, plots, fmt), plots.values()):
        _export_atomically(widget, out)
        written.append(out)
    return written


def _export_atomically(widget, out: Path) -> None:
    """``widget.export`` to a temporary file beside ``out`` (its suffix picks the format),
    then a rename, under the output policy of io/atomic.py."""
    with atomic.replacing(out, suffix=out.suffix) as tmp:
        widget.export(tmp)


def calibration_outputs(json_path: str | Path, plot_names=(),
                        plot_format: str = "png") -> list[Path]:
    """The files :func:`export_calibration` writes, the JSON first: the JSON, then
    ``BASE.summary.txt`` and ``BASE_NAME.FMT`` per plot beside it (``BASE``: the JSON's
    name without ``.calibration.json`` / ``.json``)."""
    json_path = Path(json_path)
    base = _base(json_path)
    return [json_path, base.with_name(base.name + ".summary.txt"),
            *plot_outputs(base, plot_names, plot_format)]


def export_calibration(json_path: str | Path, result: CalibrationResult,
                       settings: CalibrationSettings, project_name: str,
                       unmatched: tuple[list, list], plots: dict | None = None,
                       plot_format: str = "png") -> list[Path]:
    """The calibration file, ``BASE.summary.txt`` beside it and the plots.

    Returns the files written (the JSON first), as :func:`calibration_outputs`.
    """
    json_path, summary = calibration_outputs(json_path)
    write_calibration(json_path, calibration_to_dict(result, settings, project_name, unmatched))
    atomic_write_text(summary, "\n".join(summary_lines(result, unmatched)) + "\n")
    written = [json_path, summary]
    if plots:
        written += export_plots(_base(json_path), plots, plot_format)
    return written


def confirm_outputs(w: MainWindow, paths, title: str, kind: str | None) -> bool:
    """Before writing ``paths`` (the file chosen and those written beside it): True to go on.

    The output policy first (io/atomic.py: never an input of the open project, also
    through a symbolic or hard link; regular and writable files only): a refused file
    is said in the bar, with the same one line as the write would give, and nothing
    is asked. Then the files that exist already are replaced only when the user
    agrees (the file dialog does not ask: :meth:`WindowDialogs.ask_save_path`).
    """
    paths = list(dict.fromkeys(Path(p) for p in paths))
    for p in paths:
        try:
            atomic.output_target(p)
        except InputError as exc:
            feedback.show_problem(w, title, str(exc),
                                  feedback.export_key(kind) if kind else None)
            return False
    existing = [p for p in paths if p.exists()]
    if existing and not feedback.ask_replace(w, existing):
        w.log.log("export cancelled: " + ", ".join(str(p) for p in existing)
                  + " exist(s) already", "warning")
        return False
    return True


#: Said in the file dialog's title: what Export Calibration writes besides the JSON.
CALIBRATION_EXTRAS = ("also writes NAME.summary.txt and the plots NAME_angles.png, "
                      "NAME_residuals.png, NAME_plan.png beside it")


def export_calibration_interactive(w: MainWindow) -> list[Path] | None:
    """File > Export Calibration: ask for the JSON path, write it all, list the files.

    The summary and the plots go beside the JSON, named after it (the dialog's title
    says so); an input of the project among them is refused before anything is asked
    (:func:`confirm_outputs`), and any that exists already is replaced only when the
    user agrees.
    """
    out = w.output
    if out is None or out.result is None:
        feedback.show_notice(w, "Nothing to export", "run the calibration first (F5)")
        return None
    p = w.project.path
    name = (p.stem if p else w.project.name) + ".calibration.json"
    path = w.ask_save_path(w, f"Export calibration ({CALIBRATION_EXTRAS})",
                           feedback.suggest_path(w, "calibration", name),
                           "Calibration (*.json);;All (*)")
    if not path:
        return None
    if not confirm_outputs(w, calibration_outputs(path, w.plots, "png"),
                           "Cannot export the calibration", "calibration"):
        return None
    try:
        written = export_calibration(
            path, out.result, w.project.settings(), w.project.name,
            (out.data.report.at_only, out.data.report.navigation_only), w.plots, "png")
    except (InputError, OSError) as exc:
        feedback.show_problem(w, "Cannot export the calibration", str(exc),
                              feedback.export_key("calibration"))
        return None
    feedback.show_written(w, "Calibration exported", written, "calibration")
    return written


def export_plots_interactive(w: MainWindow) -> list[Path] | None:
    """File > Export Plots: one PNG or SVG per plot, named after the chosen file
    (``NAME_angles.png``, ``NAME_residuals.png``, ``NAME_plan.png``)."""
    if w.output is None:
        return None
    p = w.project.path
    name = (p.stem if p else w.project.name) + ".png"
    path = w.ask_save_path(w, "Export plots (one file per plot: NAME_angles, NAME_residuals, "
                           "NAME_plan)", feedback.suggest_path(w, "plots", name),
                           "PNG image (*.png);;SVG drawing (*.svg)")
    if not path:
        return None
    fmt = "svg" if path.lower().endswith(".svg") else "png"
    base = Path(path).with_suffix("")
    if not confirm_outputs(w, plot_outputs(base, w.plots, fmt), "Cannot export the plots",
                           "plots"):
        return None
    try:
        written = export_plots(base, w.plots, fmt)
    except OSError as exc:
        feedback.show_problem(w, "Cannot export the plots", str(exc),
                              feedback.export_key("plots"))
        return None
    feedback.show_written(w, "Plots exported", written, "plots")
    return written
