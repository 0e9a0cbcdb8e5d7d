"""Plausibility checks of what the readers gave: warnings, never errors.

The readers refuse what cannot be read (text in a number, NaN, duplicate ids,
...). What *can* be read but looks wrong is reported here as warning lines
``FILE:LINE: message`` (``FILE: message`` when no single line applies), which
:func:`dgcalib_gui.io.loader.load_project_data` appends to its report:

- roll or pitch over 90 degrees in magnitude (navigation);
- omega or phi over 90 degrees in magnitude in a nadir block (AT; a block is
  taken as nadir when the medians of ``|omega|`` and ``|phi|`` are under
  :data:`NADIR_MEDIAN_DEG`, so oblique blocks and conventions with omega near
  180 degrees are not flagged);
- heights outside :data:`PLAUSIBLE_HEIGHT_M` (AT and navigation);
- angles whose size suggests another unit than the one the project gives:
  values of a ``deg`` or ``gon`` file that all stay within +-2 pi (while the
  headings or kappas spread over more than :data:`RADIAN_SPREAD` of them, as
  strips flown in different directions do) look like radians; headings or
  kappas of a ``deg`` file between 360 and 400 look like gon; values of a
  ``rad`` file beyond 2 pi are degrees or gon.

Angles are checked in the unit of the file (the records hold radians: the
declared unit's factor is taken out again), after wrapping into one turn
around zero where a wrap is harmless (359 degrees is -1 degree).
"""

from __future__ import annotations

import numpy as np

from ..core.diagnostics import radians_fit_better
from ..core.stats import median_columns
from .at_readers import ATRecords
from .navigation_readers import NavigationRecords
from .project import Block

#: Heights (m) outside this range are not those of an aerial camera.
PLAUSIBLE_HEIGHT_M: tuple[float, float] = (-1000.0, 20000.0)
#: A block is nadir when median |omega| and median |phi| are below this (degrees).
NADIR_MEDIAN_DEG = 30.0
#: Largest attitude angle (degrees) that is plausible for roll, pitch, omega, phi.
MAX_TILT_DEG = 90.0
#: Spread (in radians, as read) of headings/kappas that marks a radians-looking file.
RADIAN_SPREAD = 2.5
_TWO_PI = 2.0 * np.pi
_TOL = 0.01
_FULL_TURN = {"deg": 360.0, "gon": 400.0, "rad": _TWO_PI}
_MAX_LISTED = 5


def _where(path: str, line: int | None) -> str:
    return f"{path}:{line}" if line is not None else path


def _lines_text(lines: np.ndarray) -> str:
    shown = ", ".join(str(int(n)) for n in lines[:_MAX_LISTED])
    return shown + (", ..." if lines.size > _MAX_LISTED else "")


def _wrapped(values: np.ndarray, unit: str) -> np.ndarray:
    """Angles wrapped into (-half turn, half turn]: ``-(mod(-v + half, full) - half)``.

    ``np.mod(a, full)`` is ``a`` itself, exactly, for ``0 <= a < full`` (``fmod``
    is exact and numpy adjusts only a result of the other sign), so it is only
    called for the other values: the result is the same, bit for bit, and
    most angles need no ``np.mod`` (the slowest step here).
    """
    full = _FULL_TURN[unit]
    shifted = -values + full / 2.0
    outside = ~((shifted >= 0.0) & (shifted < full))
    if outside.any():
        shifted[outside] = np.mod(shifted[outside], full)
    shifted -= full / 2.0
    return np.negative(shifted, out=shifted)


def _in_unit(rad: np.ndarray, unit: str) -> np.ndarray:
    return rad * (_FULL_TURN[unit] / _TWO_PI)


