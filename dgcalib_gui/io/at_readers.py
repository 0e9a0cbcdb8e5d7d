"""Readers of aerial-triangulation exterior orientations (projection centre + omega, phi, kappa).

Formats
-------
``opk``
    ``image_id X Y Z omega phi kappa`` in any separator, optional header line,
    extra columns ignored.
``metashape-opk``
    Agisoft Metashape's "Omega Phi Kappa" camera export (File > Export Cameras):
    ``# Cameras (N)`` and ``# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13,
    r21, r22, r23, r31, r32, r33`` comment lines, then one tab-separated row per
    camera with those 16 fields. Layout confirmed from public readers and writers
    of the format found with the search tool (e.g. a test fixture writing
    ``"# Cameras (2)\\n# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, ..., r33\\n"``
    and ``IMG_0001_6\\t9.0\\t51.0\\t100\\t0\\t0\\t0\\t1\\t0\\t0\\t0\\t1\\t0\\t0\\t0\\t1``;
    a MATLAB writer of test files printing ``euler2dcm(omega, phi, kappa, 'xyz')``
    row by row after the angles). The r-values are checked against the angles.
``pix4d``
    Pix4D's ``*_calibrated_external_camera_parameters.txt``: a header line
    ``imageName X Y Z Omega Phi Kappa``, then space-separated rows such as
    ``DSC_0157.JPG 332081.126000 3488911.819856 4093.688402 -2.946680 3.053212
    119.804001`` (confirmed from several public parsers of the file found with
    the search tool), angles in degrees.

With ``metashape-opk`` the header names are those of the last ``#`` line before
the data (``PhotoID``, ``X``, ...). All formats accept a ``columns`` mapping (role
to header name or 0-based index) instead of the default positions 0 to 6, and an
``angle_unit`` (deg, gon, rad).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from dgcalib_gui.errors import InputError
from dgcalib_gui.io import formats
from dgcalib_gui.io import text_table as tt
from dgcalib_gui.io.units import file_angle_unit, to_radians

AT_FORMATS = formats.AT_FORMATS
AT_ROLES = formats.get("opk").layout()
_NUMERIC_ROLES = AT_ROLES[1:]
_R_INDICES = tuple(range(7, 16))  # r11, r12, r13, r21, ..., r33 in a Metashape row
_R_TOLERANCE = 1e-4


@dataclass
class ATRecords:
    """Exterior orientations read from one AT file.

    Attributes
    ----------
    path : str
    image_id : (N,) ndarray of str
    line : (N,) ndarray of int
        1-based line number of each record.
    xyz_m : (N, 3) ndarray
        Projection centre in the AT frame (grid E, N, h or tangent-plane x, y, z).
    opk_rad : (N, 3) ndarray
        Omega, phi, kappa in radians (``R_c^m = Rx(omega) Ry(phi) Rz(kappa)``).
    warnings : list of str
        One line each, ``FILE:LINE: ...``.
    camera : (N,) ndarray of str, optional
        The camera (head) of each image from the ``camera`` column, as written; None
        without one.
    parts, part : optional
        The records of each file of a rig's ``at.files`` and each record's file.
    """

    path: str
    image_id: np.ndarray
    line: np.ndarray
    xyz_m: np.ndarray
    opk_rad: np.ndarray
    warnings: list[str] = field(default_factory=list)
    camera: np.ndarray | None = None
    #: a rig's ``at.files`` read as one (io/rig_assign.py): each file's records, and the
    #: index into them of each record (for messages naming the record's own file)
    parts: list[ATRecords] | None = None
    part: np.ndarray | None = None


def opk_matrices(opk_rad: np.ndarray) -> np.ndarray:
    """``Rx(omega) Ry(phi) Rz(kappa)`` for each row of an (N, 3) array, as (N, 3, 3)."""
    c, s = np.cos(opk_rad.T), np.sin(opk_rad.T)
    co, cp, ck = c
    so, sp, sk = s
    out = np.empty((len(opk_rad), 3, 3))
    out[:, 0] = np.column_stack([cp * ck, -cp * sk, sp])
    out[:, 1] = np.column_stack([co * sk + so * sp * ck, co * ck - so * sp * sk, -so * cp])
    out[:, 2] = np.column_stack([so * sk - co * sp * ck, so * ck + co * sp * sk, co * cp])
    return out


def _check_rotation_matrices(
    table: tt.TextTable, opk_rad: np.ndarray, r: np.ndarray | None, needed: int
) -> list[str]:
    """Compare Metashape's r11..r33 (``r``, or read here) with the angles; warning lines."""
    path = table.path
    if r is None:
        roles = {f"r{i // 3 + 1}{i % 3 + 1}": index for i, index in enumerate(_R_INDICES)}
        try:
            r = tt.float_columns(table, roles, max(needed, _R_INDICES[-1] + 1))
        except InputError as err:
            return [f"{err}; the r11..r33 rotation matrices were not checked"]
    r = r.reshape(-1, 3, 3)
    expected = opk_matrices(opk_rad)
    diff_r = np.abs(r - expected).max(axis=(1, 2))
    as_r = diff_r <= _R_TOLERANCE
    if as_r.all():
        return []  # camera-to-world R_c^m, as the angles say
    diff_rt = np.abs(r - expected.transpose(0, 2, 1)).max(axis=(1, 2))
    as_rt = diff_rt <= _R_TOLERANCE
    if as_rt.all():
        return []  # world-to-camera: its transpose, on every row
    neither = ~(as_r | as_rt)
    if neither.any():
        bad = np.flatnonzero(neither)
        first = bad[0]
        return [
            f"{path}:{table.line[first]}: r11..r33 is neither Rx(omega) Ry(phi) Rz(kappa)"
            f" nor its transpose (differences {diff_r[first]:.2g} and {diff_rt[first]:.2g},"
            f" tolerance {_R_TOLERANCE:g}) on {bad.size} of {len(r)} rows; check the angle"
            " unit and the export settings"
        ]
    first = np.flatnonzero(~as_r)[0]
    return [
        f"{path}:{table.line[first]}: r11..r33 is Rx(omega) Ry(phi) Rz(kappa) on"
        f" {int(as_r.sum())} rows and its transpose on {int((~as_r).sum())} rows"
        " (first transposed here)"
    ]


