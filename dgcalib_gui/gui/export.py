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


def export_plots(base: str | Path, plots: dict, fmt: str = "png") -> list[Path]:
    """Write each plot as ``BASE_NAME.FMT``; ``plots`` maps a name to a widget with ``export``."""
    fmt = fmt.lower().lstrip(".")
    if fmt not in PLOT_FORMATS:
        raise ValueError(f"plot format {fmt!r}: use one of {', '.join(PLOT_FORMATS)}")
    base = Path(base)
    written = []
    for name, widget in plots.items():
        out = base.with_name(f"{base.name}_{name}.{fmt}")
        _export_atomically(widget, out)
        written.append(out)
    return written


def _export_atomically(widget, out: Path) -> None:
    """``widget.export`` to a temporary file beside ``out`` (its suffix picks the format),
    then a rename, under the output policy of io/atomic.py."""
    with atomic.replacing(out, suffix=out.suffix) as tmp:
        widget.export(tmp)


def export_calibration(json_path: str | Path, result: CalibrationResult,
                       settings: CalibrationSettings, project_name: str,
                       unmatched: tuple[list, list], plots: dict | None = None,
                       plot_format: str = "png") -> list[Path]:
    """The calibration file, ``BASE.summary.txt`` beside it and the plots.

    Returns the files written (the JSON first).
    """
    json_path = Path(json_path)
    write_calibration(json_path, calibration_to_dict(result, settings, project_name, unmatched))
    base = _base(json_path)
    summary = base.with_name(base.name + ".summary.txt")
    atomic_write_text(summary, "\n".join(summary_lines(result, unmatched)) + "\n")
    written = [json_path, summary]
    if plots:
        written += export_plots(base, plots, plot_format)
    return written


def export_calibration_interactive(w: MainWindow) -> None:
    """File > Export Calibration: ask for the JSON path, write it all, log the files."""
    out = w.output
    if out is None or out.result is None:
        w.show_error(w, "Nothing to export", "Run the calibration first (F5).")
        return
    p = w.project.path
    suggested = str(p.with_name(p.stem + ".calibration.json") if p else "calibration.json")
    path = w.ask_save_path(w, "Export calibration", suggested, "Calibration (*.json);;All (*)")
    if not path:
        return
    try:
        written = export_calibration(
            path, out.result, w.project.settings(), w.project.name,
            (out.data.report.at_only, out.data.report.navigation_only), w.plots, "png")
    except (InputError, OSError) as exc:
        w.show_error(w, "Cannot export", str(exc))
        return
    for f in written:
        w.log.log(f"written: {f}")


def export_plots_interactive(w: MainWindow) -> None:
    """File > Export Plots: one PNG or SVG per plot, named after the chosen file."""
    if w.output is None:
        return
    p = w.project.path
    suggested = str(p.with_name(p.stem + ".png") if p else "plots.png")
    path = w.ask_save_path(w, "Export plots (one file per plot)", suggested,
                           "PNG image (*.png);;SVG drawing (*.svg)")
    if not path:
        return
    fmt = "svg" if path.lower().endswith(".svg") else "png"
    try:
        written = export_plots(Path(path).with_suffix(""), w.plots, fmt)
    except OSError as exc:
        w.show_error(w, "Cannot export", str(exc))
        return
    for f in written:
        w.log.log(f"written: {f}")
