"""Angle units of the input files: degrees, gon (grads) and radians."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..core.rotations import RADIANS_PER_UNIT

#: The angle units a reader accepts, as written in a project file.
ANGLE_UNITS: tuple[str, ...] = ("deg", "gon", "rad")

_RADIANS_PER_UNIT = RADIANS_PER_UNIT  # (core/rotations.py: one table for core and io)


def check_angle_unit(unit: str) -> str:
    """Return the canonical spelling of an angle unit.

    Parameters
    ----------
    unit : str
        One of :data:`ANGLE_UNITS` (case and surrounding blanks ignored).

    Returns
    -------
    str
        The unit in lower case.

    Raises
    ------
    ValueError
        When the unit is not known; the message names it and lists the known units.
    """
    key = unit.strip().lower() if isinstance(unit, str) else None
    if key not in _RADIANS_PER_UNIT:
        raise ValueError(f"unknown angle unit {unit!r}; known units: {', '.join(ANGLE_UNITS)}")
    return key


def to_radians(values: ArrayLike, unit: str) -> np.ndarray:
    """Convert angles to radians.

    Parameters
    ----------
    values : array_like
        Angles in ``unit``, any shape.
    unit : {'deg', 'gon', 'rad'}
        The unit of ``values``.

    Returns
    -------
    ndarray
        Float array of the same shape, in radians (a new array, also for ``'rad'``).

    Raises
    ------
    ValueError
        When ``unit`` is not one of :data:`ANGLE_UNITS`.
    """
    factor = _RADIANS_PER_UNIT[check_angle_unit(unit)]
    return np.array(values, dtype=float) * factor


def file_angle_unit(path: str, unit: str) -> str:
    """:func:`check_angle_unit` for a file's unit: an unknown unit is bad input."""
    from ..errors import InputError

    try:
        return check_angle_unit(unit)
    except ValueError:
        raise InputError(
            path, f"unknown angle unit {unit!r}; known units: {', '.join(ANGLE_UNITS)}"
        ) from None