def read_at(
    path: str | os.PathLike,
    format: str = "opk",
    angle_unit: str = "deg",
    columns: Mapping[str, int | str] | None = None,
    height_unit: str | formats.HeightUnit = "m",
    height_why: str | None = None,
    key: str = "at",
) -> ATRecords:
    """Read AT exterior orientations from a text file.

    Parameters
    ----------
    path : str or path-like
    format : {'opk', 'metashape-opk', 'pix4d'}
    angle_unit : {'deg', 'gon', 'rad'}
        Unit of omega, phi, kappa in the file.
    columns : mapping, optional
        Role (``image_id, x, y, z, omega, phi, kappa``) to header name or
        0-based index; every role must be given. None: positions 0 to 6. The
        optional role ``camera`` (a rig's head of each image, read as text) may be
        given alone: the other roles then keep their positions 0 to 6.
    height_unit : {'m', 'ft', 'us-ft'} or HeightUnit
        Unit of Z in the file; Z is returned in metres (X, Y stay in the CRS unit).
    height_why : str, optional
        Where the height unit comes from (``"the vertical unit of EPSG:2263"``), for
        the messages.
    key : str
        The project section, for the messages (``"blocks[1].at"``).

    Returns
    -------
    ATRecords

    Raises
    ------
    InputError
        On any problem with the file or the arguments, as one line; also a header
        that contradicts the format (:func:`~dgcalib_gui.io.text_columns.check_header`)
        and values beyond the limits of :mod:`~dgcalib_gui.io.formats`.
    """
    path = os.fspath(path)
    if format not in AT_FORMATS:
        raise InputError(
            path, f"unknown AT format {format!r}; known formats: {', '.join(AT_FORMATS)}"
        )
    fmt = formats.get(format)
    if fmt.fixed:  # a JSON file of its own layout and units (io/opensfm.py, io/odm.py)
        return formats.reader(format)(path, key=key)
    unit = file_angle_unit(path, angle_unit)
    hu = formats.height_unit(height_unit)
    roles = fmt.layout()
    defaults = {r: i for i, r in enumerate(roles)}
    if columns is not None and not set(columns) - set(fmt.optional):
        columns = {**defaults, **columns}  # only the camera: the default positions
        explicit = False
    else:
        explicit = columns is not None
    specs = tt.column_specs(path, columns, defaults, required=fmt.required(),
                            optional=fmt.optional)
    header = tt.header_needed(specs)
    numeric_positions = [specs[role] for role in _NUMERIC_ROLES if isinstance(specs[role], int)]
    table = tt.read_table(
        path,
        numeric_positions=numeric_positions,
        header=header,
        header_in_comment=fmt.header_in_comment,
    )
    index = tt.resolve_columns(table, specs, check_range=columns is not None)
    tt.check_header(table, format, {r: index[r] for r in (*roles, "camera") if r in index},
                    explicit=explicit,
                    key=key, angle_unit=unit, height_unit=hu, height_why=height_why)
    needed = max(index.values()) + 1

    numeric = {role: index[role] for role in _NUMERIC_ROLES}
    check_r = format == "metashape-opk" and not explicit
    check_r = check_r and len(table.fields_of(0)) > _R_INDICES[-1]
    r = None
    if check_r:  # one pass over the file for the angles and the matrices, when all is well
        both = tt.try_float_columns(table, [*numeric.values(), *_R_INDICES])
        if both is not None and np.isfinite(both).all():
            values, r = both[:, :6], both[:, 6:]
    if r is None:
        values = tt.float_columns(table, numeric, needed)
    tt.check_limits(table, values, numeric)
    if hu.metres != 1.0:
        values[:, 2] *= hu.metres
    image_id = tt.str_column(table, index["image_id"], "image_id", needed)
    camera = tt.str_column(table, index["camera"], "camera", needed) if "camera" in index \
        else None
    tt.check_unique_ids(path, image_id, table.line)
    opk_rad = to_radians(values[:, 3:6], unit)
    warnings = _check_rotation_matrices(table, opk_rad, r, needed) if check_r else []
    return ATRecords(
        path=path,
        image_id=image_id,
        line=table.line.copy(),
        xyz_m=np.ascontiguousarray(values[:, 0:3]),
        opk_rad=opk_rad,
        warnings=warnings,
        camera=camera,
    )
