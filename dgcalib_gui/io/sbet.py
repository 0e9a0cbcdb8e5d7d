"""Applanix SBET trajectories: the record layout, a memory-mapped reader, a writer.

Layout
------
No header; records of 17 little-endian float64 (136 bytes), :data:`SBET_FIELDS`:
time (GPS seconds of the week), latitude, longitude (radians), altitude (m,
ellipsoidal), x/y/z velocity (m/s, wander-azimuth frame), roll, pitch, platform
heading, wander angle (radians), x/y/z body acceleration (m/s^2), x/y/z body
angular rate (rad/s). Public descriptions: PDAL ``readers.sbet`` and its test
``test/unit/io/SbetReaderTest.cpp``; the POSPac SBET table quoted in PDAL issue
#2354 (PDAL/PDAL).

The wander-azimuth frame and true heading
-----------------------------------------
The velocities are given in a locally level *wander-azimuth* frame whose x axis
is turned from true north by the wander angle ``alpha``; "if the x axis of the
wander angle frame points north then the y axis points west and the z axis
points up". The heading in the record is the *platform heading*, measured from
that x axis. Hence:

- ``true heading = platform heading - wander angle`` (:func:`true_heading`);
- ``v_north =  vx cos(alpha) - vy sin(alpha)``,
  ``v_east  = -vx sin(alpha) - vy cos(alpha)``, ``v_down = -vz``
  (:func:`wander_to_ned_velocity`).

Sources: ``FilePOSOutput.h`` in JALBTCX-PFM-ABE/lib-charts (the POS/SBET record
of the PFM ABE lidar tools: "To get a true heading ... true_heading =
platform_heading - wander_angle"); a Python SBET/POS reader that quotes the
Applanix record description for the velocity rotation above and the same
heading rule; ESO-EPFL/limatch ``load_sbet`` (``data[:, 9] - data[:, 10]``); and
the GPSoft INS toolbox notes on wander-azimuth mechanisations ("the actual
heading is given by yaw-minus-wander-angle"). Checked on the public test SBETs
the tests read: in ``leeward-200hz-1s.sbet`` the course over ground from one
second of positions is 158.46 degrees and the velocities rotated by the rule
above give 158.38 degrees (with y taken as east instead they would
give about 200 degrees); in PDAL's ``2-points.sbet`` 172.9 and 173.1 degrees.

The body axes of the SBET attitude are x forward, y right, z down, as the
project's body frame, so ``R_b^n = Rz(platform - alpha) Ry(pitch) Rx(roll)``.

Plausibility (errors naming the 0-based record and its time)
-----------------------------------------------------------
- :func:`check_positions`: a latitude beyond +-pi/2 or a longitude beyond +-2 pi
  (radians) anywhere in the file: no SBET, or a corrupt record.
- :func:`check_wander`: the wander angle changes slowly (its rate is the Earth
  rate and the transport rate times the sine of the latitude, hundredths of a
  degree per second away from the poles). A step of more than
  :data:`WANDER_STEP_DEG` plus :data:`WANDER_RATE_DEG_S` times the interval
  between two records is a jump; it is refused when the true heading (platform
  heading - wander angle) jumps with it, i.e. when its step departs from the
  steps of the neighbouring intervals by more than 1 degree and half the jump.
  A jump of the wander angle that the platform heading makes too (the frame was
  reset, the true heading continues) is harmless.
- :func:`check_finite`: NaN or infinity in a field the interpolation uses, in the
  records around the events (other records are not read).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from . import formats

#: The record fields, in order (from the table of formats).
SBET_FIELDS: tuple[str, ...] = tuple(name for name, _ in formats.get("sbet").binary)
#: One SBET record: 17 little-endian float64.
SBET_DTYPE = np.dtype([(name, "<f8") for name in SBET_FIELDS])
RECORD_SIZE = SBET_DTYPE.itemsize  # 136 bytes
assert RECORD_SIZE == 136
#: Fields the interpolation uses (checked for NaN and infinity in the records it takes).
USED_FIELDS: tuple[str, ...] = SBET_FIELDS[1:11]
#: A wander-angle step over this (plus the rate below times the interval) is a jump.
WANDER_STEP_DEG = 1.0
WANDER_RATE_DEG_S = 0.5
_TRUE_HEADING_STEP_DEG = 1.0


def open_sbet(path: str | os.PathLike) -> np.ndarray:
    """Memory-map an SBET file as a structured array of :data:`SBET_DTYPE` records.

    Nothing is read until fields or records are indexed; taking a few records
    (``mm[idx]``) copies only those.

    Raises
    ------
    InputError
        ``FILE: size 271 bytes is not a whole number of 136-byte SBET records``,
        an empty file, or a file that cannot be read.
    """
    path = os.fspath(path)
    try:
        size = os.path.getsize(path)
    except FileNotFoundError:
        raise InputError(path, "SBET file not found") from None
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror or exc}") from None
    if size % RECORD_SIZE:
        raise InputError(path, f"size {size} bytes is not a whole number of "
                               f"{RECORD_SIZE}-byte SBET records")
    if size < 2 * RECORD_SIZE:
        raise InputError(path, f"{size // RECORD_SIZE} SBET record(s); a trajectory needs "
                               "at least two")
    try:
        return np.memmap(path, dtype=SBET_DTYPE, mode="r")
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror or exc}") from None


def read_sbet(path: str | os.PathLike) -> np.ndarray:
    """The whole SBET file in memory (small files, tests); see :func:`open_sbet`."""
    return np.array(open_sbet(path))


def write_sbet(path: str | os.PathLike, records: np.ndarray, append: bool = False) -> None:
    """Write records (an array of :data:`SBET_DTYPE`, or ``(N, 17)`` floats) to ``path``."""
    records = np.asarray(records)
    if records.dtype != SBET_DTYPE:
        records = np.ascontiguousarray(records, dtype="<f8").reshape(-1, 17)
        records = records.view(SBET_DTYPE).reshape(-1)
    with open(Path(path), "ab" if append else "wb") as f:
        records.tofile(f)


def true_heading(platform_heading: ArrayLike, wander_angle: ArrayLike) -> np.ndarray:
    """True heading (radians, [0, 2 pi)) ``= platform heading - wander angle``."""
    h = np.asarray(platform_heading, dtype=float) - np.asarray(wander_angle, dtype=float)
    return np.mod(h, 2.0 * np.pi)


def platform_heading(true_heading_rad: ArrayLike, wander_angle: ArrayLike) -> np.ndarray:
    """Inverse of :func:`true_heading`, wrapped to [-pi, pi) as SBET files store it."""
    h = np.asarray(true_heading_rad, dtype=float) + np.asarray(wander_angle, dtype=float)
    return np.mod(h + np.pi, 2.0 * np.pi) - np.pi


def wander_to_ned_velocity(vx: ArrayLike, vy: ArrayLike, vz: ArrayLike,
                           wander_angle: ArrayLike) -> np.ndarray:
    """Wander-frame velocities (x, y west-ish, z up) to north, east, down, ``(N, 3)``."""
    a = np.asarray(wander_angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    vx = np.asarray(vx, dtype=float)
    vy = np.asarray(vy, dtype=float)
    return np.stack([vx * c - vy * s, -vx * s - vy * c, -np.asarray(vz, dtype=float)], axis=-1)


def ned_to_wander_velocity(v_ned: ArrayLike, wander_angle: ArrayLike) -> np.ndarray:
    """Inverse of :func:`wander_to_ned_velocity`: ``(N, 3)`` NED to wander x, y, z."""
    v = np.asarray(v_ned, dtype=float)
    a = np.asarray(wander_angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    vn, ve = v[..., 0], v[..., 1]
    return np.stack([vn * c - ve * s, -vn * s - ve * c, -v[..., 2]], axis=-1)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.mod(a + np.pi, 2.0 * np.pi) - np.pi


def _where(k: int, time_s: np.ndarray) -> str:
    return f"record {k} (0-based, time {float(time_s[k]):.6f} s)"


def check_positions(path: str, records: np.ndarray, time_s: np.ndarray) -> None:
    """Refuse latitudes beyond +-pi/2 and longitudes beyond +-2 pi (whole file, radians)."""
    for name, limit, text in (("latitude", np.pi / 2, "pi/2 (90 deg)"),
                              ("longitude", 2 * np.pi, "2 pi (360 deg)")):
        column = records[name]
        over = np.abs(column) > limit  # (NaN is not over: left to check_finite)
        if not over.any():
            continue
        over &= np.isfinite(column)  # (nor infinity)
        if not over.any():
            continue
        k = int(np.flatnonzero(over)[0])
        v = float(column[k])
        raise InputError(path, f"{_where(k, time_s)}: {name} {v:.6g} rad ({np.degrees(v):.4f} "
                               f"deg) is beyond +-{text}; an SBET gives radians: is the file "
                               "an SBET, and is this record intact?")


def check_wander(path: str, records: np.ndarray, time_s: np.ndarray) -> None:
    """Refuse a wander-angle jump that makes the true heading jump (see the module notes)."""
    wander = records["wander_angle"]
    step = np.diff(wander)
    limit = np.radians(WANDER_STEP_DEG)
    suspect = np.flatnonzero(np.abs(step) > limit)  # (a wrap at +-pi is checked below)
    if not suspect.size:
        return
    suspect = suspect[np.isfinite(step[suspect])]  # (infinity: left to check_finite)
    with np.errstate(invalid="ignore"):  # (NaN in the neighbours: no jump is shown)
        _check_wander_steps(path, records, time_s, step, suspect, limit)


def _check_wander_steps(path: str, records: np.ndarray, time_s: np.ndarray, step: np.ndarray,
                        suspect: np.ndarray, limit: float) -> None:
    n = len(time_s)
    dt = time_s[suspect + 1] - time_s[suspect]
    allowed = limit + np.radians(WANDER_RATE_DEG_S) * dt
    dw = _wrap(step[suspect])
    suspect, dw = suspect[np.abs(dw) > allowed], dw[np.abs(dw) > allowed]
    if not suspect.size:
        return
    # The true heading over the intervals k-1, k, k+1 of each suspect step k.
    around = np.clip(suspect[:, None] + np.arange(-1, 3), 0, n - 1)
    r = np.asarray(records[around.ravel()])
    th = (r["platform_heading"] - r["wander_angle"]).reshape(-1, 4)
    dth = _wrap(np.diff(th, axis=1))  # (K, 3): steps k-1, k, k+1
    span = np.diff(time_s[around], axis=1)
    has = span > 0  # the first and last records have one neighbour interval only
    has[:, 1] = False
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(has, dth / np.where(has, span, 1.0), 0.0)
    count = has.sum(axis=1)
    predicted = np.where(count > 0, rate.sum(axis=1) / np.maximum(count, 1), 0.0) * span[:, 1]
    departure = np.abs(_wrap(dth[:, 1] - predicted))
    jump = departure > np.maximum(np.radians(_TRUE_HEADING_STEP_DEG), 0.5 * np.abs(dw))
    if not jump.any():
        return
    j = int(np.flatnonzero(jump)[0])
    k = int(suspect[j]) + 1
    raise InputError(
        path, f"{_where(k, time_s)}: the wander angle jumps by {np.degrees(dw[j]):.3f} deg from "
              f"the previous record and the true heading (platform heading - wander angle) "
              f"jumps with it by {np.degrees(dth[j, 1]):.3f} deg; a wander angle changes "
              "slowly: the record is corrupt")


def check_finite(path: str, taken: np.ndarray, index: np.ndarray) -> None:
    """Refuse NaN or infinity in the :data:`USED_FIELDS` of the records ``taken``
    (``records[index]``), naming the first such record (lowest number) and field."""
    values = np.stack([taken[name] for name in USED_FIELDS], axis=-1)
    bad = ~np.isfinite(values)
    if not bad.any():
        return
    rows = np.flatnonzero(bad.any(axis=1))
    j = int(rows[np.argmin(index[rows])])
    f = int(np.flatnonzero(bad[j])[0])
    raise InputError(
        path, f"record {int(index[j])} (0-based, time {float(taken['time'][j]):.6f} s): "
              f"{USED_FIELDS[f]} is {float(values[j, f])!r}, not a finite number; the record "
              "is next to an event and needed for its interpolation")