def tilt_warnings(
    path: str,
    values_deg: np.ndarray,
    line: np.ndarray | None,
    names: tuple[str, ...],
    what: str,
    wrapped: np.ndarray | None = None,
) -> list[str]:
    """Images whose tilt angles exceed :data:`MAX_TILT_DEG` (one warning per angle).

    Parameters
    ----------
    path : str
    values_deg : (N, K) ndarray
        The angles in degrees.
    line : (N,) ndarray of int or None
        The file line of each row.
    names : tuple of str
        The name of each of the K columns.
    what : str
        What the rows are, for the message (``'image(s)'``).
    wrapped : (N, K) ndarray, optional
        ``_wrapped(values_deg, "deg")`` when the caller has it already.
    """
    out = []
    if wrapped is None:
        wrapped = _wrapped(values_deg, "deg")
    for j, name in enumerate(names):
        bad = np.flatnonzero(np.abs(wrapped[:, j]) > MAX_TILT_DEG)
        if not bad.size:
            continue
        first = int(bad[0])
        at = None if line is None else int(line[first])
        lines = "" if line is None else f" (lines {_lines_text(line[bad])})"
        out.append(
            f"{_where(path, at)}: |{name}| over {MAX_TILT_DEG:g} degrees "
            f"({wrapped[first, j]:.3f} deg) on {bad.size} {what}{lines}; "
            "check the angle unit and the axis convention"
        )
    return out


def height_warnings(
    path: str, height_m: np.ndarray, line: np.ndarray | None, what: str
) -> list[str]:
    """Heights outside :data:`PLAUSIBLE_HEIGHT_M`."""
    lo, hi = PLAUSIBLE_HEIGHT_M
    bad = np.flatnonzero((height_m < lo) | (height_m > hi))
    if not bad.size:
        return []
    first = int(bad[0])
    at = None if line is None else int(line[first])
    lines = "" if line is None else f" (lines {_lines_text(line[bad])})"
    return [
        f"{_where(path, at)}: {what} {height_m[first]:.3f} m is outside "
        f"{lo:g} .. {hi:g} m on {bad.size} row(s){lines}; are the columns in the "
        "right order and the height in metres?"
    ]


def angle_unit_warnings(
    path: str,
    values: np.ndarray,
    line: np.ndarray | None,
    unit: str,
    names: tuple[str, ...],
    key: str,
    direction: int = 2,
    xy_m: np.ndarray | None = None,
) -> list[str]:
    """A warning when the size of the angles suggests another unit than ``unit``.

    Parameters
    ----------
    path : str
    values : (N, K) ndarray
        The angles as written in the file (in ``unit``).
    line : (N,) ndarray of int or None
    unit : {'deg', 'gon', 'rad'}
        The unit the project says.
    names : tuple of str
        Column names, for the message.
    key : str
        The project key of the unit (``'at.angle_unit'``).
    direction : int
        The column of the heading or kappa (the one that spans the directions).
    xy_m : (N, 2) ndarray, optional
        The positions (m, file order): "they look like radians" then needs decisive
        evidence (:func:`~dgcalib_gui.core.diagnostics.radians_fit_better`: read as
        radians, the kappas follow the track, read in ``unit`` they do not); small
        values alone are what a drone that keeps one heading gives.
    """
    rows = np.isfinite(values).all(axis=1)
    finite = values if rows.all() else values[rows]
    if xy_m is not None and not rows.all():
        xy_m = np.asarray(xy_m)[rows]
    if finite.shape[0] < 3:
        return []
    listed = ", ".join(names)
    if unit in ("deg", "gon"):
        wrapped = _wrapped(finite, unit)
        largest = float(np.abs(wrapped).max())
        heading = wrapped[:, direction]
        spread = float(heading.max() - heading.min())
        if largest <= _TWO_PI + _TOL and spread > RADIAN_SPREAD and (
                xy_m is None or radians_fit_better(
                    finite[:, direction], _TWO_PI / _FULL_TURN[unit], xy_m)):
            return [
                f"{path}: all {listed} values stay within +-6.3 (largest {largest:.3f}) "
                f"while {key} is '{unit}'; they look like radians: '{key}: \"rad\"' "
                "fits better"
            ]
        if unit == "deg":
            raw = np.abs(values[:, direction])
            gon = np.flatnonzero((raw > 360.0 + _TOL) & (raw <= 400.0 + _TOL))
            if gon.size and np.nanmax(raw) <= 400.0 + _TOL:
                at = None if line is None else int(line[gon[0]])
                return [
                    f"{_where(path, at)}: {names[direction]} {values[gon[0], direction]:g} "
                    f"is over 360 on {gon.size} row(s) while {key} is 'deg'; the angles "
                    f"look like gon: '{key}: \"gon\"' fits better"
                ]
        return []
    raw = np.abs(values)
    beyond = np.flatnonzero((raw > _TWO_PI + _TOL).any(axis=1))
    if not beyond.size:
        return []
    better = "gon" if np.nanmax(raw[:, direction]) > 360.0 + _TOL else "deg"
    at = None if line is None else int(line[beyond[0]])
    return [
        f"{_where(path, at)}: {listed} values beyond 2 pi (up to {np.nanmax(raw):g}) on "
        f"{beyond.size} row(s) while {key} is 'rad'; they look like {better}: "
        f"'{key}: \"{better}\"' fits better"
    ]


def at_warnings(at: ATRecords, unit: str, key: str = "at.angle_unit") -> list[str]:
    """Plausibility of an AT file: nadir tilts, heights, the angle unit."""
    out = []
    opk_deg = np.degrees(at.opk_rad)
    out += angle_unit_warnings(
        at.path, _in_unit(at.opk_rad, unit), at.line, unit, ("omega", "phi", "kappa"), key,
        xy_m=at.xyz_m[:, :2],
    )
    wrapped = _wrapped(opk_deg[:, :2], "deg")
    tilt = np.abs(wrapped)
    if tilt.shape[0] and (median_columns(tilt) < NADIR_MEDIAN_DEG).all():
        out += tilt_warnings(
            at.path,
            opk_deg[:, :2],
            at.line,
            ("omega", "phi"),
            "image(s) of a nadir block",
            wrapped,
        )
    out += height_warnings(at.path, at.xyz_m[:, 2], at.line, "AT height Z")
    return out


def navigation_warnings(
    nav: NavigationRecords, unit: str | None, key: str, source: str | None = None,
    tilts: bool = True,
) -> list[str]:
    """Plausibility of per-image navigation: roll and pitch, heights, the angle unit.

    Parameters
    ----------
    nav : NavigationRecords
    unit : {'deg', 'gon', 'rad'} or None
        The unit of the file; None when it is fixed by the format (SBET), which
        skips the unit check.
    key : str
        The project key of the unit.
    source : str, optional
        The trajectory file the records were interpolated from; the messages then
        name it beside the events file's lines.
    tilts : bool
        Check roll and pitch against :data:`MAX_TILT_DEG` (not for DJI gimbal angles,
        whose pitch is the camera's tilt: -90 looks down).
    """
    rows = "record(s)" if source is None else f"event(s) interpolated from {source}"
    out = []
    if unit is not None:
        out += angle_unit_warnings(
            nav.path if source is None else source,
            _in_unit(nav.rph_rad, unit),
            nav.line if source is None else None,
            unit,
            ("roll", "pitch", "heading"),
            key,
        )
    if tilts:
        out += tilt_warnings(
            nav.path, np.degrees(nav.rph_rad[:, :2]), nav.line, ("roll", "pitch"), rows
        )
    out += height_warnings(
        nav.path,
        nav.position[:, 2],
        nav.line,
        "navigation height" if source is None else f"height interpolated from {source}",
    )
    return out


def input_warnings(block: Block, at: ATRecords, nav: NavigationRecords) -> list[str]:
    """Every plausibility warning of a block's AT and navigation records."""
    at_section = block.at
    nav_section = block.navigation
    pre = block.prefix
    fmt = nav_section["format"]
    source = str(block.navigation_path) if fmt in ("sbet", "trajectory-text") else None
    nav_unit = None if fmt in ("sbet", "dji-images") else nav_section["angle_unit"]
    gimbal = fmt == "dji-images" and nav_section.get("attitude") != "flight"
    at_out = [w for part in (at.parts or [at])  # a rig's at.files: each file's
              for w in at_warnings(part, at_section["angle_unit"], f"{pre}at.angle_unit")]
    return at_out + navigation_warnings(
        nav, nav_unit, f"{pre}navigation.angle_unit", source, tilts=not gimbal
    )
